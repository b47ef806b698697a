"""The multi-axial RTHS benchmark (maRTHS) as structures: frame, partition and the bay.

Numbers from ``../shared/benchmarks/marths.md`` (SI: kg, N·s/m, N/m, m; DOF numbers in the
docstrings are the definition's 1-based ones, the arrays are 0-based):

- the reference frame, 29 DOFs, ``M`` and ``K`` read from the benchmark's CSV files (they
  stay in the benchmark folder, :func:`benchmark_folder`), ``C = a M + b K`` Rayleigh 5 %
  at 13.493 and 165.125 rad/s, the ground on DOFs 13, 26, 27 ("Reference structure");
- the *ideal* 3-DOF model of the first-story bay the partition subtracts, at
  ``(x27, θ29, θ21)`` ("Partition"), and the numerical substructure ``M_N, C_N, K_N``;
- the bay's own 5-DOF model ``[x, θ1, θ2, θ3, θ4]`` that gives the interface force
  ("Interface force"), condensed to the two controlled DOFs ``(x, θ)``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

from hybridlab.errors import ConfigError

INCH4 = 0.0254**4
"""One in⁴ in m⁴."""
E_STEEL = 200e9
"""Young's modulus of every member (Pa)."""
X_DOF, THETA_DOF, THETA_FREE_DOF = 26, 20, 28
"""0-based frame DOFs of the interface: x = U27, θ = −U21, and θ29 (free in the bay)."""
GROUND_DOFS = (12, 25, 26)
"""0-based DOFs 13, 26, 27 the ground acceleration acts on."""
STORY_DOFS = (25, 21, 12, 2)
"""0-based DOFs U26, U22 (second story) and U13, U3 (third story) of J8/J10."""
IDEAL_MASS = (902.527, 17.865, 17.865)
"""``MP`` of the ideal bay (kg, kg·m², kg·m²), the package's density 785e3 kg/m³."""
BAY_MASS = (8.454, 0.8904, 0.8904, 0.4091, 0.4091)
"""Lumped ``M5`` (× 1.1) of the bay's own model (kg, kg·m²…), as the definition states it."""
FOLDER_VARIABLE = "HYBRIDLAB_MARTHS"
"""Environment variable naming the folder of ``M_matrix.csv`` and ``K_matrix.csv``."""


def benchmark_folder() -> Path:
    """``$HYBRIDLAB_MARTHS``, else ``../shared/benchmarks/marths`` beside the records
    folder (:func:`hybridlab.signals.records.records_folder`)."""
    from hybridlab.signals.records import records_folder

    given = os.environ.get(FOLDER_VARIABLE, "").strip()
    if given:
        return Path(given).expanduser()
    return records_folder().parent / "benchmarks" / "marths"


def rayleigh(mass: np.ndarray, stiffness: np.ndarray, w1: float, w2: float, zeta: float):
    """``(a, b)`` of ``C = a M + b K`` with ratio ``zeta`` at ``w1`` and ``w2`` (rad/s):
    ``a = 2ζ w1 w2/(w1 + w2)``, ``b = 2ζ/(w1 + w2)``."""
    return 2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2)


@dataclass(frozen=True)
class Frame:
    """The benchmark frame and its partition (module docstring).

    Attributes
    ----------
    mass, damping, stiffness
        ``M``, ``C``, ``K`` of the reference frame (29 × 29).
    influence
        ``ι``: 1 on DOFs 13, 26, 27.
    numerical_mass, numerical_damping, numerical_stiffness
        ``M_N``, ``C_N``, ``K_N``: the frame minus the ideal bay.
    ideal_mass, ideal_damping, ideal_stiffness
        ``MP``, ``CP``, ``KP`` of the ideal bay at ``(x27, θ29, θ21)`` (3 × 3).
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    influence: np.ndarray
    numerical_mass: np.ndarray
    numerical_damping: np.ndarray
    numerical_stiffness: np.ndarray
    ideal_mass: np.ndarray
    ideal_damping: np.ndarray
    ideal_stiffness: np.ndarray

    IDEAL_DOFS = (X_DOF, THETA_FREE_DOF, THETA_DOF)
    """0-based frame DOFs of the ideal bay's rows: x27, θ29, θ21."""


