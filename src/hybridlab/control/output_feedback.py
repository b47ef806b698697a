"""Velocity output feedback of one actuator from two sensors (002 §4, Eq. 7–13).

The open-loop model ``M q̈ + D q̇ + K q = b f_g`` (002 Eq. (3), ``b = B_OL``) is closed by
the generated force ``f_g = F C q̇`` (Eq. (7), (10)) with the gain row ``F = [g₁ g₂]``
(Eq. (9), N·s/m) and the velocity output matrix ``C`` picking the two sensor DOFs (Eq. (8):
nodes 1 and 4). The closed loop (Eq. (11), whose print has ``K_OL q̇`` for ``K_OL q``) is

.. math::

    M \\ddot q + (D - b F C) \\dot q + K q = 0,

a damping matrix changed in four entries only (Eq. (12)–(13)). In first-order form
``ż = A z`` with ``z = [q, q̇]`` and ``A = [[0, I], [−M⁻¹K, −M⁻¹(D − bFC)]]``.

**One pair by pole placement.** With ``P(λ) = λ²M + λD + K`` and the rank-one change
``λ b F C``, ``det(P(λ) − λ b F C) = det P(λ) · (1 − λ F C P(λ)⁻¹ b)`` (the matrix
determinant lemma). A closed-loop pole at ``λ*`` needs ``λ* F h = 1`` with
``h = C P(λ*)⁻¹ b``: one complex equation, the two real gains — so one actuator and two
sensors place exactly one complex pair (002 §4), and every other pole must be checked.

**Integrating accelerometers.** 002 measures accelerations and integrates them in an
analog computer. A real integrator leaks: ``v̂̇ = a − ω_c v̂`` with a corner ``ω_c``; the
option adds these two states (``ω_c = 0`` is the ideal integrator, the same poles plus
two at the origin).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def velocity_output_matrix(n_dof: int, sensor_dofs: ArrayLike) -> FloatArray:
    """``C`` of 002 Eq. (8): row ``r`` picks the velocity of DOF ``sensor_dofs[r]``."""
    where = np.asarray(sensor_dofs, dtype=np.int64).ravel()
    if where.size == 0 or where.min() < 0 or where.max() >= n_dof:
        raise ConfigError("sensors", where.tolist(), f"DOF indices from 0 to {n_dof - 1}")
    c = np.zeros((where.size, n_dof))
    c[np.arange(where.size), where] = 1.0
    return c


def _check(
    mass: ArrayLike, damping: ArrayLike, stiffness: ArrayLike, b: ArrayLike, c: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The model as float arrays, shapes checked."""
    m = np.asarray(mass, dtype=np.float64)
    d = np.asarray(damping, dtype=np.float64)
    k = np.asarray(stiffness, dtype=np.float64)
    bb = np.asarray(b, dtype=np.float64).ravel()
    cc = np.atleast_2d(np.asarray(c, dtype=np.float64))
    n = m.shape[0]
    if d.shape != (n, n) or k.shape != (n, n) or bb.shape != (n,) or cc.shape[1] != n:
        raise ConfigError("model", f"M {m.shape}", "M, D, K (n, n), b (n,), C (s, n)")
    return m, d, k, bb, cc


def closed_loop_matrix(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    gains: ArrayLike,
) -> FloatArray:
    """First-order matrices ``A`` of the closed loop for one or many gain rows, stacked.

    Parameters
    ----------
    mass, damping, stiffness
        (n, n) open-loop ``M_OL``, ``D_OL``, ``K_OL`` (kg, N·s/m, N/m).
    b
        (n,) ``B_OL`` (dimensionless).
    c
        (s, n) velocity output matrix.
    gains
        (s,) or (G, s) gain rows ``F`` (N·s/m).

    Returns
    -------
    ndarray
        (2n, 2n) or (G, 2n, 2n) ``A`` (1/s, 1/s²).
    """
    m, d, k, bb, cc = _check(mass, damping, stiffness, b, c)
    g = np.asarray(gains, dtype=np.float64)
    single = g.ndim == 1
    g = np.atleast_2d(g)
    if g.shape[1] != cc.shape[0]:
        raise ConfigError("gains", g.shape, f"{cc.shape[0]} gains (one per sensor)")
    n = m.shape[0]
    m_inv_k = np.linalg.solve(m, k)
    m_inv_d = np.linalg.solve(m, d)
    m_inv_b = np.linalg.solve(m, bb)
    a = np.zeros((g.shape[0], 2 * n, 2 * n))
    a[:, :n, n:] = np.eye(n)
    a[:, n:, :n] = -m_inv_k
    a[:, n:, n:] = -m_inv_d + m_inv_b[None, :, None] * (g @ cc)[:, None, :]
    return a[0] if single else a


