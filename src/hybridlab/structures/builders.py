"""Builders of common linear structures (all arguments in SI).

- :func:`sdof` — the single-degree-of-freedom target structure of 000 §5.5 (Table 5.5);
- :func:`shear_building` — a shear building from floor masses and story stiffnesses;
- :func:`shear_building_from_frequencies` — a shear building with equal floor masses whose
  natural frequencies and modal damping ratios are given (000 Tables 5.10 and 5.11);
- :func:`couple` — two structures joined by a device (the joint damper system, 000 §5.6).

Floors are numbered from 1 at the bottom; the degrees of freedom are the floor displacements
relative to the ground, in that order (0-based index ``i`` is floor ``i + 1``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError, require_positive
from hybridlab.structures.damping import modal_damping
from hybridlab.structures.linear import LinearStructure

FloatArray = NDArray[np.float64]


def _positive_vector(value: ArrayLike, key: str, what: str) -> FloatArray:
    try:
        vector = np.array(value, dtype=np.float64, copy=True).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(key, value, what) from None
    if vector.size == 0 or not np.all(np.isfinite(vector)) or np.any(vector <= 0.0):
        raise ConfigError(key, value, what)
    return vector


def shear_stiffness_matrix(stiffnesses: ArrayLike) -> FloatArray:
    """Stiffness matrix of a shear building from its story stiffnesses.

    Story ``s`` (spring ``k_s``) joins floor ``s − 1`` and floor ``s`` (floor 0 is the
    ground): ``K[i, i] = k_i + k_{i+1}`` (``k_{n+1} = 0``), ``K[i, i+1] = K[i+1, i] = −k_{i+1}``.

    Parameters
    ----------
    stiffnesses
        (n,) story stiffnesses ``k_1 … k_n`` from the bottom (N/m).

    Returns
    -------
    ndarray
        (n, n) tridiagonal stiffness matrix (N/m).
    """
    k = np.asarray(stiffnesses, dtype=np.float64).reshape(-1)
    n = k.size
    diag = k.copy()
    diag[:-1] += k[1:]
    matrix = np.diag(diag)
    idx = np.arange(n - 1)
    matrix[idx, idx + 1] = -k[1:]
    matrix[idx + 1, idx] = -k[1:]
    return matrix


def _story_devices(
    n: int, device_floors: Sequence[int] | None, device_names: Sequence[str] | None
) -> tuple[FloatArray, tuple[str, ...]]:
    """Connectivity of interstory devices: a device in story s deforms by x_s − x_{s−1}."""
    floors = [] if device_floors is None else list(device_floors)
    gamma = np.zeros((n, len(floors)))
    for j, floor in enumerate(floors):
        if (
            isinstance(floor, bool)
            or not isinstance(floor, int | np.integer)
            or not (1 <= floor <= n)
        ):
            raise ConfigError(
                "device_floors", floor, f"floor numbers from 1 (bottom) to {n} (top)"
            )
        gamma[floor - 1, j] = 1.0
        if floor > 1:
            gamma[floor - 2, j] = -1.0
    if device_names is None:
        names = (
            ("damper",)
            if len(floors) == 1
            else tuple(f"damper{j + 1}" for j in range(len(floors)))
        )
    else:
        names = tuple(device_names)
    return gamma, names


def sdof(
    mass: float,
    frequency: float,
    damping_ratio: float,
    device_names: Sequence[str] = ("damper",),
) -> LinearStructure:
    """Single-degree-of-freedom structure ``m ẍ + c ẋ + k x = −m ẍ_g − Σ f_dev`` (000 Eq. (3.4)).

    ``k = m (2π f)²`` and ``c = 2 ζ m (2π f)``; every device acts on the single degree of
    freedom (Γ = [1, …, 1]). 000 Table 5.5: ``sdof(248.53e3, 1.0, 0.02)``.

    Parameters
    ----------
    mass
        Mass m (kg), positive.
    frequency
        Undamped natural frequency f (Hz), positive.
    damping_ratio
        Damping ratio ζ (fraction of critical), ≥ 0.
    device_names
        Names of the devices acting on the mass (may be empty).

    Returns
    -------
    LinearStructure
        One degree of freedom named ``"x"``.
    """
    m = require_positive(mass, "mass", "a positive mass in kg")
    f = require_positive(frequency, "frequency", "a positive natural frequency in Hz")
    try:
        zeta = float(damping_ratio)
    except (TypeError, ValueError):
        raise ConfigError("damping_ratio", damping_ratio, "a damping ratio >= 0") from None
    if not math.isfinite(zeta) or zeta < 0.0:
        raise ConfigError("damping_ratio", damping_ratio, "a damping ratio >= 0")
    omega = 2.0 * math.pi * f
    names = tuple(device_names)
    return LinearStructure(
        mass=np.array([[m]]),
        damping=np.array([[2.0 * zeta * m * omega]]),
        stiffness=np.array([[m * omega**2]]),
        influence=np.ones(1),
        devices=np.ones((1, len(names))),
        dof_names=("x",),
        device_names=names,
    )


def shear_building(
    masses: ArrayLike,
    stiffnesses: ArrayLike,
    damping: ArrayLike | None = None,
    device_floors: Sequence[int] | None = None,
    device_names: Sequence[str] | None = None,
) -> LinearStructure:
    """Shear building with lumped floor masses and story springs (floor 1 at the bottom).

    ``M = diag(m_1 … m_n)``, ``K`` from :func:`shear_stiffness_matrix`, ``ι = 1``.

    Parameters
    ----------
    masses
        (n,) floor masses from the bottom (kg), or one mass for every floor.
    stiffnesses
        (n,) story stiffnesses ``k_1 … k_n`` from the bottom (N/m); story s joins floor
        s − 1 and floor s.
    damping
        (n, n) damping matrix (N·s/m); ``None`` for an undamped building. See
        :func:`~hybridlab.structures.damping.modal_damping` and
        :func:`~hybridlab.structures.damping.rayleigh_damping`.
    device_floors
        Story numbers (1 … n) holding an interstory device each: a device in story s deforms
        by ``x_s − x_{s−1}`` (``x_0 = 0``, the ground), so a device in story 1 is
        ``Γ = e_1``. Repeats are allowed.
    device_names
        Names of those devices; default ``"damper"`` for one, ``"damper1"``, … for several.

    Returns
    -------
    LinearStructure
        Degrees of freedom ``"floor1"`` … ``"floorn"``.
    """
    k = _positive_vector(stiffnesses, "stiffnesses", "positive story stiffnesses in N/m")
    n = k.size
    m = _positive_vector(masses, "masses", "positive floor masses in kg")
    if m.size == 1:
        m = np.full(n, m[0])
    if m.size != n:
        raise ConfigError("masses", masses, f"{n} floor masses, one per story stiffness")
    c = np.zeros((n, n)) if damping is None else np.asarray(damping, dtype=np.float64)
    gamma, names = _story_devices(n, device_floors, device_names)
    return LinearStructure(
        mass=np.diag(m),
        damping=c,
        stiffness=shear_stiffness_matrix(k),
        influence=np.ones(n),
        devices=gamma,
        dof_names=tuple(f"floor{i + 1}" for i in range(n)),
        device_names=names,
    )


# --- inverse eigenvalue problem -------------------------------------------------------------


def _chain_spectrum(q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Log-eigenvalues of the unit-mass chain with springs ``exp(q)`` and their Jacobian.

    ``∂λ_i/∂k_j = (φ_i[j] − φ_i[j−1])²`` for orthonormal φ_i (φ_i[−1] = 0), so
    ``∂ log λ_i / ∂ q_j = k_j (Δφ_i[j])² / λ_i``.
    """
    k = np.exp(q)
    eigenvalues, vectors = scipy.linalg.eigh(shear_stiffness_matrix(k))
    drift = np.diff(vectors, axis=0, prepend=0.0)
    jacobian = (drift**2).T * k[None, :] / eigenvalues[:, None]
    return np.log(eigenvalues), jacobian


