"""The compiled RK4 stages of the plants: fourth order, and the formula's own rounding."""

from __future__ import annotations

import numpy as np

from hybridlab.runge_kutta import rk4_advance, rk4_point, rk4_points, rk4_sum


def riccati_step(y: float, h: float) -> float:
    """One step of ``ẏ = −y²`` on the scalar stages."""
    k1 = -(y**2)
    k2 = -(rk4_point(y, k1, 0, h) ** 2)
    k3 = -(rk4_point(y, k2, 1, h) ** 2)
    k4 = -(rk4_point(y, k3, 2, h) ** 2)
    return rk4_sum(y, k1, k2, k3, k4, h)


def test_the_scalar_stages_are_fourth_order_on_a_nonlinear_ode() -> None:
    # ẏ = −y², y(0) = y0  →  y(1) = y0 / (1 + y0)
    errors = []
    for steps in (10, 20, 40):
        y = 2.5
        for _ in range(steps):
            y = riccati_step(y, 1.0 / steps)
        errors.append(abs(y - 2.5 / 3.5))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 4.0, atol=0.3)


def test_the_array_stages_are_the_classical_tableau_to_the_last_bit() -> None:
    """``ẏ = A y`` (a damped oscillator) on the array stages against the formula written
    out here: ``y + h/2 k₁``, ``y + h/2 k₂``, ``y + h k₃``, ``y + h/6 (k₁ + 2k₂ + 2k₃ + k₄)``."""
    a = np.array([[0.0, 1.0], [-40.0, -0.4]])
    h = 0.01
    y = np.array([1e-2, -0.3])
    ks = [np.empty(2) for _ in range(4)]
    point = np.empty(2)
    want = y.copy()
    for _ in range(50):
        ks[0][:] = a @ y
        for stage in range(3):
            rk4_points(y, ks[stage], stage, h, point)
            ks[stage + 1][:] = a @ point
        rk4_advance(y, *ks, h)
        w1 = a @ want
        w2 = a @ (want + 0.5 * h * w1)
        w3 = a @ (want + 0.5 * h * w2)
        w4 = a @ (want + h * w3)
        want = want + h / 6.0 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
    np.testing.assert_array_equal(y, want)
