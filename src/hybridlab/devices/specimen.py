"""Specimens as compiled parts: the physical substructure inside a virtual lab.

Every specimen kind declares itself beside its model (:mod:`hybridlab.devices.specimen_kind`
gives the contract and the decorator); this module imports the modules that declare the
package's kinds and exposes the dispatch generated over every declared kind
(:meth:`hybridlab.parts.Family.generate`):

- ``specimen_force(kind, p, s, x, v, current) -> f`` (N);
- ``specimen_commit(kind, p, s, x, v, current, dt)``;

with ``kind`` the code :data:`SPECIMENS` gives the model's class (``NONE = -1``: no
specimen, no force). The static imports below are also what puts those modules in the
kernel cache's stamp of every kernel that calls the dispatch.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.devices import fluid_dampers as fluid_dampers
from hybridlab.devices import frame as frame
from hybridlab.devices import friction as friction
from hybridlab.devices import hysteretic as hysteretic
from hybridlab.devices import mr_damper as mr_damper
from hybridlab.devices import mr_specimens as mr_specimens
from hybridlab.devices import viscous as viscous
from hybridlab.devices import wake_oscillator as wake_oscillator
from hybridlab.devices.samples import each_sample
from hybridlab.devices.specimen_kind import SPECIMENS, specimen
from hybridlab.parts import NONE


@njit(cache=True)
def spring_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    """``f = k x`` (N), ``p = [k (N/m)]``."""
    return p[0] * x


@njit(cache=True)
def kelvin_voigt_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    """``f = k x + c ẋ`` (N), ``p = [k (N/m), c (N·s/m)]``."""
    return p[0] * x + p[1] * v


@njit(cache=True)
def spring_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`spring_force` sample by sample (:func:`~hybridlab.devices.samples.each_sample`)."""
    for j in range(out.size):
        out[j] = spring_force(p[j], p[j, :0], x[j], v[j], current[j])


@njit(cache=True)
def kelvin_voigt_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`kelvin_voigt_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = kelvin_voigt_force(p[j], p[j, :0], x[j], v[j], current[j])


@specimen("linear_spring", (("stiffness", "N/m"),), force=spring_force)
class LinearSpring:
    """Linear elastic specimen, ``f = k x``.

    Parameters
    ----------
    stiffness
        ``k`` (N/m); a float or ``(B,)`` values.
    """

    def __init__(self, stiffness: float | np.ndarray) -> None:
        self.stiffness = stiffness

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray:
        """``f = k x`` (N), by :func:`spring_force`."""
        return each_sample(spring_forces, (self.stiffness,), x, v, current)


@specimen("kelvin_voigt", (("stiffness", "N/m"), ("damping", "N·s/m")), force=kelvin_voigt_force)
class KelvinVoigt:
    """Linear spring and dashpot in parallel, ``f = k x + c ẋ`` (the RTHS benchmark's
    specimen, ``rths_benchmark.md`` "Partition").

    Parameters
    ----------
    stiffness
        ``k`` (N/m); a float or ``(B,)`` values.
    damping
        ``c`` (N·s/m); a float or ``(B,)`` values.
    """

    def __init__(self, stiffness: float | np.ndarray, damping: float | np.ndarray) -> None:
        self.stiffness = stiffness
        self.damping = damping

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray:
        """``f = k x + c ẋ`` (N), by :func:`kelvin_voigt_force`."""
        return each_sample(kelvin_voigt_forces, (self.stiffness, self.damping), x, v, current)


_dispatch = SPECIMENS.generate(__file__)
specimen_force = _dispatch.specimen_force
specimen_commit = _dispatch.specimen_commit


def specimen_part(model: object | None, batch: int) -> tuple[int, np.ndarray]:
    """Kind code and per-member parameters ``(B, P)`` of a specimen model (``None``: no
    specimen, :data:`~hybridlab.parts.NONE` with one zero parameter); the kind's state
    size is ``SPECIMENS.state_size(kind)``.

    Raises
    ------
    hybridlab.parts.PartError
        When the model's class is not a declared specimen kind, naming it.
    """
    if model is None:
        return NONE, np.zeros((batch, 1))
    return SPECIMENS.pack(model, batch)