def _newton(q: FloatArray, target: FloatArray, tol: float = 1e-13) -> FloatArray | None:
    """Newton iteration on ``log λ(q) = target``; ``None`` when it does not converge."""
    q = q.copy()
    for _ in range(40):
        log_lam, jac = _chain_spectrum(q)
        residual = log_lam - target
        if np.max(np.abs(residual)) < tol:
            return q
        try:
            step = np.linalg.solve(jac, -residual)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)) or np.max(np.abs(step)) > 1.0:
            return None
        q = q + step
    return None


def _continuation(target: FloatArray) -> FloatArray | None:
    """Follow the solution from a uniform chain to the target log-spectrum."""
    n = target.size
    q = np.zeros(n)
    log_lam, _ = _chain_spectrum(q)
    q += np.mean(target - log_lam)  # uniform chain with the same geometric-mean eigenvalue
    start, _ = _chain_spectrum(q)
    direction = target - start
    s, ds = 0.0, 0.25
    while s < 1.0:
        s_next = min(1.0, s + ds)
        _, jac = _chain_spectrum(q)
        try:
            tangent = np.linalg.solve(jac, direction)
        except np.linalg.LinAlgError:
            return None
        guess = q + (s_next - s) * tangent
        solved = _newton(guess, start + s_next * direction)
        if solved is None:
            ds *= 0.5
            if ds < 1e-7:
                return None
            continue
        q, s = solved, s_next
        ds = min(2.0 * ds, 0.5)
    return q


