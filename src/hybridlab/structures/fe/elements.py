"""Planar grillage elements: out-of-plane bending and torsion, 3 DOF per node.

A grillage lies in the x–y plane and deflects out of it. Each node carries the
out-of-plane translation ``w`` (m) and the rotations ``θx``, ``θy`` (rad) about the
global axes, the degrees of freedom of the truss model of 002 §2.1. An element from
node a to node b at angle ``α`` to the x axis combines

* Euler–Bernoulli bending in the plane through its axis and z: the cubic-Hermite
  stiffness ``EI/L³ [[12, 6L, −12, 6L], [6L, 4L², −6L, 2L²], …]`` and consistent mass
  ``ρAL/420 [[156, 22L, 54, −13L], …]`` (no rotary-inertia term) on ``(w_a, w'_a, w_b,
  w'_b)``, with the slope ``w' = dw/ds`` along the element;
* Saint-Venant torsion: stiffness ``GJ/L [[1, −1], [−1, 1]]`` and the linear torsional
  mass ``ρJL/6 [[2, 1], [1, 2]]`` (J the polar moment) on the twists ``(ψ_a, ψ_b)``.

With ``c = cos α``, ``s = sin α`` the twist is the rotation about the element axis,
``ψ = c θx + s θy``, and the slope is ``w' = s θx − c θy`` (a right-handed rotation about
the in-plane normal ``(−s, c)`` lowers the tip: ``w' = −θ_n``). The lumped mass puts
half the element's mass ``ρAL/2`` on each end's translation and nothing on the rotations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hybridlab.errors import ConfigError, require_positive

FloatArray = NDArray[np.float64]

DOFS_PER_NODE = 3
"""``(w, θx, θy)`` at each node."""

DOF_NAMES = ("w", "theta_x", "theta_y")


@dataclass(frozen=True)
class Section:
    """Cross-section and material of a prismatic element (SI).

    Parameters
    ----------
    area
        Cross-section area A (m²).
    second_moment
        Second moment of area I about the in-plane bending axis (m⁴).
    torsion_constant
        Saint-Venant torsion constant J (m⁴); also the polar moment in the torsional mass.
    youngs_modulus
        E (Pa).
    shear_modulus
        G (Pa).
    density
        ρ (kg/m³).
    """

    area: float
    second_moment: float
    torsion_constant: float
    youngs_modulus: float
    shear_modulus: float
    density: float

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            require_positive(getattr(self, name), name, "a positive finite value (SI)")

    @classmethod
    def tube(
        cls,
        outer_diameter: float,
        inner_diameter: float,
        youngs_modulus: float,
        poisson_ratio: float,
        density: float,
    ) -> Section:
        """A round tube: ``A = π(D² − d²)/4``, ``I = π(D⁴ − d⁴)/64``, ``J = 2I``,
        ``G = E / (2(1 + ν))``.

        Parameters
        ----------
        outer_diameter, inner_diameter
            D and d (m), ``0 ≤ d < D``.
        youngs_modulus
            E (Pa).
        poisson_ratio
            ν (dimensionless), ``−1 < ν < 0.5``.
        density
            ρ (kg/m³).
        """
        big = require_positive(outer_diameter, "outer_diameter", "a positive diameter (m)")
        small = float(inner_diameter)
        if not 0.0 <= small < big:
            raise ConfigError(
                "inner_diameter", inner_diameter, f"a diameter from 0 to below {big} m"
            )
        nu = float(poisson_ratio)
        if not -1.0 < nu < 0.5:
            raise ConfigError("poisson_ratio", poisson_ratio, "a ratio between -1 and 0.5")
        i = math.pi * (big**4 - small**4) / 64.0
        return cls(
            area=math.pi * (big**2 - small**2) / 4.0,
            second_moment=i,
            torsion_constant=2.0 * i,
            youngs_modulus=float(youngs_modulus),
            shear_modulus=float(youngs_modulus) / (2.0 * (1.0 + nu)),
            density=float(density),
        )

    @property
    def mass_per_length(self) -> float:
        """ρA (kg/m)."""
        return self.density * self.area


def transformation(c: float, s: float) -> FloatArray:
    """(6, 6) map from global ``(w, θx, θy)`` at both nodes to local ``(w, ψ, w')``.

    ``ψ = c θx + s θy`` (twist), ``w' = s θx − c θy`` (slope along the element).
    """
    block = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, s, -c]])
    t = np.zeros((6, 6))
    t[:3, :3] = block
    t[3:, 3:] = block
    return t


# local order (w_a, ψ_a, w'_a, w_b, ψ_b, w'_b): bending on 0, 2, 3, 5; torsion on 1, 4
_BENDING = np.array([0, 2, 3, 5])
_TORSION = np.array([1, 4])


def local_stiffness(length: float, section: Section) -> FloatArray:
    """(6, 6) element stiffness in local ``(w, ψ, w')`` order (N/m, N, N·m per rad)."""
    el = length
    ei = section.youngs_modulus * section.second_moment
    gj = section.shear_modulus * section.torsion_constant
    kb = (ei / el**3) * np.array(
        [
            [12.0, 6.0 * el, -12.0, 6.0 * el],
            [6.0 * el, 4.0 * el**2, -6.0 * el, 2.0 * el**2],
            [-12.0, -6.0 * el, 12.0, -6.0 * el],
            [6.0 * el, 2.0 * el**2, -6.0 * el, 4.0 * el**2],
        ]
    )
    k = np.zeros((6, 6))
    k[np.ix_(_BENDING, _BENDING)] = kb
    k[np.ix_(_TORSION, _TORSION)] = (gj / el) * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return k


def local_mass(length: float, section: Section, lumped: bool = False) -> FloatArray:
    """(6, 6) element mass in local ``(w, ψ, w')`` order (kg, kg·m, kg·m²).

    Consistent: ``ρAL/420 […]`` (cubic Hermite, no rotary inertia) and ``ρJL/6 [[2, 1],
    [1, 2]]``. Lumped: ``ρAL/2`` on each translation, the rotations massless.
    """
    el = length
    m_line = section.mass_per_length * el
    m = np.zeros((6, 6))
    if lumped:
        m[0, 0] = m[3, 3] = 0.5 * m_line
        return m
    mb = (m_line / 420.0) * np.array(
        [
            [156.0, 22.0 * el, 54.0, -13.0 * el],
            [22.0 * el, 4.0 * el**2, 13.0 * el, -3.0 * el**2],
            [54.0, 13.0 * el, 156.0, -22.0 * el],
            [-13.0 * el, -3.0 * el**2, -22.0 * el, 4.0 * el**2],
        ]
    )
    m[np.ix_(_BENDING, _BENDING)] = mb
    polar = section.density * section.torsion_constant * el
    m[np.ix_(_TORSION, _TORSION)] = (polar / 6.0) * np.array([[2.0, 1.0], [1.0, 2.0]])
    return m


def element_matrices(
    start: FloatArray, end: FloatArray, section: Section, lumped: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Global (6, 6) stiffness and mass of an element from ``start`` to ``end`` (x, y in m).

    ``K = Tᵀ K_local T`` and ``M = Tᵀ M_local T`` with :func:`transformation`; DOF order
    ``(w_a, θx_a, θy_a, w_b, θx_b, θy_b)``.
    """
    dx, dy = float(end[0] - start[0]), float(end[1] - start[1])
    length = math.hypot(dx, dy)
    if not length > 0.0:
        raise ConfigError("elements", (tuple(start), tuple(end)), "two distinct end nodes")
    t = transformation(dx / length, dy / length)
    k = t.T @ local_stiffness(length, section) @ t
    m = t.T @ local_mass(length, section, lumped) @ t
    return k, m
