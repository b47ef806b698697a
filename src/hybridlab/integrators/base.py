"""Fixed-step integrators of linear structures as precomputed linear maps.

For the linear structure ``M ẍ + C ẋ + K x = −M ι ẍ_g − Γ f_dev`` (000 §3.2 Eq. (3.1)) every
scheme of this package advances the state ``z = [x, ẋ]`` over one step ``t_k → t_{k+1}`` by
the fixed linear map

.. math::

    z_{k+1} = \\Phi z_k + g_0 \\ddot x_g(t_k) + g_1 \\ddot x_g(t_{k+1}) + \\Psi f_{dev},

with the device force held constant over the step. The maps are computed once at
construction; the compiled numerical substructure (:mod:`hybridlab.integrators.substructure`)
steps them. The force lag of the real-time loop (the force measured at ``t_k`` is used over
``[t_k, t_{k+1}]``, 000 §3.4.3 Eq. (3.10)) is the caller's business.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hybridlab.errors import ConfigError
from hybridlab.structures.linear import LinearStructure

FloatArray = NDArray[np.float64]


class DiscreteMaps(NamedTuple):
    """One-step map ``z⁺ = Φ z + g0 ẍ_g(t_k) + g1 ẍ_g(t_{k+1}) + Ψ f_dev``, ``z = [x, ẋ]``.

    Attributes
    ----------
    phi
        (2n, 2n) state transition (dimensionless / s / 1/s blocks).
    g0, g1
        (2n,) ground-acceleration gains for the start and end of the step (s², s).
    psi
        (2n, n_dev) device-force gain (s²/kg, s/kg).
    """

    phi: FloatArray
    g0: FloatArray
    g1: FloatArray
    psi: FloatArray


def _frozen(array: FloatArray) -> FloatArray:
    array = np.ascontiguousarray(array, dtype=np.float64)
    array.setflags(write=False)
    return array


class StructureIntegrator(ABC):
    """Base class of the fixed-step linear-structure integrators.

    Parameters
    ----------
    structure
        The linear structure (SI).
    dt
        Fixed time step (s), positive.

    Attributes
    ----------
    structure : LinearStructure
    dt : float
        Time step (s).
    maps : DiscreteMaps
        The one-step linear map (read-only arrays).

    Notes
    -----
    An integrator is the discretisation only: the compiled numerical substructure
    (:class:`~hybridlab.integrators.substructure.NumericalSubstructure`) steps its map, and
    :func:`~hybridlab.integrators.substructure.simulate` runs whole records on it.
    """

    name: ClassVar[str] = "integrator"

    def __init__(self, structure: LinearStructure, dt: float) -> None:
        if not isinstance(structure, LinearStructure):
            raise ConfigError("structure", type(structure).__name__, "a LinearStructure")
        try:
            step = float(dt)
        except (TypeError, ValueError):
            raise ConfigError("dt", dt, "a positive time step in s") from None
        if not math.isfinite(step) or step <= 0.0:
            raise ConfigError("dt", dt, "a positive time step in s")
        self.structure = structure
        self.dt = step
        n = structure.n_dof
        n_dev = structure.n_devices

        phi, g0, g1, psi = self._discrete_maps()
        self.maps = DiscreteMaps(_frozen(phi), _frozen(g0), _frozen(g1), _frozen(psi))

        # Row layout of the work vector w = [x, v, ag0, ag1, f_dev] (length 2n + 2 + n_dev).
        i_ag0, i_ag1, i_f = 2 * n, 2 * n + 1, 2 * n + 2
        width = 2 * n + 2 + n_dev
        step_t = np.empty((width, 2 * n))
        step_t[: 2 * n] = phi.T
        step_t[i_ag0] = g0
        step_t[i_ag1] = g1
        step_t[i_f:] = psi.T
        self._step_t = _frozen(step_t)

        # ẍ = −M⁻¹K x − M⁻¹C ẋ − ι ẍ_g(t_{k+1}) − M⁻¹Γ f_dev, evaluated on the same w.
        mass = structure.mass
        acc_t = np.zeros((width, n))
        acc_t[:n] = -np.linalg.solve(mass, structure.stiffness).T
        acc_t[n : 2 * n] = -np.linalg.solve(mass, structure.damping).T
        acc_t[i_ag1] = -structure.influence
        acc_t[i_f:] = -np.linalg.solve(mass, structure.devices).T
        self._acc_t = _frozen(acc_t)

    @abstractmethod
    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return ``(Φ, g0, g1, Ψ)`` for ``self.structure`` and ``self.dt``."""
