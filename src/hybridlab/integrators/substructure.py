"""The numerical substructure as a compiled part: structure + integrator + experimental DOFs.

Every integrator of this package advances ``z = [x, ẋ]`` by a fixed linear map (see
:mod:`hybridlab.integrators.base`). Here that map is packed per batch member, so that the
structure itself may differ from member to member, and stepped by a numba kernel::

    w    = [x, ẋ, ẍ_g(t_k), ẍ_g(t_{k+1}), f_dev]                 (work vector, length W)
    z⁺   = Sᵀ w,      S = [Φᵀ; g0; g1; Ψᵀ]                          (one step)
    ẍ⁺   = Aᵀ w,      A = [−(M⁻¹K)ᵀ; −(M⁻¹C)ᵀ; 0; −ι; −(M⁻¹Γ)ᵀ]      (relative acceleration)

(``Sᵀ`` and ``Aᵀ`` are packed row by row, so each output is one contiguous dot product).

and the response at the experimental DOFs is ``d = Γᵀ x`` (and likewise for velocity and
acceleration): one value per device, each measured force going back into its own column of
``Γ`` (the device-force vector ``f_dev`` has one slot per device).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Pack
from hybridlab.errors import ConfigError
from hybridlab.integrators.base import StructureIntegrator

P_N, P_NDEV, P_STEP, P_ACC, P_GAMMA = range(5)
PARAMETER_FIELDS = ("n", "n_devices", "step", "acceleration", "connectivity")

S_W, S_NEXT, S_ACC = 0, 1, 2  # state blocks: work vector, next state scratch, acceleration


class NumericalSubstructure:
    """Per-member integrator maps of a linear structure, packed for the compiled kernels.

    Parameters
    ----------
    integrators
        One integrator per batch member, or one for all (same ``n``, devices and ``dt``).
    batch
        Batch size ``B``.
    """

    def __init__(self, integrators: Sequence[StructureIntegrator], batch: int) -> None:
        if len(integrators) not in (1, batch):
            raise ConfigError("structure", len(integrators), f"1 or {batch} structures")
        first = integrators[0]
        n, n_dev = first.structure.n_dof, first.structure.n_devices
        for integ in integrators:
            if (integ.structure.n_dof, integ.structure.n_devices) != (n, n_dev):
                raise ConfigError(
                    "structure", integ.structure.n_dof, f"{n} DOFs and {n_dev} devices in all"
                )
        self.integrators = list(integrators)
        self.structure = first.structure
        self.dt = first.dt
        self.n = n
        self.n_devices = n_dev
        self.width = 2 * n + 2 + n_dev
        pack = Pack(PARAMETER_FIELDS, batch)
        pack.add("n", n)
        pack.add("n_devices", n_dev)
        # stored transposed, one contiguous row per output, for the kernels' inner loops
        step = np.stack([i._step_t.T for i in integrators])
        acc = np.stack([i._acc_t.T for i in integrators])
        pack.add("step", step, (2 * n, self.width))
        pack.add("acceleration", acc, (n, self.width))
        gamma = np.stack([i.structure.devices for i in integrators])
        pack.add("connectivity", gamma, (n, n_dev))
        self.parameters = pack.array()

    @property
    def state_size(self) -> int:
        """Length of one member's state: work vector, next-state scratch, acceleration."""
        return self.width + 3 * self.n


def as_excitation(ground_acceleration: np.ndarray, batch: int) -> np.ndarray:
    """The ground acceleration ``(1, N)`` (shared) or ``(B, N)`` (one per member), m/s²."""
    ag = np.atleast_2d(np.asarray(ground_acceleration, dtype=float))
    if ag.ndim != 2 or ag.shape[0] not in (1, batch):
        raise ConfigError("excitation", ag.shape, f"1 or {batch} ground motions")
    return np.ascontiguousarray(ag)


@njit(cache=True)
def substructure_reset(p: np.ndarray, s: np.ndarray, ag: float) -> None:
    """Structure at rest, ground acceleration ``ag`` (m/s²) at ``t_0``, no device force."""
    s[:] = 0.0
    n = int(p[P_N])
    s[2 * n + 1] = ag
    _acceleration(p, s)


@njit(cache=True)
def _acceleration(p: np.ndarray, s: np.ndarray) -> None:
    n = int(p[P_N])
    width = 2 * n + 2 + int(p[P_NDEV])
    acc = p[int(p[P_ACC]) : int(p[P_ACC]) + width * n]
    base = width + 2 * n
    for j in range(n):
        total = 0.0
        row = j * width
        for i in range(width):
            total += s[i] * acc[row + i]
        s[base + j] = total


@njit(cache=True)
def substructure_advance(
    p: np.ndarray, s: np.ndarray, ag0: float, ag1: float, f_dev: np.ndarray
) -> None:
    """One step ``t_k → t_{k+1}`` with the device forces ``f_dev`` (N) held over it.

    ``z⁺ = Sᵀ [z; ag0; ag1; f_dev]`` and ``ẍ⁺ = Aᵀ [z⁺; ag0; ag1; f_dev]`` (module
    docstring); ``ag0``, ``ag1`` are the ground accelerations (m/s²) at both ends.
    """
    n = int(p[P_N])
    n_dev = int(p[P_NDEV])
    width = 2 * n + 2 + n_dev
    step = p[int(p[P_STEP]) : int(p[P_STEP]) + width * 2 * n]
    s[2 * n] = ag0
    s[2 * n + 1] = ag1
    for j in range(n_dev):
        s[2 * n + 2 + j] = f_dev[j]
    nxt = width
    for j in range(2 * n):
        total = 0.0
        row = j * width
        for i in range(width):
            total += s[i] * step[row + i]
        s[nxt + j] = total
    for j in range(2 * n):
        s[j] = s[nxt + j]
    _acceleration(p, s)


@njit(cache=True)
def device_response(p: np.ndarray, s: np.ndarray, device: int) -> tuple[float, float, float]:
    """Deformation, its rate and its acceleration of device ``device``: ``Γᵀ x``, ``Γᵀ ẋ``,
    ``Γᵀ ẍ`` (m, m/s, m/s², relative to the ground)."""
    n = int(p[P_N])
    n_dev = int(p[P_NDEV])
    gamma = int(p[P_GAMMA])
    width = 2 * n + 2 + n_dev
    x = 0.0
    v = 0.0
    a = 0.0
    for i in range(n):
        g = p[gamma + i * n_dev + device]
        x += g * s[i]
        v += g * s[n + i]
        a += g * s[width + 2 * n + i]
    return x, v, a


@njit(cache=True)
def dof_velocity(p: np.ndarray, s: np.ndarray, dof: int) -> float:
    """Velocity of DOF ``dof`` relative to the ground (m/s)."""
    return s[int(p[P_N]) + dof]


@njit(cache=True)
def dof_displacement(s: np.ndarray, dof: int) -> float:
    """Displacement of DOF ``dof`` relative to the ground (m)."""
    return s[dof]
