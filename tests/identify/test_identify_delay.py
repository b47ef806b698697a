"""Delay estimates against signals delayed by an exact FFT phase shift."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify import FRF, estimate_delay, estimate_frf, phase_delay

DT = 1e-3  # s


def _delayed_pair(delays_samples: np.ndarray, n: int = 2**15) -> tuple[np.ndarray, np.ndarray]:
    """0.5-20 Hz band-limited noise and copies delayed by an FFT phase shift."""
    rng = np.random.default_rng(4)
    w = np.fft.rfft(rng.standard_normal(n))
    fr = np.fft.rfftfreq(n, DT)
    w[(fr < 0.5) | (fr > 20.0)] = 0.0
    cmd = np.fft.irfft(w, n)
    shift = np.exp(-2j * np.pi * fr[None, :] * delays_samples[:, None] * DT)
    meas = np.fft.irfft(w[None, :] * shift, n)
    return np.broadcast_to(cmd, meas.shape), meas


def test_integer_and_fractional_delays_batch() -> None:
    d = np.array([12.0, 12.37, 30.5, -3.6, 0.0])
    cmd, meas = _delayed_pair(d)
    tau = estimate_delay(cmd, meas, DT, max_lag=0.1)
    assert tau.shape == (5,)
    np.testing.assert_allclose(tau / DT, d, atol=0.02)
    single = estimate_delay(cmd[1], 2.0 * meas[1] + 1.0, DT, max_lag=0.1)
    assert single.shape == ()
    assert float(single) / DT == pytest.approx(12.37, abs=0.02)


def test_delay_outside_search_window_raises() -> None:
    cmd, meas = _delayed_pair(np.array([55.0]))
    with pytest.raises(HybridlabError):
        estimate_delay(cmd, meas, DT, max_lag=0.05)
    with pytest.raises(ConfigError):
        estimate_delay(cmd, meas, DT, max_lag=0.0)
    with pytest.raises(ConfigError):
        estimate_delay(cmd, meas[:, :-1], DT, max_lag=0.05)


def test_phase_delay_of_exact_delay_frf() -> None:
    f = np.linspace(0.1, 50.0, 500)
    tau = np.array([0.0123, 0.031])
    frf = FRF(f, np.exp(-2j * np.pi * f[None, :] * tau[:, None]))
    q = np.array([1.0, 7.5, 33.3])
    pd = phase_delay(frf, q)
    assert pd.shape == (2, 3)
    np.testing.assert_allclose(pd, np.broadcast_to(tau[:, None], (2, 3)), rtol=1e-4)
    with pytest.raises(ConfigError):
        phase_delay(frf, [0.0])


def test_phase_delay_of_estimated_frf() -> None:
    d = np.array([12.37, 25.0])
    cmd, meas = _delayed_pair(d)
    frf = estimate_frf(cmd, meas, DT, nperseg=4096)
    pd = phase_delay(frf, np.array([4.0, 8.0, 12.0, 16.0]))
    np.testing.assert_allclose(pd, np.broadcast_to(d[:, None] * DT, (2, 4)), atol=0.25 * DT)