def _multistart(target: FloatArray) -> FloatArray | None:
    """Least-squares root search from scattered starts; the most uniform root or ``None``."""
    n = target.size
    rng = np.random.default_rng(12345)
    roots: list[FloatArray] = []

    def residual(q: FloatArray) -> FloatArray:
        return np.nan_to_num(_chain_spectrum(q)[0] - target, nan=1e3, posinf=1e3, neginf=-1e3)

    def jacobian(q: FloatArray) -> FloatArray:
        return np.nan_to_num(_chain_spectrum(q)[1], nan=0.0, posinf=0.0, neginf=0.0)

    with np.errstate(all="ignore"):
        for _ in range(60):
            q0 = target[0] + rng.uniform(-1.0, 5.0, n)
            fit = scipy.optimize.least_squares(residual, q0, jac=jacobian, method="lm", xtol=1e-15)
            if np.all(np.isfinite(fit.x)) and np.max(np.abs(fit.fun)) < 1e-9:
                polished = _newton(fit.x, target)
                if polished is not None:
                    roots.append(polished)
    if not roots:
        return None
    return min(roots, key=lambda r: float(np.ptp(r)))


def story_stiffnesses_from_frequencies(floor_mass: float, frequencies_hz: ArrayLike) -> FloatArray:
    """Story stiffnesses of an equal-mass shear building with given natural frequencies.

    Solves the inverse eigenvalue problem ``eig(K(k), m I) = (2π f_i)²`` for the tridiagonal
    (Jacobi) matrix of :func:`shear_stiffness_matrix`. The n frequencies give n equations for
    the n stiffnesses; in log-stiffness ``q`` the Jacobian is
    ``∂ log λ_i / ∂ q_j = k_j (φ_i[j] − φ_i[j−1])² / λ_i`` (mass-normalised modes). The system
    has in general several positive solutions; the one returned is reached by continuation
    (tangent predictor, Newton corrector) from the uniform building with the same geometric
    mean of ``ω²``, moving the log-spectrum along a straight line to the target. If that path
    folds, a multi-start least-squares search returns the most uniform root it finds.

    Parameters
    ----------
    floor_mass
        Mass of every floor m (kg).
    frequencies_hz
        (n,) natural frequencies, strictly increasing (Hz).

    Returns
    -------
    ndarray
        (n,) story stiffnesses ``k_1 … k_n`` from the bottom (N/m), all positive.

    Raises
    ------
    ConfigError
        When the frequencies are not positive and strictly increasing, or when no shear
        building with equal floor masses has them (an infeasible set, e.g. two floors with
        ``f₂/f₁ < 1 + √2``).
    """
    m = require_positive(floor_mass, "floor_mass", "a positive floor mass in kg")
    freqs = _positive_vector(
        frequencies_hz, "frequencies_hz", "positive natural frequencies in Hz"
    )
    if np.any(np.diff(freqs) <= 0.0):
        raise ConfigError(
            "frequencies_hz", tuple(freqs.tolist()), "strictly increasing natural frequencies"
        )
    target = np.log((2.0 * np.pi * freqs) ** 2)  # log of ω² = eigenvalues of K/m
    q = _continuation(target) if freqs.size > 1 else target.copy()
    if q is None:
        q = _multistart(target)
    if q is None:
        raise ConfigError(
            "frequencies_hz",
            tuple(freqs.tolist()),
            f"natural frequencies that a {freqs.size}-story shear building with equal floor "
            "masses can have; no positive story stiffnesses give this set (it is infeasible)",
        )
    return m * np.exp(q)


