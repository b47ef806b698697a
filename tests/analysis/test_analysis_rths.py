"""RTHS analysis: the critical delay of a split SDOF against simulation, and J1–J9."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.analysis.rths import (
    benchmark_criteria,
    critical_delay,
    crossings,
    estimate_delay,
    lagged_correlations,
    split_sdof_growth_rates,
    stability_windows,
)

M, F, ZETA = 1000.0, 1.0, 0.02  # the SDOF of the acceptance: 1 Hz, 2 % damping
K = M * (2 * math.pi * F) ** 2
C = 2 * ZETA * M * 2 * math.pi * F


def zero_crossing(tau: np.ndarray, sigma: np.ndarray) -> float:
    """Delay where the growth rate changes sign, linear between whole-sample delays."""
    i = int(np.argmax(sigma > 0))
    assert i > 0 and np.all(sigma[:i] < 0) and np.all(sigma[i:] > 0)
    return float(tau[i - 1] - sigma[i - 1] * (tau[i] - tau[i - 1]) / (sigma[i] - sigma[i - 1]))


def test_crossings_solve_the_characteristic_equation() -> None:
    for share in (1.0, 0.5, 0.25):
        kn, ke = (1 - share) * K, share * K
        for w, theta, _ in crossings(M, C, kn, ke):
            for n in range(3):
                s = 1j * w
                tau = (theta + 2 * math.pi * n) / w
                residual = M * s**2 + C * s + kn + ke * np.exp(-s * tau)
                assert abs(residual) < 1e-9 * K


@pytest.mark.parametrize("share", [1.0, 0.5, 0.25])
def test_critical_delay_agrees_with_the_growth_rate_of_free_vibration(share: float) -> None:
    tau_c = critical_delay(M, C, (1 - share) * K, share * K)
    dt = tau_c / 20  # whole-sample delays around τ_c, the crossing interpolated
    tau, sigma = split_sdof_growth_rates(M, F, ZETA, share, np.arange(16, 24), dt, periods=60)
    assert zero_crossing(tau, sigma) == pytest.approx(tau_c, rel=0.02)


def test_no_crossing_below_twice_the_damping_ratio_and_stable_at_any_delay() -> None:
    share = 0.03  # k_e/k below 2ζ = 0.04
    assert critical_delay(M, C, (1 - share) * K, share * K) == math.inf
    assert stability_windows(M, C, (1 - share) * K, share * K, 5.0) == [(0.0, 5.0)]
    dt = 2e-3
    _, sigma = split_sdof_growth_rates(M, F, ZETA, share, np.array([5, 60, 250, 600]), dt)
    assert np.all(sigma < 0)


def test_stability_returns_at_longer_delays_when_the_specimen_is_the_smaller_spring() -> None:
    share = 0.25  # k_e < k_n
    kn, ke = (1 - share) * K, share * K
    windows = stability_windows(M, C, kn, ke, 2.0)
    assert len(windows) >= 2
    (start, end) = windows[1]
    assert critical_delay(M, C, kn, ke) == pytest.approx(windows[0][1])
    dt = 2e-3
    inside = round(0.5 * (start + end) / dt)
    before = round(0.5 * (windows[0][1] + start) / dt)
    _, sigma = split_sdof_growth_rates(M, F, ZETA, share, np.array([before, inside]), dt)
    assert sigma[0] > 0 > sigma[1]


def sines(lag: int, n: int = 40960, dt: float = 1 / 4096) -> tuple[np.ndarray, np.ndarray]:
    """A 2 Hz sine ``y`` over whole periods and ``x`` the same sine ``lag`` samples late."""
    t = np.arange(n) * dt
    w = 2 * math.pi * 2.0
    return np.sin(w * (t - lag * dt)), np.sin(w * t)


def test_j1_to_j9_against_closed_forms() -> None:
    dt = 1 / 4096
    lag = 20
    xm, y1 = sines(lag)
    eps = np.array([0.0, 0.10, 0.25])
    y = np.stack([y1, 2.0 * y1, 3.0 * y1])
    r = y / (1.0 + eps)[:, None]
    j = benchmark_criteria(xm, y, r, dt)
    phase = 2 * math.pi * 2.0 * lag * dt
    assert j["J1"] == round(lag * dt * 1e3, 1)
    # |e^{-jφ} − 1| = 2 sin(φ/2) for the RMS ratio and (over whole periods) the peak
    assert j["J2"] == pytest.approx(200 * math.sin(phase / 2), rel=1e-3)
    assert j["J3"] == pytest.approx(200 * math.sin(phase / 2), rel=1e-3)
    assert j["J4"] == pytest.approx(j["J2"], rel=1e-9)  # r1 = y1
    assert j["J6"] == pytest.approx(100 * eps[1], rel=1e-9)
    assert j["J7"] == pytest.approx(100 * eps[2], rel=1e-9)
    assert j["J8"] == pytest.approx(100 * eps[1], rel=1e-9)
    assert j["J9"] == pytest.approx(100 * eps[2], rel=1e-9)


def test_j1_is_the_best_correlated_lag_and_the_delay_estimate_interpolates() -> None:
    dt = 1 / 4096
    t = np.arange(40960) * dt
    rng = np.random.default_rng(2)
    y1 = np.convolve(rng.normal(size=t.size), np.ones(40) / 40, mode="same")
    late = 12.4  # samples: a fractional delay by linear interpolation
    xm = np.interp(t - late * dt, t, y1, left=0.0)
    y = np.stack([y1, y1, y1])
    assert benchmark_criteria(xm, y, y, dt)["J1"] == round(12 * dt * 1e3, 1)
    assert estimate_delay(y1, xm, dt, 49) == pytest.approx(late * dt, abs=0.1 * dt)


def test_lagged_correlations_equal_numpy_corrcoef() -> None:
    rng = np.random.default_rng(5)
    x, y = rng.normal(size=3000), rng.normal(size=3000)
    x[7:] += 0.8 * y[:-7]
    got = lagged_correlations(x, y, 12)
    for j in range(12):
        assert got[j] == pytest.approx(np.corrcoef(x[j:], y[: x.size - j])[0, 1], abs=1e-10)
    assert int(np.argmax(got)) == 7
