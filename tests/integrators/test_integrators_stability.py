"""Each integrator's stable step, and the time-step check built on it.

The stable steps are the closed forms of the literature, each checked twice: against the
published number and against the spectral radius of the integrator's own one-step map just
below and just above it (a limit 1 % off fails the second check).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hybridlab.errors import ConfigError
from hybridlab.integrators import RK4, ExactDiscretization, Newmark, stability
from hybridlab.integrators.base import StructureIntegrator
from hybridlab.integrators.chen_ricles import CentralDifference, ChenRicles
from hybridlab.structures import (
    LinearStructure,
    couple,
    sdof,
    shear_building,
    shear_building_from_frequencies,
)

OMEGA_1HZ = 2.0 * math.pi


def _jds_like_building() -> LinearStructure:
    """8 floors of 32.62 t (the 163.1 t / 5 of 000 Table 5.10) on 80 MN/m stories (≈ 15.5 Hz)."""
    return shear_building(np.full(8, 163.1e3 / 5), np.full(8, 8.0e7))


def _printed_limit(err: ConfigError) -> float:
    match = re.search(r"a time step below ([0-9.eE+-]+) s", err.expected)
    assert match, err.expected
    return float(match.group(1))


def _mode(omega: float, zeta: float) -> LinearStructure:
    """A 1 kg oscillator of circular frequency ``omega`` (rad/s) and damping ratio ``zeta``."""
    return LinearStructure(
        np.eye(1), np.array([[2.0 * zeta * omega]]), np.array([[omega * omega]])
    )


def _radius(integrator: StructureIntegrator) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(integrator.maps.phi))))


# ----------------------------------------------------------------------------- stable steps

CONDITIONAL = [
    # scheme, ζ, closed form of ω h (source)
    (RK4, {}, 0.0, 2.0 * math.sqrt(2.0)),  # |R(iΩ)|² = 1 − Ω⁶/72 + Ω⁸/576 (Hairer & Wanner)
    (RK4, {}, 1.0, 2.785293563),  # the real stability interval of R(z) = Σ z^k/k!
    (CentralDifference, {}, 0.0, 2.0),  # Chopra §5.3: Δt/T_n < 1/π
    (CentralDifference, {}, 0.05, 2.0),  # the same with damping, for this form
    (Newmark, {"beta": 1 / 6}, 0.0, math.sqrt(12.0)),  # linear acceleration, 1/√(γ/2 − β)
    (Newmark, {"beta": 0.0}, 0.0, 2.0),  # β = 0 is the central difference (Hughes §9.1)
    # Hughes §9.1, damped: [ζ(γ − ½) + √(γ/2 − β + ζ²(γ − ½)²)]/(γ/2 − β), γ = 0.6, β = 0.2
    (Newmark, {"beta": 0.2, "gamma": 0.6}, 0.1, (0.01 + math.sqrt(0.1 + 1e-4)) / 0.1),
]


@pytest.mark.parametrize(("scheme", "options", "zeta", "omega_h"), CONDITIONAL)
def test_a_conditionally_stable_scheme_states_its_closed_form(
    scheme: type[StructureIntegrator], options: dict, zeta: float, omega_h: float
) -> None:
    omega = 10.0
    structure = _mode(omega, zeta)
    integrator = scheme(structure, 1e-3, **options)
    limit = integrator.stable_step(omega, zeta)
    assert limit == pytest.approx(omega_h / omega, rel=1e-8)
    # the map itself: stable just below the stated step, unstable just above it
    below = scheme(structure, limit * (1.0 - 1e-4), **options)
    above = scheme(structure, limit * (1.0 + 1e-4), **options)
    assert _radius(below) <= 1.0 + 1e-9 < _radius(above)
    assert integrator.stable_step(0.0, zeta) == math.inf  # a rigid mode limits nothing


@pytest.mark.parametrize(
    ("scheme", "options"),
    [
        (Newmark, {}),  # average acceleration: 2β ≥ γ ≥ ½ (Hughes §9.1)
        (Newmark, {"beta": 0.3, "gamma": 0.6}),
        (ExactDiscretization, {"ground_hold": "zoh"}),  # Φ = e^{Ah}
        (ExactDiscretization, {"ground_hold": "foh"}),
        (ChenRicles, {}),  # Chen & Ricles 2008: unconditionally stable for a linear system
    ],
)
def test_an_unconditionally_stable_scheme_has_no_limit(
    scheme: type[StructureIntegrator], options: dict
) -> None:
    omega = 10.0
    for zeta in (0.0, 0.05):
        assert scheme(_mode(omega, zeta), 1e-3, **options).stable_step(omega, zeta) == math.inf
        # ω h = 1000, far beyond every conditional limit: the map still does not grow
        assert _radius(scheme(_mode(omega, zeta), 100.0, **options)) <= 1.0 + 1e-9


def test_newmark_with_gamma_below_one_half_has_no_stable_step() -> None:
    omega = 10.0
    integrator = Newmark(_mode(omega, 0.0), 1e-3, gamma=0.4)
    assert integrator.stable_step(omega) == 0.0
    assert _radius(integrator) > 1.0  # it amplifies even at ω h = 0.01


def test_a_stable_step_refuses_a_bad_mode() -> None:
    integrator = RK4(_mode(10.0, 0.0), 1e-3)
    with pytest.raises(ConfigError, match="omega_max"):
        integrator.stable_step(-1.0)
    with pytest.raises(ConfigError, match="damping_ratio_max"):
        integrator.stable_step(10.0, math.nan)


# ----------------------------------------------------------------------------- frequencies


def test_highest_frequency_matches_closed_forms() -> None:
    assert stability.highest_frequency(sdof(248.53e3, 1.0, 0.02)) == pytest.approx(OMEGA_1HZ)
    m, k = 1.0e3, 4.0e6
    # two equal floors and stories: ω² = (3 ± √5)/2 · k/m
    two = shear_building([m, m], [k, k])
    expected = math.sqrt((3.0 + math.sqrt(5.0)) / 2.0 * k / m)
    assert stability.highest_frequency(two) == pytest.approx(expected, rel=1e-12)


def test_spectral_radius_of_a_rotation_and_a_growth() -> None:
    c, s = math.cos(0.3), math.sin(0.3)
    assert stability.spectral_radius([[c, -s], [s, c]]) == pytest.approx(1.0, abs=1e-15)
    assert stability.spectral_radius(np.diag([0.5, -1.5])) == pytest.approx(1.5)
    with pytest.raises(ConfigError):
        stability.spectral_radius(np.ones((2, 3)))


# ----------------------------------------------------------------------------- check_time_step


def test_rk4_sdof_is_accepted_just_below_2_828_over_omega_and_refused_just_above() -> None:
    s = sdof(248.53e3, 1.0, 0.0)
    limit = 2.0 * math.sqrt(2.0) / OMEGA_1HZ
    below = RK4(s, limit * (1.0 - 1e-6))
    above = RK4(s, limit * (1.0 + 1e-6))
    assert stability.spectral_radius(below.maps.phi) <= 1.0 + stability.STABILITY_TOLERANCE
    assert stability.spectral_radius(above.maps.phi) > 1.0 + stability.STABILITY_TOLERANCE
    stability.check_time_step(below)
    with pytest.raises(ConfigError) as info:
        stability.check_time_step(above)
    err = info.value
    assert err.key == "run.dt"
    assert err.value == above.dt
    assert "rk4" in err.expected and "1 Hz" in err.expected
    assert _printed_limit(err) == 0.4501  # 2√2/(2π) = 0.450158… rounded down


def test_rk4_damped_sdof_limit_agrees_with_the_real_one_step_map() -> None:
    zeta = 0.02
    s = sdof(248.53e3, 1.0, zeta)
    limit = RK4(s, 1e-3).stable_step(stability.highest_frequency(s), zeta)
    assert limit is not None
    rho_below = stability.spectral_radius(RK4(s, limit * (1.0 - 1e-6)).maps.phi)
    rho_above = stability.spectral_radius(RK4(s, limit * (1.0 + 1e-6)).maps.phi)
    assert rho_below <= 1.0 < rho_above
    stability.check_time_step(RK4(s, limit * (1.0 - 1e-6)))
    with pytest.raises(ConfigError):
        stability.check_time_step(RK4(s, limit * (1.0 + 1e-6)))


def test_newmark_and_exact_accept_ten_periods_per_step() -> None:
    s = sdof(248.53e3, 1.0, 0.02)
    dt = 10.0 / 1.0  # 10/f
    stability.check_time_step(Newmark(s, dt))
    stability.check_time_step(ExactDiscretization(s, dt, ground_hold="zoh"))
    stability.check_time_step(ExactDiscretization(s, dt, ground_hold="foh"))
    with pytest.raises(ConfigError):  # the same step with RK4 is far outside its region
        stability.check_time_step(RK4(s, dt))


def test_linear_acceleration_newmark_limit_agrees_with_the_real_map() -> None:
    s = sdof(1.0, 1.0, 0.0)
    limit = Newmark(s, 1e-3, beta=1 / 6).stable_step(OMEGA_1HZ)
    assert limit is not None
    stability.check_time_step(Newmark(s, limit * (1.0 - 1e-6), beta=1 / 6))
    with pytest.raises(ConfigError) as info:
        stability.check_time_step(Newmark(s, limit * (1.0 + 1e-6), beta=1 / 6))
    assert "newmark" in info.value.expected
    assert _printed_limit(info.value) <= limit


def test_newmark_with_gamma_below_one_half_is_refused_at_any_step() -> None:
    with pytest.raises(ConfigError, match="γ >= 1/2"):
        stability.check_time_step(Newmark(sdof(1.0, 1.0, 0.0), 1e-3, gamma=0.4))


def test_jds_like_8_dof_building_at_60_ms_is_refused_with_rk4() -> None:
    building = _jds_like_building()
    omega = stability.highest_frequency(building)
    assert 10.0 < omega / (2.0 * math.pi) < 20.0
    with pytest.raises(ConfigError) as info:
        stability.check_time_step(RK4(building, 0.060))
    printed = _printed_limit(info.value)
    assert printed == pytest.approx(2.0 * math.sqrt(2.0) / omega, rel=1e-3)
    assert f"{omega / (2 * math.pi):.4g} Hz" in info.value.expected
    stability.check_time_step(RK4(building, printed))  # the printed limit itself is safe
    stability.check_time_step(Newmark(building, 0.060))


def test_rk4_limit_is_exact_for_the_non_proportionally_damped_jds() -> None:
    five = shear_building_from_frequencies(163.1e3, [1.75, 5.42, 9.17, 14.35, 18.68], 0.02)
    three = shear_building_from_frequencies(61.17e3, [2.41, 7.23, 13.91], 0.02)
    jds = couple(five, three, "floor3", "floor3")
    joint_damper = 200e3 * np.outer(jds.devices[:, -1], jds.devices[:, -1])  # 200 kN·s/m
    jds = LinearStructure(
        jds.mass, jds.damping + joint_damper, jds.stiffness, jds.influence, jds.devices
    )
    with pytest.raises(ConfigError) as info:
        stability.check_time_step(RK4(jds, 0.060))
    printed = _printed_limit(info.value)
    stability.check_time_step(RK4(jds, printed))
    with pytest.raises(ConfigError):  # rounding down to 4 digits costs at most 0.1 %
        stability.check_time_step(RK4(jds, printed * 1.0011))


def test_rigid_body_and_self_unstable_structures_are_not_blamed_on_the_step() -> None:
    k, m = 1.0e6, 1.0e3
    free = LinearStructure(
        np.eye(3) * m,
        np.zeros((3, 3)),
        np.array([[k, -k, 0.0], [-k, 2 * k, -k], [0.0, -k, k]]),
    )
    for dt in (1e-3, 1e-2, 1e-1):
        stability.check_time_step(Newmark(free, dt))
        stability.check_time_step(ExactDiscretization(free, dt))
    stability.check_time_step(RK4(free, 1e-3))
    with pytest.raises(ConfigError):
        stability.check_time_step(RK4(free, 0.1))  # its elastic modes still limit RK4
    negative = LinearStructure(np.eye(1), np.zeros((1, 1)), -40.0 * np.eye(1))
    for integrator in (
        RK4(negative, 1e-3),
        Newmark(negative, 0.05),
        ExactDiscretization(negative, 0.05),
    ):
        stability.check_time_step(integrator)
