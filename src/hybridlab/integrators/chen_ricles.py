"""The CR algorithm (Chen & Ricles 2008) and the central difference method as linear maps.

Both are explicit in displacement — the displacement at ``t_{k+1}`` follows from the state
at ``t_k`` before the restoring force at ``t_{k+1}`` is known — which is what a real-time
hybrid test needs: the command goes out at once, no iteration on the specimen.

**CR algorithm** (Chen, C. & Ricles, J. M. 2008, "Development of direct integration
algorithms for structural dynamics using discrete control theory", J. Eng. Mech.
134(8)), with ``p = −M ι ẍ_g − Γ f_dev`` and ``a_k = M⁻¹(p_k − C v_k − K x_k)``::

    v_{k+1} = v_k + h α₁ a_k,     x_{k+1} = x_k + h v_k + h² α₂ a_k,
    α₁ = α₂ = 4 (4M + 2hC + h²K)⁻¹ M,

explicit in both displacement and velocity and, for a linear structure, unconditionally
stable with the spectral properties of the constant-average-acceleration rule.

**Central difference** with the consistent velocity ``v_k = (x_{k+1} − x_{k−1})/(2h)``:
with ``a_k`` from equilibrium,

    x_{k+1} = x_k + h v_k + ½ h² a_k,
    (M + ½hC) v_{k+1} = M (x_{k+1} − x_k)/h + ½h (p_{k+1} − K x_{k+1}),

identical to the three-term recurrence
``(M/h² + C/2h) x_{k+1} = p_k − (K − 2M/h²) x_k − (M/h² − C/2h) x_{k−1}``; stable for
``ω_max h ≤ 2`` (undamped).
"""

from __future__ import annotations

import math

import numpy as np

from hybridlab.integrators.base import FloatArray, StructureIntegrator


def _stacked(
    integrator: StructureIntegrator,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Linear maps of ``u = [x0; v0; ag0; ag1; f_dev]`` onto ``x0``, ``v0``, ``p0``, ``p1``."""
    s = integrator.structure
    n, n_dev = s.n_dof, s.n_devices
    width = 2 * n + 2 + n_dev
    x0 = np.zeros((n, width))
    x0[:, :n] = np.eye(n)
    v0 = np.zeros((n, width))
    v0[:, n : 2 * n] = np.eye(n)
    ground = -(s.mass @ s.influence)
    p0 = np.zeros((n, width))
    p0[:, 2 * n] = ground
    p0[:, 2 * n + 2 :] = -s.devices
    p1 = np.zeros((n, width))
    p1[:, 2 * n + 1] = ground
    p1[:, 2 * n + 2 :] = -s.devices
    return x0, v0, p0, p1


def _split(
    x1: FloatArray, v1: FloatArray, n: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    z1 = np.concatenate([x1, v1], axis=0)
    return z1[:, : 2 * n], z1[:, 2 * n].copy(), z1[:, 2 * n + 1].copy(), z1[:, 2 * n + 2 :]


class ChenRicles(StructureIntegrator):
    """The CR algorithm of Chen & Ricles (2008) (module docstring), device force held."""

    name = "cr"

    def _stable_step(self, omega: float, zeta: float) -> float:
        """Unconditionally stable for a linear structure (``math.inf``): the eigenvalues of
        its map are those of the constant-average-acceleration rule (Chen & Ricles 2008,
        §"Stability analysis")."""
        return math.inf

    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        s = self.structure
        m, c, k, h = s.mass, s.damping, s.stiffness, self.dt
        x0, v0, p0, _ = _stacked(self)
        a0 = np.linalg.solve(m, p0 - c @ v0 - k @ x0)
        alpha = 4.0 * np.linalg.solve(4.0 * m + 2.0 * h * c + h * h * k, m)
        v1 = v0 + h * alpha @ a0
        x1 = x0 + h * v0 + h * h * alpha @ a0
        return _split(x1, v1, s.n_dof)


class CentralDifference(StructureIntegrator):
    """The central difference method (module docstring), device force held."""

    name = "central-difference"

    def _stable_step(self, omega: float, zeta: float) -> float:
        """``ωh ≤ 2`` (Chopra, *Dynamics of Structures*, §5.3: ``Δt/T_n < 1/π``),
        independent of ζ for this form, whose damping term is
        ``c (x_{k+1} − x_{k−1})/(2h)``."""
        return math.inf if omega == 0.0 else 2.0 / omega

    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        s = self.structure
        m, c, k, h = s.mass, s.damping, s.stiffness, self.dt
        x0, v0, p0, p1 = _stacked(self)
        a0 = np.linalg.solve(m, p0 - c @ v0 - k @ x0)
        x1 = x0 + h * v0 + 0.5 * h * h * a0
        v1 = np.linalg.solve(m + 0.5 * h * c, m @ (x1 - x0) / h + 0.5 * h * (p1 - k @ x1))
        return _split(x1, v1.astype(np.float64, copy=False), s.n_dof)
