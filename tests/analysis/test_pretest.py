"""The pre-test check's estimates, against closed forms and a second computation."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.analysis.pretest import at_rest, compensated_delay, quantised_rms
from hybridlab.control.compensation import BENCHMARK_LEAD, Extrapolation, PhaseLead


def test_rest_statistics_recover_offset_drift_and_noise_of_a_line_plus_noise() -> None:
    rng = np.random.default_rng(7)
    t = np.arange(200_000) * 1e-3  # 200 s at 1 kHz
    a, b, sigma = 0.25, -3e-4, 0.02
    y = a + b * t + sigma * rng.standard_normal(t.size)
    c = at_rest(t, y, "x", "m")
    # the mean of a + b t over [0, T] is a + b T/2; the noise of the mean is σ/√N
    assert c.offset == pytest.approx(a + b * t.mean(), abs=5 * sigma / np.sqrt(t.size))
    # slope of a least-squares line: standard error σ / √(Σ (t − t̄)²)
    se = sigma / np.sqrt(np.sum((t - t.mean()) ** 2))
    assert c.drift == pytest.approx(b, abs=5 * se)
    assert c.noise_rms == pytest.approx(sigma, rel=0.01)  # not inflated by the drift
    assert c.peak == pytest.approx(np.max(np.abs(y)))


@pytest.mark.parametrize("ratio", [0.2, 0.5, 1.0, 3.0])
def test_quantised_noise_rms_equals_a_monte_carlo_of_the_a_d(ratio: float) -> None:
    """RMS of σ z rounded to steps of Δ: the series against 4·10⁶ rounded draws."""
    step = 1.0
    sigma = ratio * step
    z = np.random.default_rng(3).standard_normal(4_000_000)
    read = step * np.round(sigma * z / step)
    assert quantised_rms(sigma, step) == pytest.approx(np.sqrt(np.mean(read**2)), rel=0.005)


def test_quantised_noise_rms_limits() -> None:
    assert quantised_rms(0.02, 0.0) == 0.02  # no A/D
    # σ ≫ Δ: Sheppard's correction √(σ² + Δ²/12)
    assert quantised_rms(50.0, 1.0) == pytest.approx(np.sqrt(2500 + 1 / 12), rel=1e-6)


def test_delay_each_compensator_is_designed_for() -> None:
    dt = 1 / 4096
    _, lo, hi = compensated_delay(Extrapolation(dt, delay=0.012, order=2))
    assert lo == hi == 0.012
    # phase lead (A s + B)/(s + C): ∠ = atan(Aω/B) − atan(ω/C) ≈ ω (A/B − 1/C)
    a, b, c = BENCHMARK_LEAD
    _, lo, _ = compensated_delay(PhaseLead(dt, lead=BENCHMARK_LEAD))
    w = 2 * np.pi * 0.1
    assert lo == pytest.approx((np.arctan(a * w / b) - np.arctan(w / c)) / w, rel=1e-4)
    # the benchmark's sample controller closes a PI loop: not judged on the open plant
    assert compensated_delay(PhaseLead.benchmark(dt))[1] is None
    assert compensated_delay(None)[1:] == (0.0, 0.0)
