"""Newmark-β integration of a linear structure as a precomputed linear map.

With ``p(t) = −M ι ẍ_g(t) − Γ f_dev`` and the acceleration at the start of the step taken
from equilibrium, ``a_k = M⁻¹(p_k − C v_k − K x_k)``, one step is

.. math::

    (M + γ h C + β h² K)\\, a_{k+1} = p_{k+1} − C [v_k + (1−γ) h a_k]
        − K [x_k + h v_k + (½ − β) h² a_k],

    x_{k+1} = x_k + h v_k + h² [(½ − β) a_k + β a_{k+1}],\\qquad
    v_{k+1} = v_k + h [(1 − γ) a_k + γ a_{k+1}],

linear in ``(x_k, v_k, ẍ_g(t_k), ẍ_g(t_{k+1}), f_dev)``. ``β = 1/4, γ = 1/2`` (constant
average acceleration, the trapezoidal rule) is unconditionally stable, non-dissipative and
second-order accurate.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from hybridlab.errors import ConfigError
from hybridlab.integrators.base import FloatArray, StructureIntegrator
from hybridlab.structures.linear import LinearStructure


class Newmark(StructureIntegrator):
    """Newmark-β scheme for a linear structure (device force held over the step).

    Parameters
    ----------
    structure
        The linear structure (SI).
    dt
        Time step h (s).
    beta, gamma
        Newmark parameters (dimensionless); default 1/4 and 1/2 (average acceleration).
        ``γ ≥ 1/2`` and ``β ≥ γ/2`` give unconditional stability; ``γ = 1/2`` second order.
    """

    name = "newmark"

    def __init__(
        self, structure: LinearStructure, dt: float, beta: float = 0.25, gamma: float = 0.5
    ) -> None:
        for key, value in (("beta", beta), ("gamma", gamma)):
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0.0:
                raise ConfigError(key, value, "a finite Newmark parameter >= 0")
        self.beta = float(beta)
        self.gamma = float(gamma)
        super().__init__(structure, dt)

    @property
    def label(self) -> str:
        """``newmark (β = …, γ = …)``."""
        return f"newmark (β = {self.beta:g}, γ = {self.gamma:g})"

    def _stable_step(self, omega: float, zeta: float) -> float:
        """Unconditionally stable for ``2β ≥ γ ≥ 1/2`` (``math.inf``; the default average
        acceleration β = 1/4, γ = 1/2); for ``γ ≥ 1/2`` and ``2β < γ``
        ``ωh ≤ Ω_crit = [ζ(γ − ½) + √(γ/2 − β + ζ²(γ − ½)²)] / (γ/2 − β)`` (Hughes, *The
        Finite Element Method*, §9.1; undamped ``1/√(γ/2 − β)``, √12 ≈ 3.464 for linear
        acceleration β = 1/6); ``γ < 1/2`` amplifies at any step (0.0)."""
        b, g = self.beta, self.gamma
        if g < 0.5:
            return 0.0
        if 2.0 * b >= g or omega == 0.0:
            return math.inf
        d = 0.5 * g - b
        return (zeta * (g - 0.5) + math.sqrt(d + (zeta * (g - 0.5)) ** 2)) / d / omega

    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        s = self.structure
        m, c, k = s.mass, s.damping, s.stiffness
        n, n_dev = s.n_dof, s.n_devices
        h, beta, gamma = self.dt, self.beta, self.gamma
        # Linear maps of the stacked vector u = [x0; v0; ag0; ag1; f_dev].
        width = 2 * n + 2 + n_dev
        x0 = np.zeros((n, width))
        x0[:, :n] = np.eye(n)
        v0 = np.zeros((n, width))
        v0[:, n : 2 * n] = np.eye(n)
        load_ground = -(m @ s.influence)
        p0 = np.zeros((n, width))
        p0[:, 2 * n] = load_ground
        p0[:, 2 * n + 2 :] = -s.devices
        p1 = np.zeros((n, width))
        p1[:, 2 * n + 1] = load_ground
        p1[:, 2 * n + 2 :] = -s.devices

        a0 = np.linalg.solve(m, p0 - c @ v0 - k @ x0)
        effective = m + gamma * h * c + beta * h * h * k
        rhs = (
            p1 - c @ (v0 + (1.0 - gamma) * h * a0) - k @ (x0 + h * v0 + (0.5 - beta) * h * h * a0)
        )
        a1 = scipy.linalg.solve(effective, rhs, assume_a="sym")
        x1 = x0 + h * v0 + h * h * ((0.5 - beta) * a0 + beta * a1)
        v1 = v0 + h * ((1.0 - gamma) * a0 + gamma * a1)
        z1 = np.concatenate([x1, v1], axis=0)
        return z1[:, : 2 * n], z1[:, 2 * n].copy(), z1[:, 2 * n + 1].copy(), z1[:, 2 * n + 2 :]
