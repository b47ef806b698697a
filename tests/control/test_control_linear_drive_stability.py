"""Stability of the force-feedback loop on the linear drive (004 §Controller design)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hybridlab.control.linear_drive_stability import stability_check
from hybridlab.control.virtual_dynamics import DesiredSystem, LoopShapingDesign
from hybridlab.plants.linear_drive import REFERENCE_DRIVE, REFERENCE_RIG, LinearDrivePlant

OMEGA_F = 2 * np.pi * 33
VOLUME = np.pi / 4 * 0.0762**2 * 0.6
FLEXIBLE = replace(REFERENCE_RIG, rigid=False)


def plant(rig=REFERENCE_RIG) -> LinearDrivePlant:
    return LinearDrivePlant(REFERENCE_DRIVE, rig, 1 / 180, OMEGA_F)


def test_flexible_rig_makes_the_eq_29_loop_unstable_and_the_check_says_so() -> None:
    """Illustrative flexible rig at 5 % modal damping: unstable near 165–178 rad/s."""
    for wn, zeta in ((3.0, 0.01), (5.0, 0.0), (5.0, 0.05), (7.0, 0.01)):
        desired = DesiredSystem.from_viv(4, zeta, wn, VOLUME)
        design = LoopShapingDesign(desired, OMEGA_F, REFERENCE_RIG.cylinder_mass)
        check = stability_check(plant(FLEXIBLE), design.state_space())
        assert not check.stable
        assert all(165.0 <= f <= 178.0 for f, _ in check.unstable)
        assert "unstable" in check.message and "rad/s" in check.message
        assert stability_check(plant(), design.state_space()).stable
