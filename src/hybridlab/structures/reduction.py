"""Model reduction: Guyan (static) condensation and modal truncation; point-mass sweeps.

002 §2.3 removes the rotations of the 42-DOF truss model by Guyan's method, keeping the
14 translations. Guyan condensation partitions the DOFs into masters ``m`` and slaves
``s`` and assumes the slaves follow the masters statically, ``x_s = −K_ss⁻¹ K_sm x_m``:

.. math::

    T = \\begin{bmatrix} I \\\\ -K_{ss}^{-1} K_{sm} \\end{bmatrix}, \\qquad
    K_r = T^T K T, \\qquad M_r = T^T M T .

By the Rayleigh–Ritz property its frequencies are at or above the full model's, and they
are exact when the slaves carry no mass.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

FloatArray = NDArray[np.float64]


class Reduced(NamedTuple):
    """A reduced model ``K_r = Tᵀ K T``, ``M_r = Tᵀ M T`` and its basis.

    Attributes
    ----------
    stiffness
        (r, r) reduced stiffness (N/m for translation masters).
    mass
        (r, r) reduced mass (kg).
    basis
        (n, r) ``T``: full displacements ``x = T x_r``.
    """

    stiffness: FloatArray
    mass: FloatArray
    basis: FloatArray


def _square_pair(stiffness: ArrayLike, mass: ArrayLike) -> tuple[FloatArray, FloatArray]:
    k = np.asarray(stiffness, dtype=np.float64)
    m = np.asarray(mass, dtype=np.float64)
    if k.ndim != 2 or k.shape[0] != k.shape[1] or m.shape != k.shape:
        raise ConfigError("stiffness", f"shape {k.shape}", f"a square matrix like M {m.shape}")
    return k, m


def guyan(stiffness: ArrayLike, mass: ArrayLike, masters: ArrayLike) -> Reduced:
    """Guyan static condensation onto the master DOFs (module docstring; 002 §2.3).

    Parameters
    ----------
    stiffness, mass
        (n, n) matrices of the full model.
    masters
        Indices of the DOFs kept, in the order of the reduced model.

    Returns
    -------
    Reduced
        ``K_r``, ``M_r`` (r, r) and ``T`` (n, r); row ``masters[i]`` of ``T`` is unit ``i``.

    Raises
    ------
    ConfigError
        When a master index is out of range or repeated, or ``K_ss`` is singular.
    """
    k, m = _square_pair(stiffness, mass)
    n = k.shape[0]
    kept = np.asarray(masters, dtype=np.int64).ravel()
    if kept.size == 0 or np.unique(kept).size != kept.size or kept.min() < 0 or kept.max() >= n:
        raise ConfigError("masters", kept.tolist(), f"distinct DOF indices from 0 to {n - 1}")
    slaves = np.setdiff1d(np.arange(n), kept)
    t = np.zeros((n, kept.size))
    t[kept, np.arange(kept.size)] = 1.0
    if slaves.size:
        try:
            factor = scipy.linalg.cho_factor(k[np.ix_(slaves, slaves)])
        except np.linalg.LinAlgError:
            raise ConfigError(
                "masters", kept.tolist(), "masters that leave the slave stiffness non-singular"
            ) from None
        t[slaves] = -scipy.linalg.cho_solve(factor, k[np.ix_(slaves, kept)])
    k_r = t.T @ k @ t
    m_r = t.T @ m @ t
    return Reduced(0.5 * (k_r + k_r.T), 0.5 * (m_r + m_r.T), t)


def modal_reduction(stiffness: ArrayLike, mass: ArrayLike, count: int) -> Reduced:
    """Truncation to the ``count`` lowest mass-normalised modes, ``x = Φ η``.

    ``K_r = ΦᵀKΦ = diag(ω²)``, ``M_r = I``; the kept frequencies are exact.

    Parameters
    ----------
    stiffness, mass
        (n, n) matrices, M positive definite.
    count
        Number of modes kept, 1 … n.
    """
    k, m = _square_pair(stiffness, mass)
    n = k.shape[0]
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= n:
        raise ConfigError("count", count, f"a number of modes from 1 to {n}")
    values, modes = scipy.linalg.eigh(k, m, subset_by_index=(0, count - 1))
    return Reduced(np.diag(values), np.eye(count), modes)


def point_mass_frequencies(
    stiffness: ArrayLike, mass: ArrayLike, dofs: ArrayLike, added_mass: float
) -> FloatArray:
    """Natural frequencies with a point mass added at each of ``dofs`` in turn, batched.

    For every DOF ``j`` the problem ``K φ = ω² (M + m e_j e_jᵀ) φ`` is brought to the
    standard form ``L⁻¹ K L⁻ᵀ`` with the Cholesky factor ``L`` of the modified mass, and
    all of them are solved as one stacked :func:`numpy.linalg.eigvalsh` (002 §3.1 Table 3,
    "the dead mass … at different nodal points").

    Parameters
    ----------
    stiffness, mass
        (n, n) matrices, M positive definite.
    dofs
        (J,) indices of the DOFs that receive the mass, one case each.
    added_mass
        m (kg), ≥ 0.

    Returns
    -------
    ndarray
        (J, n) frequencies (Hz), ascending in each row.
    """
    k, m = _square_pair(stiffness, mass)
    where = np.asarray(dofs, dtype=np.int64).ravel()
    n = k.shape[0]
    if where.size == 0 or where.min() < 0 or where.max() >= n:
        raise ConfigError("dofs", where.tolist(), f"DOF indices from 0 to {n - 1}")
    if not (np.isfinite(added_mass) and added_mass >= 0.0):
        raise ConfigError("added_mass", added_mass, "a mass >= 0 (kg)")
    stacked = np.broadcast_to(m, (where.size, n, n)).copy()
    stacked[np.arange(where.size), where, where] += added_mass
    lower = np.linalg.cholesky(stacked)
    eye = np.broadcast_to(np.eye(n), stacked.shape)
    inv = np.linalg.solve(lower, eye)
    standard = inv @ k @ np.swapaxes(inv, 1, 2)
    values = np.linalg.eigvalsh(0.5 * (standard + np.swapaxes(standard, 1, 2)))
    return np.sqrt(np.clip(values, 0.0, None)) / (2.0 * np.pi)
