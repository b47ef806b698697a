"""IFDL with the lab in the loop: shaker, compensation, sensors, limits (000 Ch. 4–5)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hybridlab.analysis.indices import relative_errors, table_5_4_indices
from hybridlab.analysis.shaker_loop_response import closed_loop_response
from hybridlab.config import load_test, prepare
from hybridlab.control import PIDGains
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.identify import estimate_frf, fit_transfer_function, poles_match
from hybridlab.plants.shaker import EQ_4_7_DEN

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _run_file(name: str) -> Result:
    test = load_test(EXAMPLES / name)
    return run_virtual(test.method, test.n_steps, config=test.config_text)


def _config(name: str) -> dict:
    return tomllib.loads((EXAMPLES / name).read_text())


def test_compensated_shaker_frf_matches_analytic_h_io() -> None:
    """000 Eq. (4.8)/(4.9) for the loop as implemented vs. the virtual lab's FRF."""
    result = _run_file("ifdl_compensation_frf.toml")
    assert not [e for e in result.events if e.kind == "saturation"]
    frf = estimate_frf(
        result["shaker_velocity_command"][0],
        result["shaker_relative_velocity"][0],
        result.dt,
        nperseg=10_000,
    )
    f = np.linspace(0.5, 5.0, 19)
    estimate = frf.at(f)
    analytic = closed_loop_response(f, PIDGains.table_5_2(), result.dt)
    gain_db = 20 * np.log10(np.abs(estimate) / np.abs(analytic))
    phase_deg = np.degrees(np.angle(estimate / analytic))
    assert np.max(np.abs(gain_db)) < 0.5, gain_db
    assert np.max(np.abs(phase_deg)) < 3.0, phase_deg


def test_open_loop_identification_recovers_eq_4_7_poles() -> None:
    """000 §4.4.1: white noise into the command voltage, noisy sensors, a 4/4 fit."""
    result = _run_file("ifdl_shaker_identification.toml")
    measured = result["measured_shaker_relative_velocity"][0]
    true = result["shaker_relative_velocity"][0]
    assert np.std(measured - true) > 1e-3  # the measurement really is noisy (≥ 0.1 kine)
    frf = estimate_frf(result["shaker_command_voltage"][0], measured, result.dt, nperseg=10_000)
    fit = fit_transfer_function(frf, 4, 4, f_range=(0.5, 20.0))
    assert poles_match(fit.poles, np.roots(EQ_4_7_DEN)) < 0.02


def _check_lab_run(name: str) -> None:
    result = _run_file(name.replace(".toml", "_lab.toml"))
    # the ideal run as the reference over the whole record (Kobe NS at 30 gal trips the
    # ideal lab's motor force: it is a trip demonstration)
    test = load_test(EXAMPLES / name, {"limits": {"preset": "none"}})
    assert result.n_steps == test.n_steps  # ran to completion
    assert not [e for e in result.events if e.kind == "limit_trip"]
    ideal = table_5_4_indices(run_virtual(test.method, test.n_steps))
    errors = relative_errors(table_5_4_indices(result), ideal)
    # The compensated shaker follows with about the spread the dissertation measured
    # (Tables 5.7–5.9 "Error" columns: mean 7–12 %, up to 32 %). Nr_ev may differ more: the
    # ideal shaker's velocity carries the drift of the integrated Eq. (3.10) command, which
    # the band-pass of the real loop removes.
    values = [float(e[0]) for e in errors.values()]
    assert np.mean(values) < 25.0 and max(values) < 50.0, errors


def test_sdof_sine_lab_runs_to_completion() -> None:
    _check_lab_run("ifdl_sdof_sine.toml")


@pytest.mark.parametrize("name", ["ifdl_sdof_elcentro.toml", "ifdl_sdof_kobe.toml"])
def test_sdof_record_lab_runs_to_completion_needs_shared_records(
    records_dir: Path, name: str
) -> None:
    _check_lab_run(name)


def test_motor_force_saturation_is_reported() -> None:
    config = _config("ifdl_sdof_sine_lab.toml")
    config["lab"]["motor_force"] = "5 kN"
    config["run"]["duration"] = "3 s"
    test = prepare(config, EXAMPLES)
    result = run_virtual(test.method, test.n_steps)
    saturation = [e for e in result.events if e.kind == "saturation"]
    assert saturation and "5.00 kN" in saturation[0].message
    assert "ticks" in saturation[-1].message
    assert np.max(np.abs(result["shaker_force"])) <= 5e3 * (1 + 1e-9)
    assert result.n_steps == test.n_steps


def _sine_ideal(limits: dict | None) -> dict:
    config = _config("ifdl_sdof_sine.toml")
    config["lab"]["washout"] = "0 Hz"  # 000's law alone: no centring force after the ramp
    if limits is not None:
        config["limits"] = limits
    return config


def test_limit_trip_ends_run_and_keeps_every_sample(tmp_path: Path) -> None:
    free = prepare(_sine_ideal(None), EXAMPLES)
    reference = run_virtual(free.method, free.n_steps)
    limited = prepare(_sine_ideal({"slab_stroke": "0.5 cm", "ramp_time": "0.1 s"}), EXAMPLES)
    result = run_virtual(limited.method, limited.n_steps)
    trips = [e for e in result.events if e.kind == "limit_trip"]
    assert len(trips) == 1 and "slab stroke" in trips[0].message
    k_trip = round(trips[0].time / result.dt)
    first_over = int(np.argmax(np.abs(reference["slab_displacement"][0]) > 0.005))
    assert k_trip == first_over  # tripped on the first sample over the limit
    assert result.n_steps == k_trip + 100 + 1  # the 0.1 s ramp-down is recorded too
    path = result.save(tmp_path / "trip.h5")
    loaded = Result.load(path)
    assert loaded.n_steps == result.n_steps and loaded.events == result.events
    for name in ("slab_displacement", "damper_force", "structure_displacement"):
        np.testing.assert_allclose(
            loaded[name][0, : k_trip + 1], reference[name][0, : k_trip + 1], rtol=0, atol=1e-15
        )
    # the ramp-down brings the motor force to zero
    assert loaded["shaker_force"][0, -1] == 0.0
    ramp = np.abs(loaded["shaker_force"][0, k_trip + 1 :])
    assert np.all(ramp <= np.abs(loaded["shaker_force"][0, k_trip]) + 1e-9)


def test_ideal_lab_motor_force_limit_trips() -> None:
    config = _sine_ideal({"motor_force": "8 kN"})
    test = prepare(config, EXAMPLES)
    result = run_virtual(test.method, test.n_steps)
    assert [e.kind for e in result.events] == ["limit_trip"]
    assert "motor force" in result.events[0].message
    assert result.n_steps < test.n_steps


def test_lab_with_shaker_trips_on_shaker_velocity() -> None:
    config = _config("ifdl_sdof_sine_lab.toml")
    config["limits"] = {"preset": "table_5_1", "shaker_velocity": "40 kine"}
    test = prepare(copy.deepcopy(config), EXAMPLES)
    result = run_virtual(test.method, test.n_steps)
    trips = [e for e in result.events if e.kind == "limit_trip"]
    assert trips and "shaker velocity" in trips[0].message
    assert result.n_steps < test.n_steps
