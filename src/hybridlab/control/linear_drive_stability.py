"""Stability of the force-feedback loop of the linear drive, 004 §Controller design.

The continuous loop ``v_c = C(s) F_f`` closed around the plant of 004 Fig. 2
(:meth:`~hybridlab.plants.linear_drive.LinearDrivePlant.closed_loop`) is stable when no
closed-loop pole lies in the right half plane. A flexible rig's modes enter the loop through
the cylinder's inertial force (004 Eq. 19) and the controller does not model them, so
:func:`stability_check` is what the force-feedback test (:mod:`hybridlab.methods.force_feedback`)
runs before it builds a loop on a flexible rig. Poles in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybridlab.plants.linear_drive import LinearDrivePlant


@dataclass(frozen=True)
class StabilityCheck:
    """Closed-loop poles of the force-feedback loop and what they say.

    Attributes
    ----------
    poles
        Closed-loop poles (rad/s, continuous; or ``z`` for a discrete loop).
    unstable
        ``(frequency (rad/s), damping ratio)`` of every pole in the right half plane
        (outside the unit circle).
    """

    poles: np.ndarray
    unstable: tuple[tuple[float, float], ...]

    @property
    def stable(self) -> bool:
        """Whether no pole is unstable."""
        return not self.unstable

    @property
    def message(self) -> str:
        """One line for the user."""
        if self.stable:
            return "the force-feedback loop is stable"
        parts = ", ".join(f"{w:.1f} rad/s (damping {z:+.4f})" for w, z in self.unstable)
        return f"the force-feedback loop is unstable: poles near {parts}"


def stability_check(plant: LinearDrivePlant, controller: tuple[np.ndarray, ...]) -> StabilityCheck:
    """Poles of :meth:`~hybridlab.plants.linear_drive.LinearDrivePlant.closed_loop` with
    ``controller``; those with a positive real part are reported.

    Needed whenever the rig is flexible: its modes enter the loop through the
    inertial force (004 Eq. 19) and the controller does not model them (004 §Controller
    design: they "need not be included in the controller as long as they do not
    interfere with the system stability").
    """
    poles = np.linalg.eigvals(plant.closed_loop(controller)[0])
    # the drive's integrator cancelled by the controller's zero at s = 0 (a pole at 0
    # up to rounding) is not an instability
    cancelled = np.abs(poles) < 1e-6 * np.abs(poles).max()
    bad = poles[(np.real(poles) > 0.0) & (np.imag(poles) >= 0.0) & ~cancelled]
    unstable = tuple((float(abs(p)), float(-p.real / abs(p))) for p in sorted(bad, key=abs))
    return StabilityCheck(poles, unstable)
