"""Pre-run guards: sampling of the excitation, recording memory."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hybridlab.engine import guards
from hybridlab.errors import ConfigError
from hybridlab.signals.generators import band_limited_white_noise
from hybridlab.structures import (
    LinearStructure,
    shear_building,
)

OMEGA_1HZ = 2.0 * math.pi


def _jds_like_building() -> LinearStructure:
    """8 floors of 32.62 t (the 163.1 t / 5 of 000 Table 5.10) on 80 MN/m stories (≈ 15.5 Hz)."""
    return shear_building(np.full(8, 163.1e3 / 5), np.full(8, 8.0e7))


def _printed_limit(err: ConfigError) -> float:
    match = re.search(r"a time step below ([0-9.eE+-]+) s", err.expected)
    assert match, err.expected
    return float(match.group(1))


# ----------------------------------------------------------------------------- sampling


def test_samples_per_period_warning_at_9_but_not_at_11() -> None:
    text = guards.samples_per_period_warning(OMEGA_1HZ, 1.0 / 9.0)
    assert text is not None
    assert "9 samples per period" in text and "run.dt <= 0.1 s" in text
    assert guards.samples_per_period_warning(OMEGA_1HZ, 1.0 / 11.0) is None


def test_excitation_frequency_at_nyquist_warns_and_a_fine_step_does_not() -> None:
    # a 1 Hz sine sampled at 0.5 s falls on its zeros: the samples cannot show it
    samples = np.sin(2.0 * np.pi * 1.0 * np.arange(41) * 0.5)
    assert np.max(np.abs(samples)) < 1e-13
    text = guards.excitation_frequency_warning(1.0, 0.5)
    assert text is not None
    assert "1 Hz" in text and "Nyquist frequency 1 Hz" in text and "run.dt <=" in text
    assert guards.excitation_frequency_warning(1.0, 1e-3) is None
    few = guards.excitation_frequency_warning(1.0, 1.0 / 3.0)  # 3 samples a period, < 4
    assert few is not None and "3 samples per period" in few


def test_nyquist_warning_on_white_noise_but_not_on_band_limited_records() -> None:
    rng = np.random.default_rng(7)
    text = guards.nyquist_warning(rng.standard_normal((2, 20_000)), 1e-3)
    assert text is not None and "Nyquist frequency 500 Hz" in text and "run.dt" in text
    t = np.arange(20_001) * 1e-3
    assert guards.nyquist_warning(np.sin(2.0 * np.pi * 1.0 * t), 1e-3) is None
    filtered = band_limited_white_noise(1.0, 0.5, 400.0, 20.0, 1e-3, seed=3).acceleration
    assert guards.nyquist_warning(filtered, 1e-3) is None
    near = np.sin(2.0 * np.pi * 475.0 * t)  # 0.95 f_N
    near_text = guards.nyquist_warning(near, 1e-3)
    assert near_text is not None
    peak = float(re.search(r"peak there at ([0-9.]+) Hz", near_text).group(1))
    assert abs(peak - 475.0) < 1.0  # within one bin (1000/1024 Hz) of the tone


# ----------------------------------------------------------------------------- memory


def test_recording_bytes_is_the_product() -> None:
    assert guards.recording_bytes(1000, 4, 3) == 96_000
    assert guards.recording_bytes(1000, 4, 3, itemsize=4) == 48_000
    with pytest.raises(ConfigError):
        guards.recording_bytes(-1, 4, 3)


def test_check_memory_refuses_and_suggests_a_log_interval_that_fits() -> None:
    n, batch, values, dt = 100_001, 64, 12, 1e-3
    available = 200 * 1024**2  # 200 MiB; the full-rate recording is ~0.57 GiB
    assert guards.recording_bytes(n, batch, values) > 0.8 * available
    with pytest.raises(ConfigError) as info:
        guards.check_memory(n, batch, values, dt, available=available)
    err = info.value
    assert err.key == "run.duration"
    assert "GiB" in err.expected
    interval = float(re.search(r"run\.log_interval to ([0-9.eE+-]+) s", err.expected).group(1))
    every = round(interval / dt)
    assert every >= 2 and abs(interval / dt - every) < 1e-9 * every  # a whole multiple of dt
    fits = guards.recording_bytes(-(-n // every), batch, values) <= 0.8 * available
    tighter = guards.recording_bytes(-(-n // (every - 1)), batch, values) <= 0.8 * available
    assert fits and not tighter  # the smallest whole multiple that fits
    guards.check_memory(n, batch, values, dt, available=available, log_interval=interval)
    duration = float(re.search(r"run\.duration to ([0-9.eE+-]+) s", err.expected).group(1))
    ticks = round(duration / dt) + 1
    assert guards.recording_bytes(ticks, batch, values) <= 0.8 * available
    assert guards.recording_bytes(ticks + 1, batch, values) > 0.8 * available


def test_check_memory_with_a_log_interval_names_that_key_and_accepts_what_fits() -> None:
    with pytest.raises(ConfigError) as info:
        guards.check_memory(100_001, 64, 12, 1e-3, available=10 * 1024**2, log_interval=0.002)
    assert info.value.key == "run.log_interval"
    guards.check_memory(100_001, 64, 12, 1e-3, available=1024**3)  # 0.57 GiB of 0.8 GiB
    with pytest.raises(ConfigError, match="whole multiple"):
        guards.check_memory(1000, 1, 1, 1e-3, available=1024**3, log_interval=0.0025)


def test_available_memory_is_positive_here() -> None:
    free = guards.available_memory()
    if free is None:
        pytest.skip("no memory information on this system")
    assert free > 0
