"""Tuning and placement of a vibration absorber (the proof-mass actuator as a passive
device, 002 §3.2).

Throughout, the absorber's damping ratio is ``ζ = c_a / (2 m_a ω_a)``, relative to its own
natural frequency ``ω_a``, and its frequency ratio is ``f = ω_a / ω_i`` to the mode it
is tuned to; ``μ`` is the absorber-to-(modal) mass ratio.

- Equal tuning, 002 Eq. (4a): ``ω_a = ω_i``.
- Den Hartog (harmonic force on the primary mass), 002 Eq. (4b):
  ``f = 1/(1 + μ)``, ``ζ² = 3μ / (8(1 + μ))``; the two fixed points of the response
  curve are then equally high, ``|x/x_st| = √(1 + 2/μ)``.
- Warburton's optimal values (Warburton 1982, undamped primary system):
  harmonic base acceleration ``f = √(1 − μ/2)/(1 + μ)``, ``ζ² = 3μ/(8(1 + μ)(1 − μ/2))``;
  random (white) force ``f = √(1 + μ/2)/(1 + μ)``,
  ``ζ² = μ(1 + 3μ/4)/(4(1 + μ)(1 + μ/2))``; random base acceleration
  ``f = √(1 − μ/2)/(1 + μ)``, ``ζ² = μ(1 − μ/4)/(4(1 + μ)(1 − μ/2))``. The random cases
  minimise the mean square of the primary displacement (the H₂ norm).
- The MDOF criterion of 002 Eq. (5) for an absorber of mass ``m_a`` whose housing of
  mass ``m_t`` is fixed at DOF ``j`` of mode ``i`` with mass-normalised amplitude
  ``φ_ij``: ``μ_t = m_t φ_ij²``, ``μ_a = m_a φ_ij²``,
  ``ω_a² = ω_i² (1 + μ_t)/(1 + μ_t + μ_a)²`` and
  ``c_a² = (3/2) m_a² ω_i² μ_a (1 + μ_t)/(1 + μ_t + μ_a)³``. This is Den Hartog's tuning
  of the mode with the housing added (modal mass ``1/φ² + m_t``, mass ratio
  ``μ_a/(1 + μ_t)``); 002 prints Eq. (5b) without the factor 3/2, which would give
  ``√(2/3)`` of Den Hartog's damping.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError, require_positive
from hybridlab.plants.proof_mass import ProofMassActuator
from hybridlab.structures.frequency_response import inertance
from hybridlab.structures.linear import LinearStructure

FloatArray = NDArray[np.float64]

Excitation = Literal["harmonic_base", "random_force", "random_base"]


class AbsorberTuning(NamedTuple):
    """Optimal absorber parameters as ratios.

    Attributes
    ----------
    frequency_ratio
        ``f = ω_a/ω_i`` (dimensionless).
    damping_ratio
        ``ζ = c_a/(2 m_a ω_a)`` (fraction of critical).
    """

    frequency_ratio: float
    damping_ratio: float


def _mass_ratio(mu: float) -> float:
    return require_positive(mu, "mass_ratio", "a positive absorber mass ratio")


def equal_tuning() -> AbsorberTuning:
    """``ω_a = ω_i`` (002 Eq. (4a)), undamped."""
    return AbsorberTuning(1.0, 0.0)


def den_hartog(mu: float) -> AbsorberTuning:
    """Den Hartog's optimum for a harmonic force (002 Eq. (4b)): ``f = 1/(1+μ)``,
    ``ζ = √(3μ/(8(1+μ)))``."""
    mu = _mass_ratio(mu)
    return AbsorberTuning(1.0 / (1.0 + mu), math.sqrt(3.0 * mu / (8.0 * (1.0 + mu))))


def den_hartog_fixed_points(mu: float) -> tuple[FloatArray, float]:
    """Frequency ratios ``g = ω/ω_i`` of the two fixed points at Den Hartog's tuning and
    their common amplification ``√(1 + 2/μ)``: ``g² = (1 ∓ √(μ/(2+μ)))/(1+μ)``."""
    mu = _mass_ratio(mu)
    root = math.sqrt(mu / (2.0 + mu))
    g = np.sqrt(np.array([1.0 - root, 1.0 + root]) / (1.0 + mu))
    return g, math.sqrt(1.0 + 2.0 / mu)


def warburton(mu: float, excitation: Excitation) -> AbsorberTuning:
    """Warburton's optimal tuning for an undamped primary system (module docstring).

    Parameters
    ----------
    mu
        Absorber-to-primary mass ratio.
    excitation
        ``"harmonic_base"``, ``"random_force"`` or ``"random_base"``.
    """
    mu = _mass_ratio(mu)
    if excitation == "harmonic_base":
        return AbsorberTuning(
            math.sqrt(1.0 - mu / 2.0) / (1.0 + mu),
            math.sqrt(3.0 * mu / (8.0 * (1.0 + mu) * (1.0 - mu / 2.0))),
        )
    if excitation == "random_force":
        return AbsorberTuning(
            math.sqrt(1.0 + mu / 2.0) / (1.0 + mu),
            math.sqrt(mu * (1.0 + 0.75 * mu) / (4.0 * (1.0 + mu) * (1.0 + mu / 2.0))),
        )
    if excitation == "random_base":
        return AbsorberTuning(
            math.sqrt(1.0 - mu / 2.0) / (1.0 + mu),
            math.sqrt(mu * (1.0 - 0.25 * mu) / (4.0 * (1.0 + mu) * (1.0 - mu / 2.0))),
        )
    raise ConfigError("excitation", excitation, "'harmonic_base', 'random_force' or 'random_base'")


class MDOFTuning(NamedTuple):
    """Absorber frequency and damping of 002 Eq. (5).

    Attributes
    ----------
    frequency
        ``ω_a/2π`` (Hz).
    damping
        ``c_a`` (N·s/m).
    mu_housing, mu_absorber
        ``μ_t = m_t φ_ij²`` and ``μ_a = m_a φ_ij²`` (Eq. (5c)).
    """

    frequency: float
    damping: float
    mu_housing: float
    mu_absorber: float


def mdof_tuning(
    mode_frequency: float, amplitude: float, absorber_mass: float, housing_mass: float
) -> MDOFTuning:
    """The MDOF criterion of 002 Eq. (5), with the factor 3/2 in Eq. (5b) (module docstring).

    Parameters
    ----------
    mode_frequency
        ``f_i = ω_i/2π`` of the structure without the absorber (Hz).
    amplitude
        ``φ_ij``, the mass-normalised mode's entry at the absorber's DOF (kg^-1/2).
    absorber_mass
        ``m_a`` (kg), the moving (proof) mass.
    housing_mass
        ``m_t`` (kg), the parasitic mass fixed to the structure.
    """
    omega = 2.0 * math.pi * require_positive(mode_frequency, "mode_frequency", "Hz > 0")
    m_a = require_positive(absorber_mass, "absorber_mass", "a positive mass (kg)")
    if not (math.isfinite(housing_mass) and housing_mass >= 0.0):
        raise ConfigError("housing_mass", housing_mass, "a mass >= 0 (kg)")
    phi2 = float(amplitude) ** 2
    if not phi2 > 0.0:
        raise ConfigError("amplitude", amplitude, "a mode with motion at the absorber's DOF")
    mu_t, mu_a = housing_mass * phi2, m_a * phi2
    omega_a2 = omega**2 * (1.0 + mu_t) / (1.0 + mu_t + mu_a) ** 2
    c2 = 1.5 * m_a**2 * omega**2 * mu_a * (1.0 + mu_t) / (1.0 + mu_t + mu_a) ** 3
    return MDOFTuning(math.sqrt(omega_a2) / (2.0 * math.pi), math.sqrt(c2), mu_t, mu_a)


def placement_by_modal_amplitude(modes: ArrayLike, candidates: ArrayLike, mode: int) -> FloatArray:
    """``|φ_ij|`` of mode ``mode`` (0-based column) at each candidate DOF ``j``.

    The larger the amplitude, the larger ``μ_a`` of Eq. (5c) and the more the absorber
    can do for that mode (002 §3.1, placement by the eigenvalues of the modified model).
    """
    phi = np.asarray(modes, dtype=np.float64)
    where = np.asarray(candidates, dtype=np.int64)
    return np.abs(phi[where, mode])


def placement_by_frf(
    structure: LinearStructure,
    actuator: ProofMassActuator,
    candidates: ArrayLike,
    force_dof: int,
    response_dof: int,
    frequencies_hz: ArrayLike,
) -> FloatArray:
    """Peak inertance from ``force_dof`` to ``response_dof`` with the actuator at each
    candidate DOF in turn (002 §3.1: placement by the FRFs of the modified system).

    Parameters
    ----------
    structure
        The structure without the actuator.
    actuator
        The (passive) actuator.
    candidates
        DOF indices where the housing may be fixed.
    force_dof, response_dof
        DOF indices of the hammer and of the response (e.g. node 1 of 002).
    frequencies_hz
        The band searched (Hz).

    Returns
    -------
    ndarray
        (J,) largest ``|A(ω)|`` in the band (m/s² per N), one per candidate.
    """
    peaks = []
    for j in np.asarray(candidates, dtype=np.int64):
        model = actuator.coupled(structure, int(j))
        force = np.zeros(model.n_dof)
        force[force_dof] = 1.0
        a = inertance(model.mass, model.damping, model.stiffness, force, frequencies_hz)
        peaks.append(np.max(np.abs(a[:, response_dof])))
    return np.array(peaks)
