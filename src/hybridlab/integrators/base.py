"""Fixed-step integrators of linear structures as precomputed linear maps.

For the linear structure ``M ẍ + C ẋ + K x = −M ι ẍ_g − Γ f_dev`` (000 §3.2 Eq. (3.1)) every
scheme of this package advances the state ``z = [x, ẋ]`` over one step ``t_k → t_{k+1}`` by
the fixed linear map

.. math::

    z_{k+1} = \\Phi z_k + g_0 \\ddot x_g(t_k) + g_1 \\ddot x_g(t_{k+1}) + \\Psi f_{dev},

with the device force held constant over the step. The maps are computed once at
construction; :meth:`StructureIntegrator.step` is a single matrix product into preallocated
buffers. The force lag of the real-time loop (the force measured at ``t_k`` is used over
``[t_k, t_{k+1}]``, 000 §3.4.3 Eq. (3.10)) is the caller's business.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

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


def _read_only(view: FloatArray) -> FloatArray:
    view.flags.writeable = False
    return view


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
    Usage: ``reset(batch)`` (optionally with initial conditions), then ``step(ag0, ag1, f)``
    once per sample. :attr:`displacement`, :attr:`velocity` and :attr:`acceleration` are
    read-only views of internal buffers that the next ``step``/``reset`` overwrite; copy
    them to keep them.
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
        self._n = n
        self._n_dev = n_dev

        phi, g0, g1, psi = self._discrete_maps()
        self.maps = DiscreteMaps(_frozen(phi), _frozen(g0), _frozen(g1), _frozen(psi))

        # Row layout of the work vector w = [x, v, ag0, ag1, f_dev] (length 2n + 2 + n_dev).
        self._i_ag0 = 2 * n
        self._i_ag1 = 2 * n + 1
        self._i_f = 2 * n + 2
        width = 2 * n + 2 + n_dev
        step_t = np.empty((width, 2 * n))
        step_t[: 2 * n] = phi.T
        step_t[self._i_ag0] = g0
        step_t[self._i_ag1] = g1
        step_t[self._i_f :] = psi.T
        self._step_t = _frozen(step_t)

        # ẍ = −M⁻¹K x − M⁻¹C ẋ − ι ẍ_g(t_{k+1}) − M⁻¹Γ f_dev, evaluated on the same w.
        mass = structure.mass
        acc_t = np.zeros((width, n))
        acc_t[:n] = -np.linalg.solve(mass, structure.stiffness).T
        acc_t[n : 2 * n] = -np.linalg.solve(mass, structure.damping).T
        acc_t[self._i_ag1] = -structure.influence
        acc_t[self._i_f :] = -np.linalg.solve(mass, structure.devices).T
        self._acc_t = _frozen(acc_t)

        self._batch = 0
        self._w = np.zeros((0, width))
        self._z_next = np.zeros((0, 2 * n))
        self._acc = np.zeros((0, n))
        self._bind_views()

    @property
    def label(self) -> str:
        """The scheme as a message names it, with its parameters."""
        return self.name

    def stable_step(self, omega: float, zeta: float = 0.0) -> float:
        """Largest stable time step of this scheme for a mode ``(ω, ζ)``.

        The one-step map of ``ẍ + 2ζω ẋ + ω² x = 0`` has spectral radius ≤ 1 at every
        ``h`` up to this one (each scheme's ``_stable_step`` states its closed form and
        source).

        Parameters
        ----------
        omega
            Undamped circular frequency of the mode (rad/s), ≥ 0.
        zeta
            Its damping ratio (fraction of critical), ≥ 0.

        Returns
        -------
        float
            The step (s); ``math.inf`` when every step is stable (an unconditionally
            stable scheme, or ``ω = 0``), 0.0 when none is.

        Raises
        ------
        ConfigError
            For a negative or non-finite ``omega`` or ``zeta``.
        """
        if not isinstance(omega, int | float) or not (math.isfinite(omega) and omega >= 0.0):
            raise ConfigError("omega_max", omega, "a circular frequency >= 0 in rad/s")
        if not isinstance(zeta, int | float) or not (math.isfinite(zeta) and zeta >= 0.0):
            raise ConfigError("damping_ratio_max", zeta, "a damping ratio >= 0")
        return self._stable_step(float(omega), float(zeta))

    @abstractmethod
    def _stable_step(self, omega: float, zeta: float) -> float:
        """:meth:`stable_step` of valid ``omega`` and ``zeta``."""

    @abstractmethod
    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return ``(Φ, g0, g1, Ψ)`` for ``self.structure`` and ``self.dt``."""

    def _bind_views(self) -> None:
        n = self._n
        self._x_view = _read_only(self._w[:, :n])
        self._v_view = _read_only(self._w[:, n : 2 * n])
        self._z_view = _read_only(self._w[:, : 2 * n])
        self._acc_view = _read_only(self._acc[:])

    @property
    def batch(self) -> int:
        """Batch size B of the last :meth:`reset`."""
        return self._batch

    def reset(
        self,
        batch: int,
        x0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
        ag: ArrayLike = 0.0,
        f_dev: ArrayLike | None = None,
    ) -> None:
        """Allocate the state buffers for ``batch`` runs and set the initial state.

        Parameters
        ----------
        batch
            Batch size B ≥ 1.
        x0, v0
            Initial displacements (m) and velocities (m/s) relative to the ground,
            broadcastable to (B, n); default zero.
        ag, f_dev
            Ground acceleration (m/s², (B,)) and device forces (N, (B, n_dev)) at the initial
            time, used only for the initial :attr:`acceleration`; default zero.
        """
        if isinstance(batch, bool) or not isinstance(batch, int | np.integer) or batch < 1:
            raise ConfigError("batch", batch, "a positive integer batch size")
        n = self._n
        b = int(batch)
        self._batch = b
        self._w = np.zeros((b, self._step_t.shape[0]))
        self._z_next = np.zeros((b, 2 * n))
        self._acc = np.zeros((b, n))
        if x0 is not None:
            self._w[:, :n] = np.broadcast_to(np.asarray(x0, dtype=np.float64), (b, n))
        if v0 is not None:
            self._w[:, n : 2 * n] = np.broadcast_to(np.asarray(v0, dtype=np.float64), (b, n))
        self._w[:, self._i_ag1] = ag
        if f_dev is not None and self._n_dev:
            self._w[:, self._i_f :] = f_dev
        self._bind_views()

    def step(self, ag0: ArrayLike, ag1: ArrayLike, f_dev: ArrayLike | None = None) -> None:
        """Advance every run of the batch by one step ``t_k → t_{k+1}`` in place.

        Parameters
        ----------
        ag0, ag1
            (B,) ground acceleration at ``t_k`` and ``t_{k+1}`` (m/s²).
        f_dev
            (B, n_dev) device forces held over the step (N); ``None`` for zero.

        Notes
        -----
        Computes ``z⁺ = Φ z + g0 ag0 + g1 ag1 + Ψ f_dev`` as one product with preallocated
        output; nothing of the batch size is allocated.
        """
        w = self._w
        w[:, self._i_ag0] = ag0
        w[:, self._i_ag1] = ag1
        if self._n_dev:
            if f_dev is None:
                w[:, self._i_f :] = 0.0
            else:
                w[:, self._i_f :] = f_dev
        np.matmul(w, self._step_t, out=self._z_next)
        w[:, : 2 * self._n] = self._z_next

    @property
    def state(self) -> FloatArray:
        """(B, 2n) state ``z = [x, ẋ]`` at the current time (m, m/s); read-only view."""
        return self._z_view

    @property
    def displacement(self) -> FloatArray:
        """(B, n) displacements relative to the ground at the current time (m); read-only."""
        return self._x_view

    @property
    def velocity(self) -> FloatArray:
        """(B, n) velocities relative to the ground at the current time (m/s); read-only."""
        return self._v_view

    @property
    def acceleration(self) -> FloatArray:
        """(B, n) relative acceleration at the current time (m/s²); read-only view.

        From the equation of motion at ``t_{k+1}`` with the ground acceleration ``ag1`` and
        the device force held over the last step:
        ``ẍ = M⁻¹(−K x − C ẋ − Γ f_dev) − ι ẍ_g(t_{k+1})``; after :meth:`reset` it uses the
        ``ag`` and ``f_dev`` given there. Add ``ι ẍ_g`` for the absolute acceleration.
        """
        np.matmul(self._w, self._acc_t, out=self._acc)
        return self._acc_view

    def simulate(
        self,
        ground: ArrayLike,
        f_dev: ArrayLike | None = None,
        x0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Run a whole record with a prescribed device force (no feedback).

        Parameters
        ----------
        ground
            Ground acceleration at the samples ``t_k = k dt``, (N + 1,) or (B, N + 1) (m/s²).
        f_dev
            Device forces held over step k, (N, n_dev) or (B, N, n_dev) (N); default zero.
        x0, v0
            Initial conditions as in :meth:`reset`.

        Returns
        -------
        displacement, velocity, acceleration
            (B, N + 1, n) histories (m, m/s, m/s²) at the samples; the acceleration at
            ``t_0`` uses the force of step 0 and at ``t_{k+1}`` that of step k.
        """
        ag = np.atleast_2d(np.asarray(ground, dtype=np.float64))
        b, samples = ag.shape
        steps = samples - 1
        if steps < 1:
            raise ConfigError("ground", f"{samples} samples", "at least two samples")
        n, n_dev = self._n, self._n_dev
        if f_dev is None:
            forces = np.zeros((b, steps, n_dev))
        else:
            forces = np.broadcast_to(np.asarray(f_dev, dtype=np.float64), (b, steps, n_dev))
        x = np.empty((b, samples, n))
        v = np.empty((b, samples, n))
        a = np.empty((b, samples, n))
        self.reset(b, x0, v0, ag[:, 0], forces[:, 0])
        x[:, 0], v[:, 0], a[:, 0] = self.displacement, self.velocity, self.acceleration
        for k in range(steps):
            self.step(ag[:, k], ag[:, k + 1], forces[:, k])
            x[:, k + 1], v[:, k + 1], a[:, k + 1] = (
                self.displacement,
                self.velocity,
                self.acceleration,
            )
        return x, v, a