def shear_building_from_frequencies(
    total_mass: float,
    frequencies_hz: ArrayLike,
    damping_ratios: float | ArrayLike,
    device_floors: Sequence[int] | None = None,
    device_names: Sequence[str] | None = None,
) -> LinearStructure:
    """Equal-mass shear building with given natural frequencies and modal damping ratios.

    n floors of mass ``total_mass / n``; story stiffnesses from
    :func:`story_stiffnesses_from_frequencies`; damping matrix from
    :func:`~hybridlab.structures.damping.modal_damping` (002 §2.3 Eq. (1)). The frames of the
    joint damper system are 000 Table 5.10 (5 floors, 163.1 t, 1.75 … 18.68 Hz) and Table 5.11
    (3 floors, 61.17 t, 2.41, 7.23, 13.91 Hz).

    Parameters
    ----------
    total_mass
        Total mass (kg).
    frequencies_hz
        (n,) natural frequencies, strictly increasing (Hz).
    damping_ratios
        One ratio for all modes or (n,) ratios, mode by mode (fractions of critical).
    device_floors, device_names
        Interstory devices as in :func:`shear_building`.

    Returns
    -------
    LinearStructure
        Degrees of freedom ``"floor1"`` … ``"floorn"``.
    """
    freqs = _positive_vector(
        frequencies_hz, "frequencies_hz", "positive natural frequencies in Hz"
    )
    n = freqs.size
    floor_mass = require_positive(total_mass, "total_mass", "a positive total mass in kg") / n
    k = story_stiffnesses_from_frequencies(floor_mass, freqs)
    m = np.full(n, floor_mass)
    c = modal_damping(np.diag(m), shear_stiffness_matrix(k), damping_ratios)
    return shear_building(m, k, c, device_floors=device_floors, device_names=device_names)


def couple(
    a: LinearStructure,
    b: LinearStructure,
    dof_a: int | str,
    dof_b: int | str,
    name: str = "joint damper",
    prefixes: tuple[str, str] = ("a", "b"),
) -> LinearStructure:
    """Join two structures by a device between a degree of freedom of each (000 §5.6).

    The result has block-diagonal ``M``, ``C``, ``K`` (the dofs of ``a`` first), the influence
    vectors concatenated, the devices of ``a`` and ``b`` kept, and one new device whose
    deformation is ``x_a[dof_a] − x_b[dof_b]``: its Γ column is
    ``e_{dof_a} − e_{n_a + dof_b}`` (the joint damper between the 3rd floors of the 5- and
    3-story frames is ``couple(five, three, "floor3", "floor3")``).

    Parameters
    ----------
    a, b
        The two structures.
    dof_a, dof_b
        The joined degrees of freedom: 0-based indices (negative from the end) or names.
    name
        Name of the joining device.
    prefixes
        Prefixes of the dof and device names of ``a`` and ``b`` (``"a.floor3"``).

    Returns
    -------
    LinearStructure
        ``n_a + n_b`` degrees of freedom and ``n_dev,a + n_dev,b + 1`` devices (the new one
        last).
    """
    i = a.dof_index(dof_a)
    j = b.dof_index(dof_b)
    na, nb = a.n_dof, b.n_dof
    joint = np.zeros((na + nb, 1))
    joint[i, 0] = 1.0
    joint[na + j, 0] = -1.0
    devices = np.concatenate(
        [scipy.linalg.block_diag(a.devices, b.devices).reshape(na + nb, -1), joint], axis=1
    )
    pa, pb = prefixes
    return LinearStructure(
        mass=scipy.linalg.block_diag(a.mass, b.mass),
        damping=scipy.linalg.block_diag(a.damping, b.damping),
        stiffness=scipy.linalg.block_diag(a.stiffness, b.stiffness),
        influence=np.concatenate([a.influence, b.influence]),
        devices=devices,
        dof_names=tuple(f"{pa}.{d}" for d in a.dof_names)
        + tuple(f"{pb}.{d}" for d in b.dof_names),
        device_names=tuple(f"{pa}.{d}" for d in a.device_names)
        + tuple(f"{pb}.{d}" for d in b.device_names)
        + (name,),
    )
