"""Tests of the steady-state capacity analysis of 000 §3.6 Eqs. (3.23)–(3.37)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.analysis.steady_state import (
    RESPONSE_KEYS,
    SHAKER_MASS_TABLE_2_7,
    IFDLLimits,
    ifdl_table_5_1,
    max_ground_level,
    resonance_maxima,
    response_ratios,
    steady_state_amplitudes,
    velocity_stroke_corner_frequency,
)
from hybridlab.errors import ConfigError

# Slab of 000 Table 4.1, written out independently of the code under test.
M_S = 24.853e3
W_S = 2 * math.pi * 0.55
K_S = M_S * W_S**2
C_S = 2 * 0.0386 * W_S * M_S
M_E = 2.0e3  # 000 Table 2.7
C_D = 200e3
GAMMA_SEED = 1.8182  # 000 §3.5


def _case(gamma: float, alpha: float, m_e: float = M_E, c_d: float = C_D) -> dict[str, float]:
    m_a = alpha * M_S
    return {
        "m_s": M_S,
        "c_s": C_S,
        "k_s": K_S,
        "m_e": m_e,
        "m_a": m_a,
        "k_a": m_a * (gamma * W_S) ** 2,
        "c_d": c_d,
    }


CASES = [
    _case(GAMMA_SEED, 10.0),
    _case(GAMMA_SEED, 20.0),
    _case(1.0, 10.0),
    _case(0.7, 3.0, m_e=800.0, c_d=50e3),
    _case(4.2, 15.0, m_e=5e3, c_d=500e3),
]


def _direct(p: dict[str, float], a: float, omega: float) -> dict[str, complex]:
    """Steady state from the loop equations, solved as a linear system at s = iω.

    Unknowns (X_s, X_e, X_a, F); the specimen force is the measured ``C_D ẋ_s``::

        (m_a s² + k_a) X_a + C_D s X_s             = −m_a a   (3.4), c_a = 0
        B X_a + C_D s X_s + F                      = 0        (3.5)
        (B + C_D s) X_s + F                        = 0        (3.24a)
        −m_e s² X_s − m_e s² X_e + F               = 0        (3.24b)
    """
    s = 1j * omega
    b = p["m_s"] * s**2 + p["c_s"] * s + p["k_s"]
    cds = p["c_d"] * s
    mat = np.array(
        [
            [cds, 0, p["m_a"] * s**2 + p["k_a"], 0],
            [cds, 0, b, 1],
            [b + cds, 0, 0, 1],
            [-p["m_e"] * s**2, -p["m_e"] * s**2, 0, 1],
        ],
        dtype=complex,
    )
    rhs = np.array([-p["m_a"] * a, 0, 0, 0], dtype=complex)
    x_s, x_e, x_a, f = np.linalg.solve(mat, rhs)
    assert abs(x_s - x_a) <= 1e-9 * abs(x_a)  # the slab tracks the structure
    return {
        "slab_displacement": x_s,
        "shaker_force": f,
        "shaker_relative_acceleration": s**2 * x_e,
        "shaker_relative_velocity": s * x_e,
    }


@pytest.mark.parametrize("p", CASES)
def test_resonance_maxima_equal_general_form_at_resonance(p: dict[str, float]) -> None:
    a = 0.3
    w_a = math.sqrt(p["k_a"] / p["m_a"])
    general = steady_state_amplitudes(**p, a=a, omega=w_a)
    peak = resonance_maxima(**p, a=a)
    for k in RESPONSE_KEYS:
        assert peak[k] == pytest.approx(abs(general[k]), rel=1e-10)


@pytest.mark.parametrize("p", CASES)
def test_general_form_matches_direct_solve(p: dict[str, float]) -> None:
    a = 0.25
    w_a = math.sqrt(p["k_a"] / p["m_a"])
    for omega in (0.3 * W_S, W_S, 0.8 * w_a, w_a, 1.7 * w_a, 25.0):
        closed = steady_state_amplitudes(**p, a=a, omega=omega)
        ref = _direct(p, a, omega)
        for k in RESPONSE_KEYS:
            assert closed[k] == pytest.approx(ref[k], rel=1e-9)  # amplitude and phase


@pytest.mark.parametrize("p", CASES)
def test_resonance_maxima_match_direct_solve(p: dict[str, float]) -> None:
    a = 0.1
    w_a = math.sqrt(p["k_a"] / p["m_a"])
    ref = _direct(p, a, w_a)
    peak = resonance_maxima(**p, a=a)
    for k in RESPONSE_KEYS:
        assert peak[k] == pytest.approx(abs(ref[k]), rel=1e-9)


def test_maxima_broadcast_over_gamma() -> None:
    gammas = np.array([0.8, 1.0, GAMMA_SEED, 3.0])
    p = _case(1.0, 10.0)
    p["k_a"] = p["m_a"] * (gammas * W_S) ** 2
    peak = resonance_maxima(**p, a=0.1)
    for i, g in enumerate(gammas):
        one = resonance_maxima(**_case(float(g), 10.0), a=0.1)
        for k in RESPONSE_KEYS:
            assert peak[k].shape == (4,)
            assert peak[k][i] == pytest.approx(one[k], rel=1e-12)


def test_corner_frequency_eq_3_23() -> None:
    lim = ifdl_table_5_1()
    f = velocity_stroke_corner_frequency(lim.shaker_velocity, lim.shaker_stroke)
    assert round(f, 3) == 0.477
    assert f == pytest.approx(1.5 / (2 * math.pi * 0.5))
    with pytest.raises(ConfigError):
        velocity_stroke_corner_frequency(0.0, 0.5)


def test_table_5_1_limits() -> None:
    lim = ifdl_table_5_1()
    assert lim == IFDLLimits(0.10, 0.50, 1.50, 15.68e3)
    with pytest.raises(ConfigError):
        IFDLLimits(motor_force=-1.0)


def test_fig_3_11_ratios() -> None:
    """000 Fig. 3.11: R_f and R_ẍe grow almost linearly, R_ẋe tends to a constant."""
    g = np.linspace(1.5, 5.0, 36)
    r = response_ratios(g, M_S, C_S, K_S, M_E, C_D)
    np.testing.assert_allclose(r["slab_displacement"], 1.0 / g, rtol=1e-12)
    for k in ("shaker_force", "shaker_relative_acceleration"):
        y = r[k]
        assert np.all(np.diff(y) > 0)
        coef = np.polyfit(g, y, 1)
        resid = y - np.polyval(coef, g)
        assert 1.0 - resid.var() / y.var() > 0.99  # nearly a straight line
        assert np.abs(resid).max() < 0.03 * y.max()
    # asymptotic slope of R_f is m_s ω_s/(c_s + C_D) (from Eq. (3.35))
    big = response_ratios(np.array([50.0, 100.0]), M_S, C_S, K_S, M_E, C_D)
    slope_f = np.diff(big["shaker_force"])[0] / 50.0
    assert slope_f == pytest.approx(M_S * W_S / (C_S + C_D), rel=1e-3)
    # R_ẋe decreases towards (m_s + m_e)/√(((c_s + C_D)/ω_s)² + m_e²) (from Eq. (3.37))
    v = r["shaker_relative_velocity"]
    assert np.all(np.diff(v) < 0)
    limit = (M_S + M_E) / math.hypot((C_S + C_D) / W_S, M_E)
    far = response_ratios(np.array([20.0, 200.0]), M_S, C_S, K_S, M_E, C_D)
    assert far["shaker_relative_velocity"][1] == pytest.approx(limit, rel=1e-4)
    assert abs(far["shaker_relative_velocity"][0] - limit) < 0.01 * limit
    # the base case
    one = response_ratios(1.0, M_S, C_S, K_S, M_E, C_D)
    for k in RESPONSE_KEYS:
        assert one[k] == pytest.approx(1.0)


@pytest.mark.parametrize("alpha", [10.0, 20.0])
def test_seed_case_binding_constraint_is_motor_force(alpha: float) -> None:
    """000 §3.6.2: at the seed's numbers the shaker control force limits the ground level."""
    p = _case(GAMMA_SEED, alpha)
    level, name = max_ground_level(**p)
    assert name == "motor_force"
    # at that level the direct solve reaches exactly the motor force of Table 5.1 …
    ref = _direct(p, level, GAMMA_SEED * W_S)
    assert abs(ref["shaker_force"]) == pytest.approx(15.68e3, rel=1e-9)
    # … and stays inside the other limits
    assert abs(ref["slab_displacement"]) < 0.10
    assert abs(ref["shaker_relative_velocity"]) < 1.50
    assert abs(ref["shaker_relative_velocity"]) / (GAMMA_SEED * W_S) < 0.50
    # the level scales as 1/α
    assert level * alpha == pytest.approx(max_ground_level(**_case(GAMMA_SEED, 1.0))[0])


