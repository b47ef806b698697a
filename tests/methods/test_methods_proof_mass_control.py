"""The truss examples run from the command line and their figures reach the report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.engine.result import Result

EXAMPLES = Path(__file__).parents[2] / "examples"


@pytest.mark.slow  # compiles the run loop
@pytest.mark.parametrize(
    ("name", "map_figure"),
    [("truss_standin", False), ("truss_passive_absorber", True), ("truss_active_feedback", True)],
)
def test_truss_examples_run_and_report(name: str, map_figure: bool, tmp_path: Path) -> None:
    out = tmp_path / f"{name}.h5"
    assert main(["run", str(EXAMPLES / f"{name}.toml"), "-o", str(out), "-q"]) == 0
    result = Result.load(out)
    assert {"hammer_force", "acceleration_w1", "acceleration_w8"} <= set(result.signals)
    assert main(["report", str(out), "-o", str(tmp_path / "report")]) == 0
    html = (tmp_path / "report" / "index.html").read_text()
    assert 'alt="hammer test"' in html
    assert ('alt="stability map"' in html) == map_figure


def test_a_bad_actuator_key_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    text = (EXAMPLES / "truss_passive_absorber.toml").read_text()
    bad.write_text(text.replace("node = 8\nproof_mass", "node = 15\nproof_mass"))
    assert main(["run", str(bad), "-o", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err
    assert "actuator.node" in err and "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.slow  # compiles the run loop
def test_a_batch_of_gains_is_its_members_run_one_by_one(tmp_path: Path) -> None:
    from hybridlab.config import load_test
    from hybridlab.engine.executor import run_virtual

    text = (EXAMPLES / "truss_active_feedback.toml").read_text()
    one = 'gains = ["-5 N*s/m", "10 N*s/m"]'
    assert one in text
    batch = tmp_path / "batch.toml"
    batch.write_text(
        text.replace(one, 'gains = [["-5 N*s/m", "10 N*s/m"], ["0 N*s/m", "5 N*s/m"]]')
    )
    single = tmp_path / "single.toml"
    single.write_text(text.replace(one, 'gains = ["0 N*s/m", "5 N*s/m"]'))
    overrides = {"run": {"duration": "0.5 s"}}
    both = run_virtual(load_test(batch, overrides).method)
    alone = run_virtual(load_test(single, overrides).method)
    assert both.batch == 2
    np.testing.assert_array_equal(both["acceleration_w1"][1], alone["acceleration_w1"][0])
    assert not np.array_equal(both["acceleration_w1"][0], both["acceleration_w1"][1])