class StabilityMap(NamedTuple):
    """Closed-loop stability over a grid of the two gains.

    Attributes
    ----------
    g1, g2
        (n1,) and (n2,) gains (N·s/m).
    eigenvalues
        (n2, n1, 2n) closed-loop eigenvalues (1/s), sorted by real part, largest last.
    """

    g1: FloatArray
    g2: FloatArray
    eigenvalues: ComplexArray

    @property
    def max_real(self) -> FloatArray:
        """(n2, n1) largest real part of the eigenvalues (1/s)."""
        return self.eigenvalues[..., -1].real

    @property
    def stable(self) -> NDArray[np.bool_]:
        """(n2, n1) every eigenvalue strictly in the left half plane."""
        return self.max_real < 0.0


def stability_map(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    g1: ArrayLike,
    g2: ArrayLike,
    corner_hz: float | None = None,
) -> StabilityMap:
    """Closed-loop eigenvalues at every ``(g₁, g₂)`` as one batched eigenvalue computation.

    The ``n1·n2`` matrices of :func:`closed_loop_matrix` (or, with ``corner_hz``, of
    :func:`integrating_accelerometers`) are stacked and solved by one call of
    :func:`numpy.linalg.eigvals` (002 §4, Table 6).

    Parameters
    ----------
    mass, damping, stiffness, b, c
        As in :func:`closed_loop_matrix`, with two sensors.
    g1, g2
        (n1,) and (n2,) gains of the two sensors (N·s/m).
    corner_hz
        Integrator corner of integrated accelerometers (Hz); ``None``: velocity sensors.
    """
    x = np.asarray(g1, dtype=np.float64).ravel()
    y = np.asarray(g2, dtype=np.float64).ravel()
    grid = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    if corner_hz is None:
        a = closed_loop_matrix(mass, damping, stiffness, b, c, grid)
    else:
        a = integrating_accelerometers(mass, damping, stiffness, b, c, grid, corner_hz)
    # eigvals gives a real array when every eigenvalue is real: always complex here
    values = np.linalg.eigvals(a).astype(np.complex128, copy=False)
    order = np.argsort(values.real, axis=-1, kind="stable")
    values = np.take_along_axis(values, order, axis=-1)
    return StabilityMap(x, y, values.reshape(y.size, x.size, -1))


class PolePlacement(NamedTuple):
    """Gains that place one closed-loop pair, and what they do to the rest.

    Attributes
    ----------
    gains
        (2,) ``[g₁, g₂]`` (N·s/m).
    eigenvalues
        (2n,) all closed-loop eigenvalues (1/s).
    stable
        Every eigenvalue strictly in the left half plane.
    """

    gains: FloatArray
    eigenvalues: ComplexArray
    stable: bool


def place_pair(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    pole: complex,
) -> PolePlacement:
    """The two gains that put a closed-loop pole pair at ``pole`` and its conjugate.

    Solves ``λ* F h = 1``, ``h = C P(λ*)⁻¹ b`` (module docstring), split into real and
    imaginary parts; then checks all other poles.

    Raises
    ------
    ConfigError
        When the pole is real (one real equation cannot fix two gains uniquely) or the
        sensors cannot move it (``h`` degenerate).
    """
    m, d, k, bb, cc = _check(mass, damping, stiffness, b, c)
    if cc.shape[0] != 2:
        raise ConfigError("sensors", cc.shape[0], "two sensors (two gains)")
    lam = complex(pole)
    if lam.imag == 0.0:
        raise ConfigError("pole", pole, "a complex pole (a pair with its conjugate)")
    p = lam**2 * m + lam * d + k
    h = cc @ np.linalg.solve(p.astype(np.complex128), bb.astype(np.complex128))
    row = lam * h
    system = np.array([row.real, row.imag])
    if abs(np.linalg.det(system)) < 1e-12 * np.linalg.norm(system) ** 2:
        raise ConfigError("pole", pole, "a pole the two sensors can move")
    gains = np.linalg.solve(system, np.array([1.0, 0.0]))
    values = np.linalg.eigvals(closed_loop_matrix(m, d, k, bb, cc, gains)).astype(np.complex128)
    return PolePlacement(gains, values, bool(np.all(values.real < 0.0)))


