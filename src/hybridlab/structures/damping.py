"""Damping matrices: Rayleigh (mass + stiffness proportional) and modal.

Both return classically damped matrices: ``Φᵀ C Φ`` is diagonal in the undamped modes.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError, require_positive
from hybridlab.structures.modal import eigen

FloatArray = NDArray[np.float64]


def _ratio(value: object, key: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(
            key, value, "a damping ratio such as 0.02 (fraction of critical)"
        ) from None
    if not math.isfinite(number) or number < 0.0:
        raise ConfigError(key, value, "a finite damping ratio >= 0 (fraction of critical)")
    return number


def rayleigh_coefficients(
    zeta: float | tuple[float, float], f1: float, f2: float
) -> tuple[float, float]:
    """Coefficients of ``C = α M + β K`` giving the damping ratios ζ₁, ζ₂ at f₁, f₂.

    The ratio of a mode at ``ω`` is ``ζ(ω) = α / (2ω) + β ω / 2``; the two conditions
    ``ζ(ω₁) = ζ₁``, ``ζ(ω₂) = ζ₂`` (ω = 2π f) give
    ``α = 2 ω₁ ω₂ (ζ₁ ω₂ − ζ₂ ω₁) / (ω₂² − ω₁²)``, ``β = 2 (ζ₂ ω₂ − ζ₁ ω₁) / (ω₂² − ω₁²)``.

    Parameters
    ----------
    zeta
        Damping ratio at both frequencies, or the pair (ζ₁, ζ₂) (fractions of critical).
    f1, f2
        The two frequencies (Hz), positive and different.

    Returns
    -------
    alpha, beta
        Mass coefficient α (1/s) and stiffness coefficient β (s).
    """
    if isinstance(zeta, tuple | list | np.ndarray):
        if len(zeta) != 2:
            raise ConfigError("zeta", zeta, "one damping ratio or a pair (zeta1, zeta2)")
        z1, z2 = _ratio(zeta[0], "zeta"), _ratio(zeta[1], "zeta")
    else:
        z1 = z2 = _ratio(zeta, "zeta")
    w1 = 2.0 * math.pi * require_positive(f1, "f1", "a positive frequency in Hz")
    w2 = 2.0 * math.pi * require_positive(f2, "f2", "a positive frequency in Hz")
    if math.isclose(w1, w2, rel_tol=1e-9):
        raise ConfigError("f2", f2, f"a frequency different from f1 = {f1} Hz")
    den = w2**2 - w1**2
    alpha = 2.0 * w1 * w2 * (z1 * w2 - z2 * w1) / den
    beta = 2.0 * (z2 * w2 - z1 * w1) / den
    return alpha, beta


def rayleigh_damping(
    mass: ArrayLike,
    stiffness: ArrayLike,
    zeta: float | tuple[float, float],
    f1: float,
    f2: float,
) -> FloatArray:
    """Rayleigh damping ``C = α M + β K`` through two frequencies.

    Parameters
    ----------
    mass
        (n, n) mass matrix M (kg).
    stiffness
        (n, n) stiffness matrix K (N/m).
    zeta
        Damping ratio at f₁ and f₂, or the pair (ζ₁, ζ₂) (fractions of critical).
    f1, f2
        Frequencies (Hz) at which the ratios hold, usually two natural frequencies.

    Returns
    -------
    ndarray
        (n, n) damping matrix (N·s/m); see :func:`rayleigh_coefficients` for α and β.
    """
    alpha, beta = rayleigh_coefficients(zeta, f1, f2)
    m = np.asarray(mass, dtype=np.float64)
    k = np.asarray(stiffness, dtype=np.float64)
    if m.shape != k.shape or m.ndim != 2:
        raise ConfigError("stiffness", f"shape {k.shape}", f"a matrix of the mass shape {m.shape}")
    return alpha * m + beta * k


def modal_damping(mass: ArrayLike, stiffness: ArrayLike, zetas: float | ArrayLike) -> FloatArray:
    """Modal damping matrix ``C = M U diag(2 ζ_i ω_i) U⁻¹`` (002 §2.3 Eq. (1)).

    ``U`` are the eigenvectors of ``M⁻¹K`` with ``ω_i²`` their eigenvalues. With the
    mass-normalised modes of :func:`~hybridlab.structures.modal.eigen` ``U⁻¹ = Uᵀ M``, so
    ``C = M U diag(2 ζ_i ω_i) Uᵀ M``, which is symmetric and has ``Uᵀ C U = diag(2 ζ_i ω_i)``.

    Parameters
    ----------
    mass
        (n, n) mass matrix M (kg).
    stiffness
        (n, n) stiffness matrix K (N/m).
    zetas
        One damping ratio for all modes, or (n,) ratios of the modes in ascending order of
        frequency (fractions of critical).

    Returns
    -------
    ndarray
        (n, n) damping matrix (N·s/m).
    """
    m = np.asarray(mass, dtype=np.float64)
    frequencies, modes = eigen(m, stiffness)
    n = frequencies.size
    ratios = np.asarray(zetas, dtype=np.float64)
    if ratios.ndim == 0:
        ratios = np.full(n, float(ratios))
    if ratios.shape != (n,) or not np.all(np.isfinite(ratios)) or np.any(ratios < 0.0):
        raise ConfigError("zetas", zetas, f"one damping ratio >= 0 or {n} of them (one per mode)")
    omega = 2.0 * np.pi * frequencies
    mu = m @ modes
    c = (mu * (2.0 * ratios * omega)) @ mu.T
    return 0.5 * (c + c.T)
