"""``hybridlab lab serve`` / ``site serve`` from the command line: a secret end to end, and
bad input as one line with exit status 2."""

from __future__ import annotations

import subprocess
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hybridlab.cli import main
from hybridlab.engine.result import Result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
Server = tuple[subprocess.Popen, int]


def remote_test(tmp_path: Path, port: int, **link: object) -> Path:
    """The shaker-lab IFDL test, 1 s, against the lab at ``port``."""
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = "1 s"
    config["lab"] = {"type": "remote", "port": port, "rig": config["lab"], **link}
    path = tmp_path / "remote.toml"
    path.write_bytes(tomli_w.dumps(config).encode())
    return path


@pytest.mark.slow
def test_a_secret_authenticates_both_ways_and_the_round_trips_are_saved(
    tmp_path: Path, serve: Callable[..., Server], monkeypatch: pytest.MonkeyPatch
) -> None:
    lab = str(EXAMPLES / "ifdl_sdof_sine_lab.toml")
    _, port = serve("lab", "serve", lab, "--secret", "correct horse", "--spin")
    monkeypatch.setenv("HYBRIDLAB_TEST_SECRET", "correct horse")
    test = remote_test(tmp_path, port, secret_env="HYBRIDLAB_TEST_SECRET", deadline="250 ms")
    out = tmp_path / "remote.h5"
    # the timing verdict is not what is tested here (a busy machine may overrun)
    assert main(["run", str(test), "--realtime", "--allow-overruns", "-q", "-o", str(out)]) == 0
    result = Result.load(out)
    assert result.timing["frames_lost"] == 0 and result.n_steps == 1001
    rtt = result.tick_timing["round_trip"]
    assert rtt.shape == (1001,) and np.all(rtt > 0)
    assert result.timing["round_trip_p99"] == pytest.approx(np.percentile(rtt, 99))


@pytest.mark.slow
def test_a_wrong_secret_gets_no_answer(
    tmp_path: Path, serve: Callable[..., Server], monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    _, port = serve("lab", "serve", str(EXAMPLES / "ifdl_sdof_sine_lab.toml"), "--secret", "a")
    monkeypatch.setenv("HYBRIDLAB_TEST_SECRET", "b")
    test = remote_test(tmp_path, port, secret_env="HYBRIDLAB_TEST_SECRET")
    out = tmp_path / "never.h5"
    assert main(["run", str(test), "--realtime", "-q", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("hybridlab: error: lab at 127.0.0.1:") and "same secret" in err[-1]
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["lab", "serve", "LAB", "--bind", "0.0.0.0"], "--bind 0.0.0.0: a non-loopback address"),
        (["lab", "serve", "missing.toml"], "missing.toml: no such lab file"),
        (["site", "serve", "missing.toml"], "missing.toml: no such site file"),
        (["site", "serve", "LAB"], "lab.type: got 'ifdl', expected a one-actuator lab"),
        # a virtual run steps a remote side on a virtual clock: here nobody answers
        (["run", "REMOTE"], "lab at 127.0.0.1:47999: no answer"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    args: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    names = {
        "LAB": str(EXAMPLES / "ifdl_sdof_sine_lab.toml"),
        "REMOTE": str(remote_test(tmp_path, 47999)),
        "missing.toml": str(tmp_path / "missing.toml"),
    }
    argv = [names.get(a, a) for a in args] + (
        ["-o", str(tmp_path / "r.h5")] if "run" in args else []
    )
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hybridlab: error: ") and says in err[0], err