def ideal_bay() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(MP, CP, KP)`` of the ideal bay ("Partition"), order ``(x27, θ29, θ21)``.

    ``KP = [[6EIc/Lc³, −3EIc/Lc², −3EIc/Lc²], [·, 3EIc/Lc + 4EIb/Lb, −2EIb/Lb],
    [·, ·, same]]`` with ``Lb = 0.762 m``, ``Lc = 0.635 m``, ``Ic = 2.52 in⁴``,
    ``Ib = 0.6132 in⁴``; ``CP`` Rayleigh 5 % at its first and third frequencies.
    """
    lb, lc, ic, ib = 0.762, 0.635, 2.52 * INCH4, 0.6132 * INCH4
    e = E_STEEL
    kxx = 6 * e * ic / lc**3
    kxt = -3 * e * ic / lc**2
    ktt = 3 * e * ic / lc + 4 * e * ib / lb
    ktt2 = -2 * e * ib / lb
    kp = np.array([[kxx, kxt, kxt], [kxt, ktt, ktt2], [kxt, ktt2, ktt]])
    mp = np.diag(IDEAL_MASS)
    w = np.sqrt(np.sort(scipy.linalg.eigh(kp, mp, eigvals_only=True)))
    a, b = rayleigh(mp, kp, w[0], w[2], 0.05)
    return mp, a * mp + b * kp, kp


def reference_frame(folder: Path | None = None) -> Frame:
    """The frame of ``M_matrix.csv`` and ``K_matrix.csv`` in ``folder`` and its partition.

    Raises
    ------
    ConfigError
        When the files are absent or not 29 × 29.
    """
    folder = benchmark_folder() if folder is None else Path(folder)
    mats = []
    for name in ("M_matrix.csv", "K_matrix.csv"):
        path = folder / name
        try:
            m = np.loadtxt(path, delimiter=",")
        except (OSError, ValueError) as err:
            raise ConfigError(
                "structure.folder",
                str(folder),
                f"the maRTHS benchmark folder with {name} (set ${FOLDER_VARIABLE}; {err})",
            ) from None
        if m.shape != (29, 29):
            raise ConfigError(f"structure.folder ({name})", m.shape, "a 29 × 29 matrix")
        mats.append(m)
    mass, stiffness = mats
    stiffness = 0.5 * (stiffness + stiffness.T)
    a, b = rayleigh(mass, stiffness, 13.493, 165.125, 0.05)
    damping = a * mass + b * stiffness
    influence = np.zeros(29)
    influence[list(GROUND_DOFS)] = 1.0
    mp, cp, kp = ideal_bay()
    idx = np.ix_(Frame.IDEAL_DOFS, Frame.IDEAL_DOFS)
    kn, cn, mn = stiffness.copy(), damping.copy(), mass.copy()
    kn[idx] -= kp
    cn[idx] -= cp
    mn[X_DOF, X_DOF] -= mp[0, 0]
    return Frame(mass, damping, stiffness, influence, mn, cn, kn, mp, cp, kp)


def _beam(e: float, i: float, length: float) -> np.ndarray:
    """Euler–Bernoulli element stiffness on ``[v1, θ1, v2, θ2]`` (no axial terms)."""
    k = e * i / length**3
    L = length
    return k * np.array(
        [
            [12, 6 * L, -12, 6 * L],
            [6 * L, 4 * L * L, -6 * L, 2 * L * L],
            [-12, -6 * L, 12, -6 * L],
            [6 * L, 2 * L * L, -6 * L, 4 * L * L],
        ]
    )


@dataclass(frozen=True)
class Bay:
    """The bay's own 5-DOF model ``[x, θ1, θ2, θ3, θ4]`` ("Interface force").

    Two columns (``Lc = 0.64135 m``, ``Ic = 0.7 × 2.52 in⁴``) pinned at their bases
    (rotations θ3, θ4 free), tops sharing ``x`` and joined to a beam (``Lb = 0.762 m``,
    ``Ib = 4.21372e-7 m⁴``) with top rotations θ1, θ2; ``M5`` lumped as stated, ``C5``
    modal 5 % in every mode, ``G = −Koo⁻¹ Kot`` the condensed rotations ``[θ2, θ3, θ4]`` of
    ``(x, θ1)``.
    """

    stiffness: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    condensation: np.ndarray

    def interface_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K, C, M)`` (3 × 2 each) from ``(x, θ)`` to ``(Fx, M21, M29)``.

        ``q = T [x, θ]``, ``T = [I; G]``, ``F5 = K5 q + C5 q̇ + M5 q̈``, ``Fx = F5(1)``,
        ``M21 = −F5(2)``, ``M29 = −F5(3)``: each is ``E X5 T`` with ``E`` that selection.
        """
        t = np.vstack([np.eye(2), self.condensation])
        e = np.zeros((3, 5))
        e[0, 0], e[1, 1], e[2, 2] = 1.0, -1.0, -1.0
        return e @ self.stiffness @ t, e @ self.damping @ t, e @ self.mass @ t


def bay_model() -> Bay:
    """The bay of the :class:`Bay` docstring."""
    e = E_STEEL
    lc, ic = 0.64135, 0.7 * 2.52 * INCH4
    lb, ib = 0.762, 4.21372e-7
    k = np.zeros((5, 5))
    # a column's own slope dv/dy is minus the frame's counter-clockwise rotation
    flip = np.diag([1.0, -1.0, 1.0, -1.0])
    col = flip @ _beam(e, ic, lc) @ flip  # [v_base = 0, θ_base, v_top = x, θ_top]
    for top, base in ((1, 3), (2, 4)):
        dofs = (None, base, 0, top)
        for i, di in enumerate(dofs):
            for j, dj in enumerate(dofs):
                if di is not None and dj is not None:
                    k[di, dj] += col[i, j]
    beam = _beam(e, ib, lb)[np.ix_([1, 3], [1, 3])]  # no axial, no vertical sway
    k[np.ix_([1, 2], [1, 2])] += beam
    m = np.diag(BAY_MASS)
    w2, phi = scipy.linalg.eigh(k, m)
    modal = m @ phi
    damping = modal @ np.diag(2 * 0.05 * np.sqrt(w2)) @ modal.T
    g = -np.linalg.solve(k[2:, 2:], k[2:, :2])
    return Bay(k, m, damping, g)
