"""The linear-drive plant of 004: Eq. (8)–(21) in state space against their closed forms."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.signal as sig

from hybridlab.errors import ConfigError
from hybridlab.plants.linear_drive import (
    OUT,
    REFERENCE_DRIVE,
    REFERENCE_RIG,
    LinearDrivePlant,
    butterworth_coefficients,
    pade_delay,
)

OMEGA_F = 2 * np.pi * 33
FLEXIBLE = replace(REFERENCE_RIG, rigid=False)


def plant(rig=REFERENCE_RIG) -> LinearDrivePlant:
    return LinearDrivePlant(REFERENCE_DRIVE, rig, 1 / 180, OMEGA_F)


def test_butterworth_coefficients_are_scipys_filter() -> None:
    _, a = sig.butter(3, OMEGA_F, analog=True)
    f = butterworth_coefficients(OMEGA_F)
    np.testing.assert_allclose(f / f[0], a / a[0], rtol=1e-12)
    assert f[-1] == 1.0


def test_pade_matches_the_delay_to_fourth_order() -> None:
    tau = 1 / 180
    num, den = pade_delay(tau)
    w = np.array([1.0, 10.0])
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    np.testing.assert_allclose(np.abs(h), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.angle(h), -w * tau, atol=float((w[-1] * tau) ** 5 / 100))


@pytest.mark.parametrize("rig", [REFERENCE_RIG, replace(FLEXIBLE, modal_damping=None,
                                 beam_damping=30.0, cylinder_damping=4.0)])  # fmt: skip
def test_state_space_is_eq_21_block_by_block(rig) -> None:
    """The state-space plant equals 004 Eq. (21) built from Eq. (8), (9), (10), (19), (20)."""
    p = plant(rig)
    w = np.array([0.5, 5.0, 80.0, 170.0, 400.0])
    np.testing.assert_allclose(
        p.response(w)[OUT.feedback_force, 0], p.plant_transfer(1j * w), rtol=1e-9
    )


def test_eq_10_and_eq_19_are_the_three_mass_chain() -> None:
    """Eq. (10)/(19) with a_i, b_i of Eq. (13)–(17) against a direct solve of the chain."""
    rig = replace(FLEXIBLE, modal_damping=None, beam_damping=30.0, cylinder_damping=4.0)
    m, b, k = rig.matrices()
    for s in (3j, 150j, 40 + 200j):
        q = np.linalg.solve(m * s**2 + b * s + k, np.array([1.0, 0.0, 0.0]))
        assert rig.position_per_motor_force(s) == pytest.approx(q[0], rel=1e-12)
        f_i = -(s**2) * (rig.inertial_weights() @ q)
        assert rig.inertial_force_per_position(s) * q[0] == pytest.approx(f_i, rel=1e-12)


def test_rigid_rig_inertial_force_is_minus_mc_acceleration() -> None:
    w = np.array([2.0, 8.0])
    r = plant().response(w)
    np.testing.assert_allclose(
        r[OUT.inertial_force, 0],
        REFERENCE_RIG.cylinder_mass * w**2 * r[OUT.cylinder_displacement, 0],
        rtol=1e-6,
    )


def test_flexible_rig_modes_have_the_modal_damping() -> None:
    freq, zeta = FLEXIBLE.modes()
    np.testing.assert_allclose(zeta, 0.05, rtol=1e-9)
    assert freq[0] == pytest.approx(
        np.sqrt(500.0 / (25 + 8 + REFERENCE_RIG.cylinder_mass)), rel=0.01
    )


def test_discrete_plant_holds_the_command_and_keeps_the_total_delay() -> None:
    """ZOH with the Padé reduced by T/2: same low-frequency phase as the continuous plant."""
    p = plant()
    w = np.array([1.0, 5.0])
    d = p.discrete(1e-3).response(w)
    c = p.response(w)
    np.testing.assert_allclose(
        d[OUT.cylinder_displacement, 0] / c[OUT.cylinder_displacement, 0], 1.0, atol=1e-6
    )
    np.testing.assert_allclose(d[OUT.feedback_force, 1] / c[OUT.feedback_force, 1], 1.0, atol=2e-6)
    with pytest.raises(ConfigError, match="delay"):
        replace(p, delay=1e-4).discrete(1e-3)
