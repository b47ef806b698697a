"""Coulomb friction (003 Table 1: 4.45 N and 35.6 N of the frame's free-vibration fits).

``F = F_c sgn v`` is discontinuous at ``v = 0``; inside a fixed-step integration it is
regularised as ``F = F_c tanh(v / v_r)`` with a small velocity ``v_r`` (default 1 mm/s),
which is the sign function for ``|v| ≫ v_r``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hybridlab.devices.samples import each_sample
from hybridlab.devices.specimen_kind import specimen

REGULARISATION_VELOCITY = 1e-3
"""Default ``v_r`` (m/s) of the regularised sign function."""


@njit(cache=True)
def coulomb_force(f_c: float, v_r: float, v: float) -> float:
    """``F = F_c tanh(v / v_r)`` (N) at velocity ``v`` (m/s)."""
    if f_c == 0.0:
        return 0.0
    return f_c * math.tanh(v / v_r)


@njit(cache=True)
def coulomb_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`coulomb_force` as a specimen, ``p = [F_c, v_r]``."""
    return coulomb_force(p[0], p[1], v)


@njit(cache=True)
def coulomb_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`coulomb_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = coulomb_force(p[j, 0], p[j, 1], v[j])


@specimen(
    "coulomb_friction",
    (("friction_force", "N"), ("regularisation_velocity", "m/s")),
    force=coulomb_specimen_force,
)
class CoulombFriction:
    """Regularised Coulomb friction ``F = F_c tanh(v / v_r)``.

    Parameters
    ----------
    force
        Friction force ``F_c`` (N).
    regularisation_velocity
        ``v_r`` (m/s).
    """

    def __init__(
        self, force: float | np.ndarray, regularisation_velocity: float = REGULARISATION_VELOCITY
    ) -> None:
        self.friction_force = force
        self.regularisation_velocity = regularisation_velocity

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray | None = None) -> np.ndarray:
        """``F_c tanh(v / v_r)`` (N), ``(B,)``, by :func:`coulomb_force`."""
        row = (self.friction_force, self.regularisation_velocity)
        return each_sample(coulomb_forces, row, x, v, current)
