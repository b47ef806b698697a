"""Numerical stability of a structure integrator at the run's time step.

:func:`check_time_step` refuses a ``run.dt`` at which the integrator's one-step map grows,
naming the largest stable step: each scheme states its own
(:meth:`~hybridlab.integrators.base.StructureIntegrator.stable_step`). :func:`highest_frequency`
and :func:`spectral_radius` are what it reads the structure and the map with. Units are SI
(s, rad/s).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError
from hybridlab.integrators.base import StructureIntegrator
from hybridlab.integrators.newmark import Newmark
from hybridlab.integrators.rk4 import RK4, rk4_stable_step
from hybridlab.structures.linear import LinearStructure

STABILITY_TOLERANCE = 1e-9
"""A one-step map is unstable when its spectral radius exceeds ``1 + STABILITY_TOLERANCE``."""

# Eigenvalues of the one-step map within this distance of 1 belong to rigid-body or very slow
# modes (|λ h| ≲ 1e-6). Such modes are defective (a Jordan block at 1), so their computed
# moduli are blurred by rounding to ~1e-8; no scheme becomes unstable there.
_SLOW_MODE_DISTANCE = 1e-6
_ROUND_DOWN_DIGITS = 4


def round_down(value: float, digits: int = _ROUND_DOWN_DIGITS) -> float:
    """``value`` rounded *down* to ``digits`` significant digits (a safe upper bound on dt)."""
    if not (math.isfinite(value) and value > 0.0):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.floor(value / scale * (1.0 + 1e-12)) * scale


def _fmt_above_one(rho: float) -> str:
    """``rho`` with enough digits that the text shows it exceeds 1."""
    for digits in range(6, 17):
        text = f"{rho:.{digits}g}"
        if float(text) > 1.0:
            return text
    return repr(rho)


def _highest_mode(structure: LinearStructure) -> tuple[float, float]:
    """``(ω_max, ζ)`` of the highest undamped mode: ``ζ = φᵀ C φ / (2 ω)`` with ``φᵀ M φ = 1``."""
    w2, modes = scipy.linalg.eigh(structure.stiffness, structure.mass)
    top = int(np.argmax(w2))
    omega = math.sqrt(max(float(w2[top]), 0.0))
    if omega == 0.0:
        return 0.0, 0.0
    phi = modes[:, top]
    zeta = float(phi @ structure.damping @ phi) / (2.0 * omega)
    return omega, max(zeta, 0.0)


def highest_frequency(structure: LinearStructure) -> float:
    """Highest undamped natural circular frequency of a structure.

    ``ω_max = √(max λ)`` over the generalised eigenvalues ``λ = ω²`` of ``K φ = ω² M φ``
    (:func:`scipy.linalg.eigh`); a negative eigenvalue (an unstable structure) counts as 0.

    Parameters
    ----------
    structure
        The linear structure (M in kg, K in N/m).

    Returns
    -------
    float
        ``ω_max`` (rad/s); ``ω_max / 2π`` is the highest natural frequency in Hz.
    """
    if not isinstance(structure, LinearStructure):
        raise ConfigError("structure", type(structure).__name__, "a LinearStructure")
    w2 = scipy.linalg.eigh(structure.stiffness, structure.mass, eigvals_only=True)
    return math.sqrt(max(float(np.max(w2)), 0.0))


def spectral_radius(phi: ArrayLike) -> float:
    """Spectral radius ``ρ(Φ) = max_i |μ_i|`` of a one-step map (dimensionless).

    A fixed-step scheme ``z_{k+1} = Φ z_k + …`` is stable when ``ρ(Φ) ≤ 1``; the check uses
    ``ρ > 1 + 1e-9`` (:data:`STABILITY_TOLERANCE`) as unstable. Eigenvalues by
    :func:`numpy.linalg.eigvals`.

    Parameters
    ----------
    phi
        (m, m) transition matrix, e.g. ``integrator.maps.phi``.

    Returns
    -------
    float
        ``max |eig(Φ)|``; 0.0 for an empty matrix.
    """
    matrix = np.asarray(phi, dtype=np.float64)
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise ConfigError("phi", f"array of shape {matrix.shape}", "a square matrix")
    if matrix.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


def _unexplained_radius(integrator: StructureIntegrator) -> float:
    """Largest ``|μ|`` of ``Φ`` that is growth of the scheme, not of the structure; 0 if none.

    Exempt are eigenvalues within 1e-6 of 1 (rigid-body and very slow modes, whose defective
    eigenvalues rounding blurs) and, for a structure that grows by itself
    (``g = h max Re λ(A) > 1e-6``), moduli up to its own per-step growth ``e^g`` (plus 1 % of
    ``e^g − 1`` for the scheme's error in reproducing it).
    """
    mu = np.linalg.eigvals(integrator.maps.phi)
    modulus = np.abs(mu)
    lam = np.linalg.eigvals(integrator.structure.state_matrices().A)
    growth = max(float(np.max(lam.real)), 0.0) * integrator.dt
    own = math.exp(growth) if growth > _SLOW_MODE_DISTANCE else 1.0
    allowed = own * (1.0 + STABILITY_TOLERANCE) + 0.01 * (own - 1.0)
    flagged = (modulus > allowed) & (np.abs(mu - 1.0) > _SLOW_MODE_DISTANCE)
    return float(np.max(modulus[flagged])) if np.any(flagged) else 0.0


def check_time_step(integrator: StructureIntegrator) -> None:
    """Refuse a time step at which the structure integrator is numerically unstable.

    The integrator's one-step map ``z⁺ = Φ z + …`` (``integrator.maps.phi``) amplifies some
    mode at every step when ``ρ(Φ) > 1 + 1e-9`` (:func:`spectral_radius`). Not counted as
    the scheme's instability: eigenvalues within 1e-6 of 1 (rigid-body or very slow modes)
    and, for a structure that grows by itself (``max Re λ(A) > 0``, e.g. a negative-stiffness
    substructure), growth up to the structure's own ``e^{h max Re λ}`` per step — a smaller
    step does not cure that. The limit in the message is exact for RK4 (from the
    eigenvalues of ``A``, :func:`~hybridlab.integrators.rk4.rk4_stable_step`) and the
    integrator's own :meth:`~StructureIntegrator.stable_step` for the highest mode
    ``(ω_max, ζ)`` otherwise, rounded down to 4 digits.

    Parameters
    ----------
    integrator
        A built :class:`~hybridlab.integrators.StructureIntegrator` (its ``dt`` in s).

    Raises
    ------
    ConfigError
        On ``run.dt`` when the map is unstable, e.g. ``run.dt: got 0.46, expected a time step
        below 0.4501 s for the rk4 integrator (the structure's highest mode is 1 Hz; its
        one-step map has spectral radius 1.00241 > 1)``.
    """
    if not isinstance(integrator, StructureIntegrator):
        raise ConfigError("integrator", type(integrator).__name__, "a StructureIntegrator")
    rho = spectral_radius(integrator.maps.phi)
    if rho <= 1.0 + STABILITY_TOLERANCE:
        return
    rho = _unexplained_radius(integrator)
    if rho == 0.0:
        return
    dt = integrator.dt
    structure = integrator.structure
    omega, zeta = _highest_mode(structure)
    f_max = omega / (2.0 * math.pi)
    label = integrator.label
    if isinstance(integrator, RK4):
        limit = rk4_stable_step(np.linalg.eigvals(structure.state_matrices().A))
    else:
        limit = integrator.stable_step(omega, zeta)
    where = (
        f"the structure's highest mode is {f_max:.4g} Hz; its one-step map has spectral "
        f"radius {_fmt_above_one(rho)} > 1"
    )
    if 0.0 < limit < dt:
        expected = (
            f"a time step below {round_down(limit):g} s for the {label} integrator ({where})"
        )
    elif isinstance(integrator, Newmark) and integrator.gamma < 0.5:
        expected = (
            f"a stable integrator: {label} with γ < 1/2 amplifies at every time step ({where}); "
            "use γ >= 1/2"
        )
    else:
        expected = f"a time step at which the {label} integrator is stable ({where} at this dt)"
    raise ConfigError("run.dt", dt, expected)
