"""PID tuning by simulation (000 §5.3)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.signal

from hybridlab.analysis.shaker_loop_response import closed_loop_response
from hybridlab.analysis.shaker_loop_stability import gain_margins_db
from hybridlab.analysis.shaker_tuning import tune_shaker_gains
from hybridlab.control.filters import chebyshev_bandpass
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import closed_loop_simulation
from hybridlab.errors import ConfigError

DT = 1e-3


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
