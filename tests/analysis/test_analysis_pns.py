"""PNS impulse maxima, 000 Eq. (6.13)–(6.15), against a simulation of Eq. (6.3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from hybridlab.analysis.pns import (
    frequency_ratio_and_damping,
    impulse_maxima,
    impulse_response,
    index_j,
    printed_maxima,
)

OMEGA = 2 * np.pi * 0.55
GAMMAS = np.linspace(-0.9, 2.0, 8)
HS = np.array([0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.7, 0.8, 0.866, 0.9, 0.95])


def simulated_maxima(gamma: float, h: float) -> tuple[float, float, float]:
    """Peaks of |x|, |v|, |a_abs| after z̈ = δ(t): free vibration from x = 0, v = −1."""
    w1 = np.sqrt(1 + gamma) * OMEGA
    a_mat = np.array([[0.0, 1.0], [-(w1**2), -2 * h * w1]])
    span = 2.0 * np.pi / (w1 * np.sqrt(max(1 - h * h, 1e-3)))
    n = 8000
    step = expm(a_mat * span / n)
    y = np.empty((n + 1, 2))
    y[0] = (0.0, -1.0)
    for i in range(n):
        y[i + 1] = step @ y[i]
    acc = -(w1**2) * y[:, 0] - 2 * h * w1 * y[:, 1]
    return np.abs(y[:, 0]).max(), np.abs(y[:, 1]).max(), np.abs(acc).max()


@pytest.mark.parametrize("h", HS)
def test_true_maxima_match_simulation_on_the_grid(h: float) -> None:
    x_true, v_true, a_true = impulse_maxima(GAMMAS, h, OMEGA)
    x_eq, _, a_eq = printed_maxima(GAMMAS, h, OMEGA)
    for i, g in enumerate(GAMMAS):
        xs, vs, acs = simulated_maxima(g, h)
        assert x_true[i] == pytest.approx(xs, rel=1e-3)
        assert abs(x_eq[i]) == pytest.approx(xs, rel=0.01)  # Eq. 6.13 holds for 0 < h < 1
        assert v_true[i] == pytest.approx(vs, rel=1e-6)
        assert a_true[i] == pytest.approx(acs, rel=1e-3)
        if h <= 0.5:
            assert abs(a_eq[i]) == pytest.approx(acs, rel=0.01)  # Eq. 6.15 holds for h ≤ 1/2


def test_the_printed_slips() -> None:
    """Eq. 6.14 exceeds 1 below h = 1/√2; Eq. 6.15 is high below √3/2 and low above."""
    _, v_eq, a_eq = printed_maxima(0.0, np.array([0.3, 0.6, 0.7, 0.9]), OMEGA)
    assert abs(v_eq[0]) > 1.2
    _, _, a_true = impulse_maxima(0.0, np.array([0.3, 0.6, 0.7, 0.9]), OMEGA)
    ratio = np.abs(a_eq) / a_true
    assert ratio[1] > 1.05 and ratio[2] > 1.4
    assert ratio[3] < 0.1
    at_08 = np.abs(printed_maxima(0.0, 0.8, OMEGA)[2]) / impulse_maxima(0.0, 0.8, OMEGA)[2]
    assert at_08 == pytest.approx(3.14, abs=0.01)  # +214 % at h = 0.8, more towards √3/2
    hs = np.linspace(0.87, 0.99, 50)
    low = np.abs(printed_maxima(0.0, hs, OMEGA)[2]) / impulse_maxima(0.0, hs, OMEGA)[2]
    assert np.all((low > 0.02) & (low < 0.04))  # about 97 % too low above √3/2


def test_overdamped_acceleration_is_the_initial_value() -> None:
    w1 = np.sqrt(1.5) * OMEGA
    h = 1.4
    a_mat = np.array([[0.0, 1.0], [-(w1**2), -2 * h * w1]])
    step = expm(a_mat * 1e-3)
    ys = np.empty((10001, 2))
    ys[0] = (0.0, -1.0)
    for i in range(10000):
        ys[i + 1] = step @ ys[i]
    acc = np.abs(-(w1**2) * ys[:, 0] - 2 * h * w1 * ys[:, 1]).max()
    assert impulse_maxima(0.5, h, OMEGA)[2] == pytest.approx(acc, rel=1e-9)


def test_response_formula_and_ratios() -> None:
    t = np.linspace(1e-4, 5, 200)
    x, v, _ = impulse_response(t, 0.3, 0.2, OMEGA)
    assert np.gradient(x, t)[50:150] == pytest.approx(-v[50:150], rel=2e-2, abs=1e-3)
    gamma, h = frequency_ratio_and_damping(
        24.853e3, 24.853e3 * OMEGA**2, 0.0, -0.5 * 24.853e3 * OMEGA**2, 0.0
    )
    assert gamma == pytest.approx(-0.5) and h == pytest.approx(0.0)
    assert index_j(1e3, 2.0, 61.17e3) == pytest.approx(1e3 + 122.34e3)
