"""Frequency responses of second-order models: receptance and inertance.

For ``M q̈ + D q̇ + K q = b f`` the receptance is ``H(ω) = (K − ω² M + iω D)⁻¹ b`` (m/N)
and the inertance ``A(ω) = −ω² H(ω)`` (m/s² per N), the "point and transfer inertance"
of 002 §3.1 Figs. 3–4. ``D`` may be non-symmetric (a closed feedback loop).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

ComplexArray = NDArray[np.complex128]


def receptance(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    force: ArrayLike,
    frequencies_hz: ArrayLike,
) -> ComplexArray:
    """Receptance ``(K − ω²M + iωD)⁻¹ b`` at each frequency, one batched solve.

    Parameters
    ----------
    mass, damping, stiffness
        (n, n) matrices (kg, N·s/m, N/m).
    force
        (n,) input vector b of the force (dimensionless: which DOFs it pushes).
    frequencies_hz
        (F,) frequencies (Hz).

    Returns
    -------
    ndarray
        (F, n) complex displacement per force (m/N).
    """
    m = np.asarray(mass, dtype=np.float64)
    c = np.asarray(damping, dtype=np.float64)
    k = np.asarray(stiffness, dtype=np.float64)
    b = np.asarray(force, dtype=np.float64)
    if b.shape != (m.shape[0],):
        raise ConfigError("force", f"shape {b.shape}", f"a vector of length {m.shape[0]}")
    omega = 2.0 * np.pi * np.asarray(frequencies_hz, dtype=np.float64).ravel()
    dynamic = k[None] - omega[:, None, None] ** 2 * m[None] + 1j * omega[:, None, None] * c[None]
    rhs = np.broadcast_to(b.astype(np.complex128), (omega.size, b.size))[..., None]
    return np.linalg.solve(dynamic, rhs)[..., 0].astype(np.complex128, copy=False)


def inertance(
    mass: ArrayLike,
    damping: ArrayLike,
    stiffness: ArrayLike,
    force: ArrayLike,
    frequencies_hz: ArrayLike,
) -> ComplexArray:
    """Inertance ``−ω² (K − ω²M + iωD)⁻¹ b`` (m/s² per N); parameters of :func:`receptance`."""
    omega = 2.0 * np.pi * np.asarray(frequencies_hz, dtype=np.float64).ravel()
    return -(omega**2)[:, None] * receptance(mass, damping, stiffness, force, frequencies_hz)
