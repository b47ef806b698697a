"""Fluid dampers of the EFT frame (003 "Test Structure", Fig. 8 and Fig. 11(a)).

- **Taylor damper**: the fluid-viscous damper of Taylor Devices, ``F = C |v|^α sgn v``
  (N), with ``C`` in N·(s/m)^α and exponent ``α`` (``α = 1``: linear viscous);
- **asymmetric shock absorber**: an automobile shock absorber, ``F = C₊ |v|^α`` for
  ``v > 0`` and ``F = −C₋ |v|^α`` for ``v < 0``; 003 Fig. 11(a) shows about three times the
  force in the negative direction (``C₋ ≈ 3 C₊``). Two mounted in opposition (003 Fig. 2,
  Fig. 5) act together as ``(C₊ + C₋) |v|^α sgn v``.

Both are memoryless; their kernels are used by :mod:`hybridlab.devices.specimen` and by
the EFT frame (:mod:`hybridlab.devices.frame`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hybridlab.devices.samples import each_sample
from hybridlab.devices.specimen_kind import specimen


@njit(cache=True)
def taylor_damper_force(c: float, alpha: float, v: float) -> float:
    """``F = C |v|^α sgn v`` (N) at velocity ``v`` (m/s); ``C`` in N·(s/m)^α."""
    if v == 0.0:
        return 0.0
    return math.copysign(c * abs(v) ** alpha, v)


@njit(cache=True)
def shock_absorber_force(c_pos: float, c_neg: float, alpha: float, v: float) -> float:
    """``C₊ |v|^α`` for ``v > 0``, ``−C₋ |v|^α`` for ``v < 0`` (N); ``C±`` in N·(s/m)^α."""
    if v > 0.0:
        return c_pos * v**alpha
    if v < 0.0:
        return -c_neg * (-v) ** alpha
    return 0.0


@njit(cache=True)
def taylor_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`taylor_damper_force` as a specimen, ``p = [C, α]``."""
    return taylor_damper_force(p[0], p[1], v)


@njit(cache=True)
def shock_absorber_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`shock_absorber_force` as a specimen, ``p = [C₊, C₋, α]``."""
    return shock_absorber_force(p[0], p[1], p[2], v)


@njit(cache=True)
def taylor_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`taylor_damper_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = taylor_damper_force(p[j, 0], p[j, 1], v[j])


@njit(cache=True)
def shock_absorber_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`shock_absorber_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = shock_absorber_force(p[j, 0], p[j, 1], p[j, 2], v[j])


@specimen("taylor_damper", (("c", "N·(s/m)^α"), ("alpha", "1")), force=taylor_specimen_force)
class TaylorDamper:
    """Fluid-viscous damper ``F = C |v|^α sgn v``.

    Parameters
    ----------
    c
        Damping constant ``C`` (N·(s/m)^α).
    alpha
        Velocity exponent ``α`` (1 is linear viscous; Taylor dampers 0.3–1).
    """

    def __init__(self, c: float | np.ndarray, alpha: float | np.ndarray = 1.0) -> None:
        self.c = c
        self.alpha = alpha

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray | None = None) -> np.ndarray:
        """``C |v|^α sgn v`` (N), ``(B,)``, by :func:`taylor_damper_force`."""
        return each_sample(taylor_forces, (self.c, self.alpha), x, v, current)


@specimen(
    "shock_absorber",
    (("c_positive", "N·(s/m)^α"), ("c_negative", "N·(s/m)^α"), ("alpha", "1")),
    force=shock_absorber_specimen_force,
)
class ShockAbsorber:
    """Asymmetric shock absorber: ``C₊ |v|^α`` in extension, ``−C₋ |v|^α`` in compression.

    Parameters
    ----------
    c_positive, c_negative
        ``C₊`` and ``C₋`` (N·(s/m)^α).
    alpha
        Velocity exponent ``α``.
    """

    def __init__(
        self,
        c_positive: float | np.ndarray,
        c_negative: float | np.ndarray,
        alpha: float | np.ndarray = 1.0,
    ) -> None:
        self.c_positive = c_positive
        self.c_negative = c_negative
        self.alpha = alpha

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray | None = None) -> np.ndarray:
        """The asymmetric force (N), ``(B,)``, by :func:`shock_absorber_force`."""
        row = (self.c_positive, self.c_negative, self.alpha)
        return each_sample(shock_absorber_forces, row, x, v, current)