def test_velocity_binds_when_structure_matches_rig() -> None:
    """At γ = 1 the shaker velocity, not the force, limits the level."""
    level, name = max_ground_level(**_case(1.0, 10.0))
    assert name == "shaker_velocity"
    ref = _direct(_case(1.0, 10.0), level, W_S)
    assert abs(ref["shaker_relative_velocity"]) == pytest.approx(1.50, rel=1e-9)
    assert abs(ref["shaker_force"]) < 15.68e3


def test_stroke_binds_only_below_corner_frequency() -> None:
    """Eq. (3.23): with force and slab limits lifted, stroke beats velocity iff f_a < 0.477 Hz."""
    loose = IFDLLimits(slab_stroke=1e9, motor_force=1e12)
    corner = velocity_stroke_corner_frequency(1.5, 0.5)
    gammas = np.linspace(0.5, 2.0, 61)
    p = _case(1.0, 10.0)
    p["k_a"] = p["m_a"] * (gammas * W_S) ** 2
    _, names = max_ground_level(**p, limits=loose)
    f_a = gammas * W_S / (2 * math.pi)
    expected = np.where(f_a < corner, "shaker_stroke", "shaker_velocity")
    assert list(names) == list(expected)


def test_shaker_mass_constant() -> None:
    assert SHAKER_MASS_TABLE_2_7 == 2000.0


def test_bad_parameters() -> None:
    p = _case(GAMMA_SEED, 10.0)
    with pytest.raises(ConfigError):
        resonance_maxima(**{**p, "c_d": 0.0}, a=0.1)
    with pytest.raises(ConfigError):
        steady_state_amplitudes(**{**p, "m_e": -1.0}, a=0.1, omega=1.0)
    with pytest.raises(ConfigError):
        steady_state_amplitudes(**p, a=0.1, omega=0.0)
