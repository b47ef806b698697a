"""Undamped modes of a linear structure.

The generalised symmetric eigenproblem ``K φ = ω² M φ`` is solved with
:func:`scipy.linalg.eigh`; the mode shapes are mass-normalised (``Φᵀ M Φ = I``,
``Φᵀ K Φ = diag(ω²)``).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError
from hybridlab.structures.linear import LinearStructure

FloatArray = NDArray[np.float64]

_NEGATIVE_RTOL = 1e-10


def _mass_stiffness(
    structure_or_mass: LinearStructure | ArrayLike, stiffness: ArrayLike | None
) -> tuple[FloatArray, FloatArray]:
    if isinstance(structure_or_mass, LinearStructure):
        if stiffness is not None:
            raise ConfigError(
                "stiffness", "a matrix", "no stiffness argument when a structure is given"
            )
        return structure_or_mass.mass, structure_or_mass.stiffness
    if stiffness is None:
        raise ConfigError("stiffness", None, "a stiffness matrix K (N/m) next to the mass matrix")
    # Validate through the structure class (shapes, symmetry, positive mass).
    s = LinearStructure(
        mass=np.asarray(structure_or_mass, dtype=np.float64),
        damping=np.zeros(np.shape(structure_or_mass)),
        stiffness=np.asarray(stiffness, dtype=np.float64),
    )
    return s.mass, s.stiffness


def eigen(
    structure_or_mass: LinearStructure | ArrayLike, stiffness: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Natural frequencies and mass-normalised mode shapes, ``K φ_i = ω_i² M φ_i``.

    Parameters
    ----------
    structure_or_mass
        A :class:`LinearStructure`, or the (n, n) mass matrix M (kg).
    stiffness
        The (n, n) stiffness matrix K (N/m) when a mass matrix is given.

    Returns
    -------
    frequencies_hz
        (n,) natural frequencies ``f_i = ω_i / 2π`` (Hz), ascending.
    modes
        (n, n) mode shapes as columns, ``Φᵀ M Φ = I`` (units kg^-1/2); the sign of each
        column is fixed so that its entry of largest magnitude is positive.

    Raises
    ------
    ConfigError
        When K has a clearly negative eigenvalue (an unstable structure) or the matrices are
        not valid (see :class:`LinearStructure`).
    """
    mass, k = _mass_stiffness(structure_or_mass, stiffness)
    eigenvalues, modes = scipy.linalg.eigh(k, mass)
    scale = max(float(np.max(np.abs(eigenvalues))), np.finfo(float).tiny)
    if eigenvalues[0] < -_NEGATIVE_RTOL * scale:
        raise ConfigError(
            "structure.stiffness",
            f"a matrix with eigenvalue ω² = {eigenvalues[0]:.6g} 1/s²",
            "a positive semi-definite stiffness matrix",
        )
    omega = np.sqrt(np.clip(eigenvalues, 0.0, None))
    largest = np.argmax(np.abs(modes), axis=0)
    signs = np.sign(modes[largest, np.arange(modes.shape[1])])
    modes = modes * np.where(signs == 0.0, 1.0, signs)
    return omega / (2.0 * np.pi), modes


def damping_ratios(structure: LinearStructure) -> FloatArray:
    """Modal damping ratios ``ζ_i = φ_iᵀ C φ_i / (2 ω_i)`` of the undamped modes.

    Exact for classically damped structures (``Φᵀ C Φ`` diagonal, e.g. the modal damping of
    002 §2.3 Eq. (1)); otherwise the diagonal approximation.

    Parameters
    ----------
    structure
        The structure (SI).

    Returns
    -------
    ndarray
        (n,) damping ratios (fraction of critical), in the order of :func:`eigen`;
        ``inf`` for a rigid-body mode with damping, ``nan`` for one without.
    """
    frequencies, modes = eigen(structure)
    omega = 2.0 * np.pi * frequencies
    modal_c = np.einsum("ji,jk,ki->i", modes, structure.damping, modes)
    with np.errstate(divide="ignore", invalid="ignore"):
        return modal_c / (2.0 * omega)
