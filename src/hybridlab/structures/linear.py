"""Linear structures with discrete devices, in relative coordinates.

A :class:`LinearStructure` holds the mass, damping and stiffness matrices of a numerical
substructure, the ground-motion influence vector and the connectivity of the devices (dampers,
actuators, test specimens) that act on it. Its equation of motion is

.. math::

    M \\ddot x + C \\dot x + K x = -M \\iota \\ddot x_g(t) - \\Gamma f_{dev}(t),

the matrix form of 000 §3.2 Eq. (3.1) with the ground motion as external force and the
measured device reaction on the left, as in the SDOF form 000 §3.4.1 Eq. (3.4)
(``m_a ẍ_a + c_a ẋ_a + k_a x_a + f_D = −m_a z̈``). ``x`` are the displacements relative to
the ground, ``ι`` the influence vector and ``Γ`` the device connectivity: the deformation of the
devices is ``d = Γᵀ x`` and ``f_dev`` is the force each device exerts resisting that deformation
(a linear viscous damper has ``f_dev = c_d Γᵀ ẋ``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

FloatArray = NDArray[np.float64]

_SYMMETRY_RTOL = 1e-9


class StateMatrices(NamedTuple):
    """Continuous first-order form ``ż = A z + B_ground ẍ_g + B_dev f_dev`` for ``z = [x, ẋ]``.

    Attributes
    ----------
    A
        (2n, 2n) system matrix ``[[0, I], [−M⁻¹K, −M⁻¹C]]`` (1/s, 1/s²).
    B_ground
        (2n,) ground-acceleration input ``[0, −ι]`` (dimensionless: (m/s²)/(m/s²)).
    B_dev
        (2n, n_dev) device-force input ``[0, −M⁻¹Γ]`` (1/kg).
    """

    A: FloatArray
    B_ground: FloatArray
    B_dev: FloatArray


def _frozen(array: FloatArray) -> FloatArray:
    array.setflags(write=False)
    return array


def _as_matrix(value: ArrayLike, key: str, n: int | None) -> FloatArray:
    """Convert to a finite square float matrix, (n, n) when ``n`` is given."""
    try:
        matrix = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError):
        raise ConfigError(key, value, "a square matrix of real numbers") from None
    if matrix.ndim == 0 and n == 1:
        matrix = matrix.reshape(1, 1)
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or matrix.shape[0] == 0:
        raise ConfigError(key, f"array of shape {matrix.shape}", "a non-empty square matrix")
    if n is not None and matrix.shape != (n, n):
        raise ConfigError(
            key, f"array of shape {matrix.shape}", f"an ({n}, {n}) matrix like the mass matrix"
        )
    if not np.all(np.isfinite(matrix)):
        raise ConfigError(key, "a matrix with non-finite entries", "finite numbers only")
    scale = float(np.max(np.abs(matrix)))
    if np.max(np.abs(matrix - matrix.T)) > _SYMMETRY_RTOL * scale:
        raise ConfigError(key, "a non-symmetric matrix", "a symmetric matrix")
    return 0.5 * (matrix + matrix.T)


def _names(value: tuple[str, ...] | list[str], count: int, key: str, stem: str) -> tuple[str, ...]:
    if len(value) == 0:
        return tuple(f"{stem}{i + 1}" for i in range(count))
    names = tuple(value)
    if len(names) != count or not all(isinstance(name, str) and name for name in names):
        raise ConfigError(key, names, f"{count} non-empty names")
    if len(set(names)) != count:
        raise ConfigError(key, names, "names that are all different")
    return names


@dataclass(frozen=True, eq=False)
class LinearStructure:
    """A linear structure ``M ẍ + C ẋ + K x = −M ι ẍ_g − Γ f_dev`` (000 §3.2 Eq. (3.1)).

    Parameters
    ----------
    mass
        (n, n) symmetric positive-definite mass matrix ``M`` (kg).
    damping
        (n, n) symmetric damping matrix ``C`` (N·s/m).
    stiffness
        (n, n) symmetric stiffness matrix ``K`` (N/m).
    influence
        (n,) ground-motion influence vector ``ι`` (dimensionless); default all ones
        (every degree of freedom is a horizontal translation in the direction of the motion).
    devices
        (n, n_dev) device connectivity ``Γ`` (dimensionless): device ``j`` deforms by
        ``d_j = Γ[:, j] · x`` (m) and its force ``f_dev[j]`` (N, positive when resisting a
        positive ``d_j``) enters the equation of motion as ``−Γ[:, j] f_dev[j]``. A 1-D array
        is one device. Default: no devices, shape (n, 0).
    dof_names
        Names of the n degrees of freedom; default ``("dof1", …)``.
    device_names
        Names of the n_dev devices; default ``("device1", …)``.

    Raises
    ------
    ConfigError
        When a matrix has the wrong shape, is not symmetric or not finite, the mass matrix is
        not positive definite, or a name list has the wrong length or repeats a name.

    Notes
    -----
    The arrays are copied and made read-only; use :func:`dataclasses.replace` for a
    modified copy.
    """

    mass: FloatArray
    damping: FloatArray
    stiffness: FloatArray
    influence: FloatArray = None  # type: ignore[assignment]
    devices: FloatArray = None  # type: ignore[assignment]
    dof_names: tuple[str, ...] = ()
    device_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        mass = _as_matrix(self.mass, "structure.mass", None)
        n = mass.shape[0]
        try:
            np.linalg.cholesky(mass)
        except np.linalg.LinAlgError:
            raise ConfigError(
                "structure.mass", "a matrix that is not positive definite", "positive masses"
            ) from None
        damping = _as_matrix(self.damping, "structure.damping", n)
        stiffness = _as_matrix(self.stiffness, "structure.stiffness", n)

        if self.influence is None:
            influence = np.ones(n)
        else:
            influence = np.array(self.influence, dtype=np.float64, copy=True)
            if influence.shape != (n,) or not np.all(np.isfinite(influence)):
                raise ConfigError(
                    "structure.influence",
                    f"array of shape {influence.shape}",
                    f"a finite vector of length {n}",
                )

        if self.devices is None:
            devices = np.zeros((n, 0))
        else:
            devices = np.array(self.devices, dtype=np.float64, copy=True)
            if devices.ndim == 1:
                devices = devices.reshape(-1, 1)
            if devices.ndim != 2 or devices.shape[0] != n or not np.all(np.isfinite(devices)):
                raise ConfigError(
                    "structure.devices",
                    f"array of shape {devices.shape}",
                    f"a finite ({n}, n_devices) connectivity matrix",
                )
        n_dev = devices.shape[1]

        dof_names = _names(self.dof_names, n, "structure.dof_names", "dof")
        device_names = _names(self.device_names, n_dev, "structure.device_names", "device")

        set_ = object.__setattr__
        set_(self, "mass", _frozen(mass))
        set_(self, "damping", _frozen(damping))
        set_(self, "stiffness", _frozen(stiffness))
        set_(self, "influence", _frozen(influence))
        set_(self, "devices", _frozen(devices))
        set_(self, "dof_names", dof_names)
        set_(self, "device_names", device_names)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom n."""
        return int(self.mass.shape[0])

    @property
    def n_devices(self) -> int:
        """Number of devices n_dev (columns of Γ)."""
        return int(self.devices.shape[1])

    @property
    def total_mass(self) -> float:
        """Mass participating in the ground motion ``ιᵀ M ι`` (kg)."""
        return float(self.influence @ self.mass @ self.influence)

    def dof_index(self, dof: int | str) -> int:
        """Index (0-based) of a degree of freedom given by index or by name.

        Parameters
        ----------
        dof
            A 0-based index (negative counts from the end, ``-1`` is the last) or a name
            from :attr:`dof_names`.

        Raises
        ------
        ConfigError
            When there is no such degree of freedom.
        """
        n = self.n_dof
        if isinstance(dof, str):
            if dof not in self.dof_names:
                raise ConfigError("dof", dof, f"one of {', '.join(self.dof_names)}")
            return self.dof_names.index(dof)
        if isinstance(dof, bool) or not isinstance(dof, int | np.integer) or not -n <= dof < n:
            raise ConfigError("dof", dof, f"a 0-based index in [{-n}, {n - 1}] or a dof name")
        return int(dof) % n

    def device_displacement(self, x: ArrayLike) -> FloatArray:
        """Device deformations ``d = Γᵀ x``.

        Parameters
        ----------
        x
            (B, n) displacements (m); velocities (m/s) give the deformation rates.

        Returns
        -------
        ndarray
            (B, n_dev) device deformations (m) or rates (m/s).
        """
        return np.asarray(x, dtype=np.float64) @ self.devices

    def device_load(self, f_dev: ArrayLike) -> FloatArray:
        """Nodal load of the device forces ``Γ f_dev`` (the term on the left-hand side).

        Parameters
        ----------
        f_dev
            (B, n_dev) device forces (N).

        Returns
        -------
        ndarray
            (B, n) nodal forces (N); the equation of motion carries them with a minus sign
            on the right-hand side.
        """
        return np.asarray(f_dev, dtype=np.float64) @ self.devices.T

    def absolute_acceleration(self, acceleration: ArrayLike, ground: ArrayLike) -> FloatArray:
        """Absolute acceleration ``ẍ + ι ẍ_g``.

        Parameters
        ----------
        acceleration
            (B, n) relative accelerations (m/s²).
        ground
            (B,) ground acceleration (m/s²).

        Returns
        -------
        ndarray
            (B, n) absolute accelerations (m/s²).
        """
        acc = np.asarray(acceleration, dtype=np.float64)
        return acc + np.asarray(ground, dtype=np.float64)[..., None] * self.influence

    def state_matrices(self) -> StateMatrices:
        """Continuous first-order form for the state ``z = [x, ẋ]`` (length 2n).

        ``ż = A z + B_ground ẍ_g + B_dev f_dev`` with ``A = [[0, I], [−M⁻¹K, −M⁻¹C]]``,
        ``B_ground = [0, −ι]`` and ``B_dev = [0, −M⁻¹Γ]``; this is the equation of motion of
        the class docstring (000 §3.2 Eq. (3.1), §3.4.1 Eq. (3.4)) solved for ``ẍ``.

        Returns
        -------
        StateMatrices
            ``(A, B_ground, B_dev)`` with shapes (2n, 2n), (2n,), (2n, n_dev); units 1/s and
            1/s² in ``A``, dimensionless ``B_ground`` (ẍ_g in m/s²), ``B_dev`` in 1/kg.
        """
        n = self.n_dof
        m_inv_k = np.linalg.solve(self.mass, self.stiffness)
        m_inv_c = np.linalg.solve(self.mass, self.damping)
        m_inv_g = np.linalg.solve(self.mass, self.devices)
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -m_inv_k
        a[n:, n:] = -m_inv_c
        b_ground = np.concatenate([np.zeros(n), -self.influence])
        b_dev = np.concatenate([np.zeros((n, self.n_devices)), -m_inv_g], axis=0)
        return StateMatrices(a, b_ground, b_dev)
