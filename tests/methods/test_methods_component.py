"""Component test of an MR damper: the driver dynamics of 000 §6.5.2 and the CLI examples."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.devices.mr_damper import GavinMRDamper
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.identify.mr import (
    driven_current,
    fit_gavin,
    force_errors,
    loading_tests_from_result,
)
from hybridlab.methods.component_test import loading_waveform

EXAMPLES = Path(__file__).parents[2] / "examples"


def _driver_test(tmp_path: Path) -> Result:
    text = """
[run]
method = "component_test"
dt = "1 ms"
[loading]
amplitude = "1 cm"
frequency = "0.5 Hz"
duration = "6 s"
[specimen]
type = "gavin_driven"
parameters = "eq_4_5"
driver_time_constant = "0.0880282 s"
[control_law]
type = "square"
low = "0 A"
high = "2 A"
frequency = "1 Hz"
[lab]
type = "numerical"
"""
    path = tmp_path / "driver.toml"
    path.write_text(text)
    return run_virtual(load_test(path).method)


def test_driver_dynamics_error_norms(tmp_path: Path) -> None:
    """E_L1 below 5 % with the driver of Eq. (6.18) modelled, above 20 % without."""
    r = _driver_test(tmp_path)
    x, v = r["table_displacement"][0], r["table_velocity"][0]
    f = r["damper_force"][0]
    f_meas = f + 0.02 * np.std(f) * np.random.default_rng(7).standard_normal(f.size)
    command = r["damper_current"][0]
    model = GavinMRDamper.eq_4_5()
    modelled = model.force(x, v, driven_current(command, 11.36, r.dt))
    plain = model.force(x, v, command)
    e_mod, _ = force_errors(f_meas, modelled, r.dt)
    e_plain, e619_plain = force_errors(f_meas, plain, r.dt)
    assert e_mod < 0.05
    assert e_plain > 0.20
    assert e619_plain < e_plain  # Eq. 6.19 understates the error


def test_loading_waveforms() -> None:
    tri = loading_waveform("triangle", 0.01, 1.0, 1.0, 1e-3)
    assert tri[0] == pytest.approx(0.0, abs=1e-12)
    assert tri[250] == pytest.approx(0.01) and tri[750] == pytest.approx(-0.01)
    assert np.max(np.abs(np.diff(tri))) == pytest.approx(4 * 0.01 * 1e-3, rel=1e-6)
    sine = loading_waveform("sine", 0.02, 0.5, 2.0, 1e-3)
    assert sine[500] == pytest.approx(0.02)


def test_identification_example_from_the_cli(tmp_path: Path, capsys) -> None:
    out = tmp_path / "mrid.h5"
    assert main(["run", str(EXAMPLES / "mr_identification.toml"), "-o", str(out)]) == 0
    fit = fit_gavin(loading_tests_from_result(Result.load(out)))
    true = GavinMRDamper.eq_4_5()
    assert fit.f0_a == pytest.approx(true.f0_a, rel=0.02)
    assert fit.c0 == pytest.approx(true.c0, rel=0.02)
    assert main(["identify", "mr", str(out)]) == 0
    assert "f0_a" in capsys.readouterr().out


@pytest.mark.parametrize(
    "name",
    [
        "pns_loading_test.toml",
        *(f"base_isolation_rths_{law}.toml" for law in ("passive0A", "lqr1", "lqr2", "lqr3")),
        "base_isolation_rths_ef1.toml",
        "base_isolation_rths_ef2.toml",
    ],
)
def test_examples_run_from_the_cli(tmp_path: Path, name: str, records_dir: Path) -> None:
    assert main(["run", str(EXAMPLES / name), "-o", str(tmp_path / "out.h5"), "-q"]) == 0


@pytest.mark.slow
def test_pns_sweep_3dof_runs_from_the_cli(tmp_path: Path, records_dir: Path) -> None:
    """000 §6.4: the 21 × 21 grid on the 3-DOF frame, one batched run of 441 members."""
    out = tmp_path / "pns3.h5"
    assert main(["run", str(EXAMPLES / "pns_sweep_3dof.toml"), "-o", str(out), "-q"]) == 0
    r = Result.load(out)
    assert r.batch == 441
    assert np.all(np.isfinite(r["floor_absolute_acceleration_3"]))


def test_cli_errors_are_one_line(tmp_path: Path, capsys) -> None:
    passive = tmp_path / "passive.h5"
    assert main(["run", str(EXAMPLES / "pns_loading_test.toml"), "-o", str(passive), "-q"]) == 0
    capsys.readouterr()
    assert main(["identify", "mr", str(tmp_path / "missing.h5")]) == 2
    assert "no such result file" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text('[run]\nmethod = "component_test"\n[loading]\namplitude = "1 cm"\n')
    assert main(["run", str(bad), "-o", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err
    assert "loading.frequency" in err and "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()
    assert main(["compare", str(passive), str(passive), "--json"]) == 0
    assert '"correlation": 1.0' in capsys.readouterr().out
