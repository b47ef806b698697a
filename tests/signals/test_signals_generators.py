"""Generators checked against closed forms and independent scipy implementations."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.signals import (
    band_limited_white_noise,
    kanai_tajimi,
    sine,
    sweep,
    synthetic_earthquake,
)


def test_sine_values_and_grid() -> None:
    motion = sine(amplitude=2.0, frequency=1.25, duration=4.0, dt=0.01)
    assert motion.n == 401 and motion.dt == 0.01
    assert motion.acceleration[0] == 0.0
    assert motion.acceleration[20] == pytest.approx(2.0, rel=1e-12)  # t = 0.2 s: quarter cycle
    assert motion.acceleration[60] == pytest.approx(-2.0, rel=1e-12)  # t = 0.6 s
    np.testing.assert_allclose(
        motion.acceleration, 2.0 * np.sin(2.0 * np.pi * 1.25 * np.arange(401) * 0.01), atol=1e-14
    )


def test_sine_ramp_and_phase() -> None:
    motion = sine(amplitude=0.05, frequency=1.0, duration=5.0, dt=0.005, ramp=2.0, phase=np.pi / 2)
    t = motion.time
    # cos(2π t) with the linear ramp t/2 up to 2 s
    expected = 0.05 * np.minimum(t / 2.0, 1.0) * np.cos(2.0 * np.pi * t)
    np.testing.assert_allclose(motion.acceleration, expected, atol=1e-15)
    assert motion.acceleration[200] == pytest.approx(0.05 * 0.5)  # t = 1 s
    assert motion.acceleration[800] == pytest.approx(0.05)  # t = 4 s
    assert motion.peak == pytest.approx(0.05)


@pytest.mark.parametrize(
    ("method", "scipy_method"), [("linear", "linear"), ("log", "logarithmic")]
)
def test_sweep_matches_scipy_chirp(method: str, scipy_method: str) -> None:
    motion = sweep(0.1, 0.1, 5.0, duration=30.0, dt=0.002, method=method)
    t = motion.time
    # chirp is a cosine of the same phase; phi = -90 degrees turns it into a sine
    expected = 0.1 * scipy.signal.chirp(t, 0.1, 30.0, 5.0, method=scipy_method, phi=-90.0)
    np.testing.assert_allclose(motion.acceleration, expected, atol=1e-9)


def test_linear_sweep_instantaneous_frequency_from_zero_crossings() -> None:
    f0, f1, big_t = 1.0, 10.0, 10.0
    motion = sweep(1.0, f0, f1, duration=big_t, dt=1e-4)
    a, t = motion.acceleration, motion.time
    idx = np.flatnonzero(np.signbit(a[:-1]) != np.signbit(a[1:]))
    idx = idx[idx > 0]
    # linear interpolation of each crossing time
    tc = t[idx] - a[idx] * (t[idx + 1] - t[idx]) / (a[idx + 1] - a[idx])
    f_measured = 0.5 / np.diff(tc)  # half a period between crossings
    t_mid = 0.5 * (tc[1:] + tc[:-1])
    np.testing.assert_allclose(f_measured, f0 + (f1 - f0) * t_mid / big_t, rtol=2e-3)


def test_log_sweep_ends_at_the_requested_frequencies() -> None:
    f0, f1, big_t = 0.5, 8.0, 20.0
    motion = sweep(1.0, f0, f1, duration=big_t, dt=1e-4, method="log")
    a, t = motion.acceleration, motion.time
    idx = np.flatnonzero(np.signbit(a[:-1]) != np.signbit(a[1:]))
    idx = idx[idx > 0]
    tc = t[idx] - a[idx] * (t[idx + 1] - t[idx]) / (a[idx + 1] - a[idx])
    f_measured = 0.5 / np.diff(tc)
    t_mid = 0.5 * (tc[1:] + tc[:-1])
    np.testing.assert_allclose(f_measured, f0 * (f1 / f0) ** (t_mid / big_t), rtol=2e-3)


def test_band_limited_noise_rms_band_and_seed() -> None:
    motion = band_limited_white_noise(0.2, 1.0, 10.0, duration=40.0, dt=0.01, seed=7)
    a = motion.acceleration
    assert np.sqrt(np.mean(a**2)) == pytest.approx(0.2, rel=1e-12)
    spectrum = np.abs(np.fft.rfft(a))
    freq = np.fft.rfftfreq(a.size, 0.01)
    inside = (freq >= 1.0) & (freq <= 10.0)
    assert np.max(spectrum[~inside]) < 1e-10 * np.max(spectrum[inside])
    # a white band: the power in the lower and upper halves of the band is similar
    lower = np.sum(spectrum[(freq >= 1.0) & (freq < 5.5)] ** 2)
    upper = np.sum(spectrum[(freq >= 5.5) & (freq <= 10.0)] ** 2)
    assert lower / upper == pytest.approx(1.0, abs=0.15)
    again = band_limited_white_noise(0.2, 1.0, 10.0, duration=40.0, dt=0.01, seed=7)
    np.testing.assert_array_equal(again.acceleration, a)
    other = band_limited_white_noise(0.2, 1.0, 10.0, duration=40.0, dt=0.01, seed=8)
    assert not np.allclose(other.acceleration, a)


def _reference_envelope(t: np.ndarray, t1: float, strong: float, c: float) -> np.ndarray:
    out = np.ones_like(t)
    out[t < t1] = (t[t < t1] / t1) ** 2
    late = t > t1 + strong
    out[late] = np.exp(-c * (t[late] - t1 - strong))
    return out


def test_kanai_tajimi_matches_lsim_of_the_filter() -> None:
    peak, duration, dt, seed = 0.5, 10.0, 0.01, 11
    wg, zg, env = 12.0, 0.4, (1.0, 3.0, 0.5)
    motion = kanai_tajimi(peak, duration, dt, seed, omega_g=wg, zeta_g=zg, envelope=env)
    t = np.arange(1001) * dt
    white = np.random.default_rng(seed).standard_normal(t.size)
    # absolute acceleration of the soil oscillator x'' + 2ζω x' + ω² x = -w: -(2ζω x' + ω² x)
    system = scipy.signal.StateSpace(
        np.array([[0.0, 1.0], [-(wg**2), -2.0 * zg * wg]]),
        np.array([[0.0], [-1.0]]),
        np.array([[-(wg**2), -2.0 * zg * wg]]),
        np.array([[0.0]]),
    )
    _, y, _ = scipy.signal.lsim(system, white, t, interp=False)
    expected = _reference_envelope(t, *env) * y
    expected *= peak / np.max(np.abs(expected))
    np.testing.assert_allclose(motion.acceleration, expected, rtol=1e-7, atol=1e-9 * peak)
    assert motion.peak == pytest.approx(peak, rel=1e-14)


def test_kanai_tajimi_peak_and_seed_reproducibility() -> None:
    a = kanai_tajimi(1.2, 8.0, 0.005, seed=3)
    b = kanai_tajimi(1.2, 8.0, 0.005, seed=3)
    c = kanai_tajimi(1.2, 8.0, 0.005, seed=4)
    assert a.peak == pytest.approx(1.2, rel=1e-14)
    np.testing.assert_array_equal(a.acceleration, b.acceleration)
    assert not np.allclose(a.acceleration, c.acceleration)
    assert a.acceleration[0] == 0.0  # envelope (t/t_rise)² is zero at t = 0


def test_synthetic_earthquake_defaults() -> None:
    motion = synthetic_earthquake()
    assert motion.name == "synthetic KT 30 gal"
    assert motion.dt == 0.005 and motion.n == 4001
    assert motion.duration == pytest.approx(20.0)
    assert motion.peak == pytest.approx(0.30, rel=1e-14)
    np.testing.assert_array_equal(
        motion.acceleration, synthetic_earthquake(seed=2024).acceleration
    )
    assert not np.allclose(synthetic_earthquake(seed=1).acceleration, motion.acceleration)


@pytest.mark.parametrize(
    ("call", "key"),
    [
        (lambda: sine(1.0, 0.0, 1.0, 0.01), "frequency"),
        (lambda: sine(1.0, 1.0, 1.0, -0.01), "dt"),
        (lambda: sine(1.0, 1.0, 1.0, 0.01, ramp=-1.0), "ramp"),
        (lambda: sweep(1.0, 0.0, 1.0, 1.0, 0.01, method="log"), "f_start"),
        (lambda: sweep(1.0, 1.0, 2.0, 1.0, 0.01, method="cubic"), "method"),
        (lambda: band_limited_white_noise(1.0, 5.0, 2.0, 1.0, 0.01, seed=1), "f_high"),
        (lambda: band_limited_white_noise(0.0, 1.0, 2.0, 1.0, 0.01, seed=1), "rms"),
        (lambda: band_limited_white_noise(1.0, 1.0, 2.0, 1.0, 0.01, seed=-1), "seed"),
        (lambda: kanai_tajimi(0.3, 5.0, 0.01, seed=1, zeta_g=0.0), "zeta_g"),
        (lambda: kanai_tajimi(0.3, 5.0, 0.01, seed=1, envelope=(1.0, 2.0)), "envelope"),
        (lambda: kanai_tajimi(0.3, 5.0, 0.01, seed=1, envelope=(1.0, 2.0, -1.0)), "decay"),
    ],
)
def test_invalid_generator_parameters(call: object, key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        call()  # type: ignore[operator]