def integrating_accelerometers(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    gains: ArrayLike,
    corner_hz: float,
) -> FloatArray:
    """First-order matrices of the loop fed by leaky-integrated accelerations.

    State ``[q, q̇, v̂]`` (v̂ the integrated accelerometer signals): ``q̈ = M⁻¹(−K q − D q̇
    + b F v̂)``, ``v̂̇ = C q̈ − ω_c v̂`` with ``ω_c = 2π f_c``.

    Parameters
    ----------
    mass, damping, stiffness, b, c, gains
        As in :func:`closed_loop_matrix` (one gain row, or a stack of them).
    corner_hz
        f_c of the integrator's leak (Hz), ≥ 0.

    Returns
    -------
    ndarray
        (2n + s, 2n + s) or (G, 2n + s, 2n + s) matrices (1/s, 1/s²).
    """
    m, d, k, bb, cc = _check(mass, damping, stiffness, b, c)
    g = np.asarray(gains, dtype=np.float64)
    single = g.ndim == 1
    g = np.atleast_2d(g)
    if g.shape[1] != cc.shape[0]:
        raise ConfigError("gains", g.shape, f"{cc.shape[0]} gains (one per sensor)")
    if not (math.isfinite(corner_hz) and corner_hz >= 0.0):
        raise ConfigError("corner", corner_hz, "a corner frequency >= 0 Hz")
    n, s = m.shape[0], cc.shape[0]
    size = 2 * n + s
    acc = np.zeros((n, size))  # q̈ as a function of the state, without the feedback
    acc[:, :n] = -np.linalg.solve(m, k)
    acc[:, n : 2 * n] = -np.linalg.solve(m, d)
    a0 = np.zeros((size, size))
    a0[:n, n : 2 * n] = np.eye(n)
    a0[n : 2 * n] = acc
    a0[2 * n :] = cc @ acc
    a0[2 * n :, 2 * n :] -= 2.0 * math.pi * corner_hz * np.eye(s)
    m_inv_b = np.linalg.solve(m, bb)
    push = np.concatenate([np.zeros(n), m_inv_b, cc @ m_inv_b])  # where f_g = F v̂ acts
    a = np.broadcast_to(a0, (g.shape[0], size, size)).copy()
    a[:, :, 2 * n :] += push[None, :, None] * g[:, None, :]
    return a[0] if single else a


def free_response(a: ArrayLike, z0: ArrayLike, dt: float, steps: int) -> FloatArray:
    """Free response ``z_{k+1} = e^{A dt} z_k`` of one or a stack of systems.

    Parameters
    ----------
    a
        (m, m) or (G, m, m) first-order matrices (1/s).
    z0
        (m,) or (G, m) initial states.
    dt
        Step (s).
    steps
        Number of steps.

    Returns
    -------
    ndarray
        (steps + 1, m) or (steps + 1, G, m) states.
    """
    aa = np.asarray(a, dtype=np.float64)
    phi = scipy.linalg.expm(aa * dt)
    z = np.array(np.broadcast_to(z0, aa.shape[:-1]), dtype=np.float64)
    out = np.empty((steps + 1, *z.shape))
    out[0] = z
    for i in range(steps):
        z = np.einsum("...ij,...j->...i", phi, z)
        out[i + 1] = z
    return out


def growth_rate(a: ArrayLike, z0: ArrayLike, dt: float, duration: float) -> FloatArray:
    """Growth rate of the free response over the second half of ``duration`` (1/s).

    The state is stepped with ``e^{A dt}`` and renormalised every step (so that neither
    a fast growth nor a fast decay leaves the floating-point range); the rate is the
    mean of ``d ln‖z‖/dt`` over ``[T/2, T]`` — for a long enough ``T`` the largest real
    part of the eigenvalues the initial state excites.

    Parameters
    ----------
    a
        (m, m) or (G, m, m) first-order matrices (1/s).
    z0
        (m,) or (G, m) initial states (not zero).
    dt, duration
        Step and length of the simulation (s).

    Returns
    -------
    ndarray
        () or (G,) rates (1/s).
    """
    aa = np.asarray(a, dtype=np.float64)
    phi = scipy.linalg.expm(aa * dt)
    z = np.array(np.broadcast_to(z0, aa.shape[:-1]), dtype=np.float64)
    steps = max(2, round(duration / dt))
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    log_growth = np.zeros(z.shape[:-1])
    for i in range(steps):
        z = np.einsum("...ij,...j->...i", phi, z)
        norm = np.linalg.norm(z, axis=-1)
        if i >= steps // 2:
            log_growth += np.log(norm)
        z /= norm[..., None]
    return log_growth / ((steps - steps // 2) * dt)
