"""PID tuning by simulation (000 §5.3)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from hybridlab.analysis.shaker_loop_response import closed_loop_response
from hybridlab.analysis.shaker_loop_stability import closed_loop_state_space, gain_margins_db
from hybridlab.analysis.shaker_tuning import (
    closed_loop_simulation,
    tune_shaker_gains,
    tuning_lab,
)
from hybridlab.config import load_test
from hybridlab.control.filters import chebyshev_bandpass
from hybridlab.control.pid import PIDGains
from hybridlab.engine.executor import run_virtual
from hybridlab.errors import ConfigError, HybridlabError

DT = 1e-3
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _command(seconds: float = 6.0) -> np.ndarray:
    """Three sines in 1-3 Hz, 0.85 m/s peak, with 0.5 s cosine tapers at both ends."""
    t = np.arange(int(seconds / DT)) * DT
    v = (
        0.45 * np.sin(2 * np.pi * 1.0 * t)
        + 0.25 * np.sin(2 * np.pi * 1.7 * t + 0.4)
        + 0.15 * np.sin(2 * np.pi * 2.6 * t + 1.1)
    )
    ramp = np.clip(np.minimum(t, t[-1] - t) / 0.5, 0.0, 1.0)
    return v * 0.5 * (1.0 - np.cos(np.pi * ramp))


def test_tuning_lowers_the_error_and_keeps_the_gain_margin() -> None:
    command = _command()
    result = tune_shaker_gains(command, DT, max_evaluations=32, reference="prefiltered")
    assert result.evaluations <= 32
    assert result.stability.stable
    assert result.stability.gain_margin_db >= 2.5
    assert gain_margins_db(result.gains, DT) >= 2.5 - 0.01
    assert result.velocity_error_std < 0.9 * result.initial_error_std
    # Both standard deviations recomputed from the loop simulation, against the
    # pre-filtered command P v_cmd that the loop tracks (scipy's sosfilt for P).
    sos, gain = chebyshev_bandpass(1.0 / DT)
    reference = gain * scipy.signal.sosfilt(sos, command)
    for gains, std in (
        (result.gains, result.velocity_error_std),
        (PIDGains.table_5_2(), result.initial_error_std),
    ):
        realised = closed_loop_simulation(command, gains, DT)[0]
        assert np.std(reference - realised) == pytest.approx(std, rel=1e-9)
    errors = [step.error_std for step in result.history]
    assert all(b <= a for a, b in itertools.pairwise(errors))
    # Untuned gains are untouched.
    assert result.gains.kg1 == -1.0 and result.gains.kdi == 0.8


def test_tuning_against_the_raw_command() -> None:
    command = _command()
    result = tune_shaker_gains(command, DT, max_evaluations=16, max_peak_db=4.0)
    realised = closed_loop_simulation(command, result.gains, DT)[0]
    assert np.std(command - realised) == pytest.approx(result.velocity_error_std, rel=1e-9)
    assert result.velocity_error_std <= result.initial_error_std
    f = np.geomspace(0.1, 450.0, 2000)
    peak = np.max(np.abs(closed_loop_response(f, result.gains, DT)))
    assert 20 * np.log10(peak) <= 4.0 + 0.05  # the resonant-peak constraint holds


def test_tuning_rejects_bad_requests() -> None:
    command = _command(1.0)
    with pytest.raises(ConfigError):
        tune_shaker_gains(command, DT, tune=("kg1",))
    with pytest.raises(ConfigError):
        tune_shaker_gains(command, DT, initial=PIDGains(-1.0, 1.0, 0.0, 1.0, 1.0, 1.0))
    with pytest.raises(ConfigError):
        tune_shaker_gains(command[:, None], DT)
    with pytest.raises(ConfigError):
        tune_shaker_gains(command, DT, reference="filtered")


def test_tuning_runs_the_loop_on_the_tests_own_rig() -> None:
    """``tune``'s lab is the test's slab, shaker mass and specimen with the Eq. (4.7) drive;
    a run on it of the ideal test's velocity command is the loop of the state space
    assembled from the blocks (scipy's dlsim): the rig it stands on does not enter it."""
    test = load_test(EXAMPLES / "ifdl_sdof_sine.toml")
    side = test.method.side
    lab = tuning_lab(test.method.dt, side)
    assert lab.plant.slab == side.plant.slab and lab.plant.shaker_mass == side.plant.shaker_mass
    assert lab.specimen is side.specimen and type(lab.specimen).__name__ == "GavinMRDamper"
    assert lab.plant.motor_force is None and not lab.sensors and not lab.dac
    command = run_virtual(test.method).signals["shaker_velocity_command"][0]
    realised = closed_loop_simulation(command, PIDGains.table_5_2(), DT, lab=lab)[0]
    a, b, c, d = closed_loop_state_space(PIDGains.table_5_2(), DT)
    _, expected, _ = scipy.signal.dlsim((a, b, c, d, DT), command)
    np.testing.assert_allclose(realised, expected[:, 0], rtol=1e-9, atol=1e-9 * 0.05)
    assert np.abs(realised).max() > 0.04  # the sine's command is about 5 kine


def test_tuning_refuses_a_side_that_is_not_the_ifdl_rig() -> None:
    test = load_test(EXAMPLES / "rths_benchmark_case1.toml")
    with pytest.raises(HybridlabError, match="simulated on the virtual IFDL rig"):
        tuning_lab(test.method.dt, test.method.side)
