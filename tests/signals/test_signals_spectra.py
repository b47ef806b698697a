"""Fourier amplitude spectrum and response spectra against closed forms and scipy.lsim."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.signals import (
    GroundMotion,
    band_limited_white_noise,
    fourier_amplitude_spectrum,
    response_spectrum,
    sine,
)


def test_fas_of_a_sine_is_amplitude_times_duration_over_two() -> None:
    amplitude, f, dt, n = 3.0, 2.5, 0.01, 2000  # T = 20 s, 50 cycles
    t = np.arange(n) * dt
    freq, amp = fourier_amplitude_spectrum(amplitude * np.sin(2 * np.pi * f * t), dt)
    assert freq.shape == amp.shape == (n // 2 + 1,)
    np.testing.assert_allclose(freq[1], 1.0 / (n * dt))
    k = int(np.argmax(amp))
    assert freq[k] == pytest.approx(f)
    assert amp[k] == pytest.approx(amplitude * n * dt / 2.0, rel=1e-12)


def test_fas_of_a_rectangular_pulse_is_the_continuous_transform() -> None:
    # x = h on [0, w): |X(f)| = h w |sinc(f w)|, sampled finely
    h, w, dt = 2.0, 0.5, 1e-4
    x = np.zeros(200_000)
    x[: round(w / dt)] = h
    freq, amp = fourier_amplitude_spectrum(x, dt)
    low = freq <= 10.0
    np.testing.assert_allclose(amp[low], h * w * np.abs(np.sinc(freq[low] * w)), atol=2e-4)


def test_fas_batch_axis() -> None:
    dt = 0.01
    x = np.random.default_rng(0).standard_normal((3, 256))
    _, amp = fourier_amplitude_spectrum(x, dt)
    assert amp.shape == (3, 129)
    np.testing.assert_allclose(amp[1], fourier_amplitude_spectrum(x[1], dt)[1])
    with pytest.raises(ConfigError):
        fourier_amplitude_spectrum(np.ones((2, 2, 2)), dt)


def _lsim_sdof(motion: GroundMotion, period: float, zeta: float) -> tuple[float, float, float]:
    w = 2.0 * np.pi / period
    system = scipy.signal.StateSpace(
        np.array([[0.0, 1.0], [-(w**2), -2.0 * zeta * w]]),
        np.array([[0.0], [-1.0]]),
        np.array([[1.0, 0.0], [0.0, 1.0], [-(w**2), -2.0 * zeta * w]]),
        np.zeros((3, 1)),
    )
    # default interp=True: exact for a piecewise-linear input (first-order hold)
    _, y, _ = scipy.signal.lsim(system, motion.acceleration, motion.time)
    return tuple(float(np.max(np.abs(y[:, i]))) for i in range(3))  # type: ignore[return-value]


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.05, 0.3])
def test_response_spectrum_matches_lsim(zeta: float) -> None:
    motion = band_limited_white_noise(1.0, 0.2, 20.0, duration=10.0, dt=0.01, seed=5)
    periods = np.array([0.05, 0.3, 1.0, 2.5])
    spec = response_spectrum(motion, periods, damping=zeta)
    w = 2.0 * np.pi / periods
    for i, period in enumerate(periods):
        sd, sv, sa = _lsim_sdof(motion, float(period), zeta)
        assert spec["sd"][i] == pytest.approx(sd, rel=1e-8)
        assert spec["sv"][i] == pytest.approx(sv, rel=1e-8)
        assert spec["sa"][i] == pytest.approx(sa, rel=1e-8)
    np.testing.assert_allclose(spec["psa"], w**2 * spec["sd"])
    np.testing.assert_allclose(spec["psv"], w * spec["sd"])
    np.testing.assert_array_equal(spec["periods"], periods)


def test_response_at_resonance_reaches_the_steady_amplitude() -> None:
    # a_g = a sin(ωt) at ω = ω_n: steady displacement amplitude a / (2 ζ ω²)
    period, zeta, amplitude = 0.8, 0.05, 0.3
    w = 2.0 * np.pi / period
    motion = sine(amplitude, 1.0 / period, duration=60.0, dt=period / 400.0)
    spec = response_spectrum(motion, [period], damping=zeta)
    steady = amplitude / (2.0 * zeta * w**2)
    assert spec["sd"][0] == pytest.approx(steady, rel=2e-3)
    assert spec["psa"][0] == pytest.approx(amplitude / (2.0 * zeta), rel=2e-3)


def test_rigid_oscillator_follows_the_ground() -> None:
    # T → 0: relative motion vanishes and the absolute acceleration equals the ground's
    motion = sine(0.5, 0.5, duration=10.0, dt=0.01)
    spec = response_spectrum(motion, [0.01], damping=0.05)
    assert spec["psa"][0] == pytest.approx(motion.peak, rel=1e-3)
    assert spec["sa"][0] == pytest.approx(motion.peak, rel=1e-3)


def test_response_spectrum_rejects_bad_arguments() -> None:
    motion = sine(1.0, 1.0, 1.0, 0.01)
    with pytest.raises(ConfigError, match="periods"):
        response_spectrum(motion, [0.0, 1.0])
    with pytest.raises(ConfigError, match="damping"):
        response_spectrum(motion, [1.0], damping=1.0)
    with pytest.raises(ConfigError, match="damping"):
        response_spectrum(motion, [1.0], damping=-0.1)
