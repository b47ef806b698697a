"""VIV post-processing (004 Eq. 3–7, 30, 33) on synthetic records with known coefficients."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.analysis.viv import (
    added_mass_from_frequency,
    added_mass_from_lift,
    damping_from_energy,
    damping_from_phase,
    frequency_in_water,
    lift_coefficients,
)

DT = 1e-3
W = 2 * np.pi / 1.2345  # not a whole number of samples per cycle


def record(c_lv: float, c_la: float, third: float = 0.0, noise: float = 0.0, y0: float = 0.05):
    t = np.arange(round(30.0 / DT)) * DT
    y = y0 * np.sin(W * t)
    c_l = -c_la * np.sin(W * t) + c_lv * np.cos(W * t) + third * np.sin(3 * W * t + 0.4)
    c_l = c_l + noise * np.random.default_rng(4).standard_normal(t.size)
    return c_l, y


def test_coefficients_per_cycle() -> None:
    cyc = lift_coefficients(*record(0.35, -0.90), DT)
    assert cyc.c_lv.size >= 20
    np.testing.assert_allclose(cyc.c_lv, 0.35, atol=1e-3)
    np.testing.assert_allclose(cyc.c_la, -0.90, atol=1e-3)
    np.testing.assert_allclose(cyc.frequency, W, rtol=1e-6)
    np.testing.assert_allclose(cyc.amplitude, 0.05, rtol=1e-5)
    assert np.max(np.abs(cyc.c_lv - 0.35)) < 1e-5  # in fact


def test_coefficients_with_a_third_harmonic_and_noise() -> None:
    cyc = lift_coefficients(*record(0.35, -0.90, third=0.2, noise=0.01), DT)
    np.testing.assert_allclose(cyc.c_lv, 0.35, atol=2e-3)
    np.testing.assert_allclose(cyc.c_la, -0.90, atol=2e-3)


def test_the_normalisation_is_sqrt_2_over_t_not_2_over_t() -> None:
    """004 Eq. (4) as printed, (2/T)<C_l, ẏ>/√<ẏ, ẏ>, scales with the period."""
    c_l, y = record(0.35, 0.0)
    t = np.arange(y.size) * DT
    yd = np.gradient(y, DT)
    one = (t >= 0) & (t < 2 * np.pi / W)
    printed = (
        2
        / t[one][-1]
        * np.trapezoid(c_l[one] * yd[one], dx=DT)
        / np.sqrt(np.trapezoid(yd[one] ** 2, dx=DT))
    )
    assert printed == pytest.approx(0.35 * np.sqrt(2 / 1.2345), rel=2e-3)
    assert lift_coefficients(c_l, y, DT).c_lv[0] == pytest.approx(0.35, abs=1e-3)


def test_eq_7_energy_and_eq_30_phase_return_the_damping_of_an_sdof() -> None:
    """A harmonic steady state of M ÿ + B ẏ + K y = F: Eq. (7) and (30) give ζ = B/(2Mω_n)."""
    mass, wn, zeta = 10.95, 5.0, 0.0123
    t = np.arange(round(40.0 / DT)) * DT
    for w in (3.0, 4.6, 6.5):
        y = 0.03 * np.sin(w * t)
        force = 0.03 * (
            mass * (wn**2 - w**2) * np.sin(w * t) + 2 * zeta * wn * mass * w * np.cos(w * t)
        )
        cyc = lift_coefficients(force, y, DT)
        z_e = damping_from_energy(cyc.c_lv, cyc.frequency, cyc.amplitude, wn, mass)
        z_p = damping_from_phase(cyc.phase, cyc.frequency, wn)
        np.testing.assert_allclose(z_e, zeta, rtol=1e-4)
        np.testing.assert_allclose(z_p, zeta, rtol=1e-4)


def test_added_mass_and_frequency_in_water() -> None:
    """Eq. (6) both ways and Eq. (33) for a potential-flow added mass C_m = 1."""
    rho, d, span, u, m_star, wn = 1000.0, 0.0762, 0.6, 0.25, 4.0, 4.0
    m_a = rho * np.pi * d**2 / 4 * span
    w = frequency_in_water(wn, m_star, 1.0)
    assert w == pytest.approx(wn * np.sqrt(4 / 5))
    assert added_mass_from_frequency(np.array([w]), wn, m_star)[0] == pytest.approx(1.0)
    y0 = 0.02
    c_la = -m_a * w**2 * y0 / (0.5 * rho * span * d * u**2)  # −m_a ÿ in phase with ÿ
    c_m = added_mass_from_lift(np.array([c_la]), np.array([w]), np.array([y0]), u, d)[0]
    assert c_m == pytest.approx(1.0, rel=1e-12)
