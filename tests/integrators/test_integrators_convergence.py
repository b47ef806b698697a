"""Observed order of accuracy against closed-form SDOF responses.

SDOF of 000 Table 5.5 (248.53 t, 1 Hz, ζ = 2 %), ``ẍ + 2ζωẋ + ω²x = −ẍ_g``. Steps
``dt = T/20, T/40, T/80, T/160``; the error is the largest displacement and velocity error
(velocity scaled by 1/ω) over three periods at the common samples, and the observed order is
``log2(e(dt) / e(dt/2))``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from hybridlab.integrators import RK4, ExactDiscretization, Newmark, StructureIntegrator, simulate
from hybridlab.structures import sdof

MASS, FREQ, ZETA = 248.53e3, 1.0, 0.02
OMEGA = 2 * math.pi * FREQ
OMEGA_D = OMEGA * math.sqrt(1 - ZETA**2)
PERIOD = 1.0 / FREQ
X0 = 0.01  # m
AMPLITUDE = 1.0  # m/s²
OMEGA_G = 0.7 * OMEGA  # forcing frequency, rad/s
RAMP = 0.5  # m/s³
DIVISIONS = (20, 40, 80, 160)

Response = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def free_vibration(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x(0) = X0, v(0) = 0: x = e^{−ζωt} X0 (cos ω_d t + ζω/ω_d sin ω_d t), v = ẋ."""
    e = np.exp(-ZETA * OMEGA * t)
    x = e * X0 * (np.cos(OMEGA_D * t) + ZETA * OMEGA / OMEGA_D * np.sin(OMEGA_D * t))
    v = -e * X0 * OMEGA**2 / OMEGA_D * np.sin(OMEGA_D * t)
    return x, v


def harmonic_from_rest(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ẍ_g = a sin Ω t from rest: steady state X sin Ωt + Y cos Ωt plus the free transient.

    (ω² − Ω²) X − 2ζωΩ Y = −a and 2ζωΩ X + (ω² − Ω²) Y = 0 give
    X = −a (ω² − Ω²)/D, Y = 2 a ζωΩ/D with D = (ω² − Ω²)² + (2ζωΩ)²; the transient
    e^{−ζωt}(C1 cos ω_d t + C2 sin ω_d t) has C1 = −Y (x(0) = 0) and
    C2 = (ζω C1 − Ω X)/ω_d (ẋ(0) = 0).
    """
    w, wg, a = OMEGA, OMEGA_G, AMPLITUDE
    d = (w**2 - wg**2) ** 2 + (2 * ZETA * w * wg) ** 2
    big_x = -a * (w**2 - wg**2) / d
    big_y = 2 * a * ZETA * w * wg / d
    c1 = -big_y
    c2 = (ZETA * w * c1 - wg * big_x) / OMEGA_D
    e = np.exp(-ZETA * w * t)
    cos, sin = np.cos(OMEGA_D * t), np.sin(OMEGA_D * t)
    x = big_x * np.sin(wg * t) + big_y * np.cos(wg * t) + e * (c1 * cos + c2 * sin)
    v = (
        wg * (big_x * np.cos(wg * t) - big_y * np.sin(wg * t))
        - ZETA * w * e * (c1 * cos + c2 * sin)
        + e * OMEGA_D * (c2 * cos - c1 * sin)
    )
    return x, v


def ramp_from_rest(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ẍ_g = r t from rest: x = α t + β + e^{−ζωt}(C1 cos ω_d t + C2 sin ω_d t).

    α = −r/ω², β = 2ζr/ω³; C1 = −β (x(0) = 0) and C2 = (ζω C1 − α)/ω_d (ẋ(0) = 0).
    """
    w = OMEGA
    alpha = -RAMP / w**2
    beta = 2 * ZETA * RAMP / w**3
    c1 = -beta
    c2 = (ZETA * w * c1 - alpha) / OMEGA_D
    e = np.exp(-ZETA * w * t)
    cos, sin = np.cos(OMEGA_D * t), np.sin(OMEGA_D * t)
    x = alpha * t + beta + e * (c1 * cos + c2 * sin)
    v = alpha - ZETA * w * e * (c1 * cos + c2 * sin) + e * OMEGA_D * (c2 * cos - c1 * sin)
    return x, v


def _error(factory: Callable[[float], StructureIntegrator], case: str, divisions: int) -> float:
    dt = PERIOD / divisions
    t = np.arange(3 * divisions + 1) * dt
    if case == "free":
        ground, x0, exact = np.zeros_like(t), X0, free_vibration(t)
    elif case == "harmonic":
        ground, x0, exact = AMPLITUDE * np.sin(OMEGA_G * t), 0.0, harmonic_from_rest(t)
    else:
        ground, x0, exact = RAMP * t, 0.0, ramp_from_rest(t)
    x, v, _ = simulate(factory(dt), ground, x0=x0)
    scale = np.max(np.abs(exact[0]))
    err_x = np.max(np.abs(x[0, :, 0] - exact[0]))
    err_v = np.max(np.abs(v[0, :, 0] - exact[1])) / OMEGA
    return float(max(err_x, err_v) / scale)


def _orders(factory: Callable[[float], StructureIntegrator], case: str) -> np.ndarray:
    errors = np.array([_error(factory, case, n) for n in DIVISIONS])
    return np.log2(errors[:-1] / errors[1:])


STRUCTURE = sdof(MASS, FREQ, ZETA)

FACTORIES: dict[str, Callable[[float], StructureIntegrator]] = {
    "rk4": lambda dt: RK4(STRUCTURE, dt),
    "newmark": lambda dt: Newmark(STRUCTURE, dt),
    "exact-zoh": lambda dt: ExactDiscretization(STRUCTURE, dt, ground_hold="zoh"),
    "exact-foh": lambda dt: ExactDiscretization(STRUCTURE, dt, ground_hold="foh"),
}


@pytest.mark.parametrize(
    ("scheme", "case", "order"),
    [
        ("rk4", "free", 4.0),
        ("rk4", "ramp", 4.0),  # the ramp is exactly the linear interpolation RK4 assumes
        # Against a smooth motion the interpolated midpoint value (ag0 + ag1)/2 misses
        # ag(t + h/2) by O(h²), which caps RK4 at second order.
        ("rk4", "harmonic", 2.0),
        ("newmark", "free", 2.0),
        ("newmark", "harmonic", 2.0),
        ("exact-zoh", "harmonic", 1.0),
        ("exact-foh", "harmonic", 2.0),
    ],
)
def test_observed_order(scheme: str, case: str, order: float) -> None:
    orders = _orders(FACTORIES[scheme], case)
    np.testing.assert_allclose(orders, order, atol=0.3)


@pytest.mark.parametrize("scheme", ["exact-zoh", "exact-foh"])
@pytest.mark.parametrize("divisions", DIVISIONS)
def test_exact_discretisation_free_vibration_is_exact(scheme: str, divisions: int) -> None:
    assert _error(FACTORIES[scheme], "free", divisions) < 1e-10


@pytest.mark.parametrize("divisions", DIVISIONS)
def test_exact_foh_ramp_is_exact(divisions: int) -> None:
    assert _error(FACTORIES["exact-foh"], "ramp", divisions) < 1e-10


def test_errors_are_small_at_fine_steps() -> None:
    # guards against an order test passing on a wrong but self-similar solution
    assert _error(FACTORIES["rk4"], "free", 160) < 1e-6
    assert _error(FACTORIES["newmark"], "harmonic", 160) < 1e-3
    assert _error(FACTORIES["exact-foh"], "harmonic", 160) < 1e-3
