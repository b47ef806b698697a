"""Linear viscous damper."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.devices.current_driver import Param, as_parameter, check_batch
from hybridlab.devices.samples import each_sample
from hybridlab.devices.specimen_kind import specimen


@njit(cache=True)
def viscous_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    """``f = c ẋ`` (N), ``p = [c (N·s/m)]``."""
    return p[0] * v


@njit(cache=True)
def viscous_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`viscous_force` sample by sample (:func:`~hybridlab.devices.samples.each_sample`)."""
    for j in range(out.size):
        out[j] = viscous_force(p[j], p[j, :0], x[j], v[j], current[j])


@specimen("viscous", (("c", "N·s/m"),), force=viscous_force)
class LinearViscousDamper:
    """Linear viscous damper, :math:`f = c\\,\\dot x`.

    Parameters
    ----------
    c
        Damping coefficient (N·s/m); float or ``(B,)`` array.
    """

    def __init__(self, c: ArrayLike) -> None:
        self.c: Param = as_parameter(c, "c")

    def reset(self, batch: int) -> None:
        """Nothing to reset (memoryless); checks that a (B,) ``c`` has length ``batch``."""
        check_batch({"c": self.c}, batch, type(self).__name__)

    def force(
        self, x: ArrayLike, v: ArrayLike, current: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Force :math:`f = c\\,\\dot x` (N), ``(B,)``.

        Parameters
        ----------
        x
            Stroke (m), ``(B,)``; not used.
        v
            Stroke velocity (m/s), ``(B,)``.
        current
            Ignored (kept for the common interface).
        """
        return each_sample(viscous_forces, (self.c,), x, v, current)
