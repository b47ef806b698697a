"""Every compiled device kernel against its equation, over random parameters with no
term zero (a term that is small at the shipped parameters is still checked)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.devices.specimen import SPECIMENS, specimen_force

BINGHAM, COULOMB = SPECIMENS.code("bingham"), SPECIMENS.code("coulomb_friction")
FREQUENCY_MR, GAVIN = SPECIMENS.code("frequency_mr"), SPECIMENS.code("gavin")
GAVIN_DRIVEN, KELVIN_VOIGT = SPECIMENS.code("gavin_driven"), SPECIMENS.code("kelvin_voigt")
LINEAR_SPRING, SHOCK_ABSORBER = SPECIMENS.code("linear_spring"), SPECIMENS.code("shock_absorber")
TAYLOR, VISCOUS = SPECIMENS.code("taylor_damper"), SPECIMENS.code("viscous")

RNG = np.random.default_rng(2024)
POINTS = 50


def _draw(low: float, high: float) -> float:
    """A random value, log-uniform in ``[low, high]``."""
    return float(math.exp(RNG.uniform(math.log(low), math.log(high))))


def _states() -> list[tuple[float, float, float]]:
    """``(x (m), ẋ (m/s), I (A))`` of either sign, none zero."""
    signs = RNG.choice([-1.0, 1.0], size=(POINTS, 2))
    return [(s[0] * _draw(1e-4, 0.05), s[1] * _draw(1e-3, 0.8), _draw(0.05, 4.5)) for s in signs]


def _check(kind: int, p: list[float], state_size: int, equation) -> None:
    params = np.array(p)
    for x, v, i in _states():
        got = specimen_force(kind, params, np.zeros(max(state_size, 1)), x, v, i)
        assert got == pytest.approx(equation(x, v, i), rel=1e-12, abs=1e-9), (x, v, i)


@pytest.mark.parametrize("draw", range(5))
def test_gavin_kernels_are_eq_4_1_with_every_term(draw: int) -> None:
    """000 Eq. (4.1)/(4.3): ``(α I + β) tanh(x/d0 + ẋ/v0) + k0 x + c0 ẋ``; the Gavin
    kernel and the driven one (its coil current already at the command: no driver pole)."""
    alpha, beta = _draw(100.0, 5e3), _draw(10.0, 1e3)
    d0, v0, k0, c0 = _draw(1e-3, 0.05), _draw(1e-3, 0.5), _draw(1e4, 1e6), _draw(100.0, 1e4)

    def eq(x: float, v: float, i: float) -> float:
        return (alpha * i + beta) * math.tanh(x / d0 + v / v0) + k0 * x + c0 * v

    _check(GAVIN, [alpha, beta, d0, v0, k0, c0], 0, eq)
    _check(GAVIN_DRIVEN, [alpha, beta, d0, v0, k0, c0, 0.0, 1e-3], 1, eq)


@pytest.mark.parametrize("draw", range(5))
def test_bingham_kernel_is_001_eq_1(draw: int) -> None:
    """001 Eq. (1): ``(c₂ I² + c₁ I + c₀) sgn ẋ + c ẋ`` (no clamp, sharp sign)."""
    c2, c1, c0, c = -_draw(10.0, 500.0), _draw(500.0, 5e3), -_draw(10.0, 500.0), _draw(1e2, 5e3)

    def eq(x: float, v: float, i: float) -> float:
        return (c2 * i * i + c1 * i + c0) * math.copysign(1.0, v) + c * v

    _check(BINGHAM, [c2, c1, c0, c, 0.0, 0.0, 0.0, 1e-3], 1, eq)


@pytest.mark.parametrize("draw", range(5))
def test_frequency_dependent_mr_kernel_at_a_settled_level(draw: int) -> None:
    """001 Eq. (3) with the Coulomb level settled at ``K I`` (pole 0): ``K I sgn ẋ + c ẋ``."""
    gain, c = _draw(100.0, 5e3), _draw(100.0, 5e3)

    def eq(x: float, v: float, i: float) -> float:
        return gain * i * math.copysign(1.0, v) + c * v

    _check(FREQUENCY_MR, [gain, 0.0, c, 0.0, 1e-3], 1, eq)


@pytest.mark.parametrize("draw", range(5))
def test_fluid_friction_and_linear_kernels(draw: int) -> None:
    """Taylor ``C|ẋ|^α sgn ẋ``; shock absorber ``C₊ẋ^α`` / ``−C₋|ẋ|^α``; Coulomb
    ``F_c tanh(ẋ/v_r)``; viscous ``c ẋ``; spring ``k x``; Kelvin–Voigt ``k x + c ẋ``."""
    c, alpha = _draw(1e2, 1e5), _draw(0.2, 1.8)
    c_pos, c_neg = _draw(1e2, 1e5), _draw(1e2, 1e5)
    f_c, v_r = _draw(10.0, 1e4), _draw(1e-3, 0.1)
    k = _draw(1e3, 1e7)
    _check(TAYLOR, [c, alpha], 0, lambda x, v, i: c * abs(v) ** alpha * math.copysign(1.0, v))
    _check(
        SHOCK_ABSORBER,
        [c_pos, c_neg, alpha],
        0,
        lambda x, v, i: c_pos * v**alpha if v > 0 else -c_neg * (-v) ** alpha,
    )
    _check(COULOMB, [f_c, v_r], 0, lambda x, v, i: f_c * math.tanh(v / v_r))
    _check(VISCOUS, [c], 0, lambda x, v, i: c * v)
    _check(LINEAR_SPRING, [k], 0, lambda x, v, i: k * x)
    _check(KELVIN_VOIGT, [k, c], 0, lambda x, v, i: k * x + c * v)
