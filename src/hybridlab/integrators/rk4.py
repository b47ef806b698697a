"""Classical fourth-order Runge–Kutta for a linear structure, as a linear map.

000 §5.4 integrates the equations of motion with "a 4th order Runge-Kutta method with 0.001
sec of time step". For the linear structure ``ż = A z + b_g ẍ_g(t) + B_f f_dev`` the four
stages

.. math::

    k_1 = F(t_k, z),\\quad k_2 = F(t_k + h/2, z + h k_1/2),\\quad
    k_3 = F(t_k + h/2, z + h k_2/2),\\quad k_4 = F(t_k + h, z + h k_3),

    z_{k+1} = z + h (k_1 + 2 k_2 + 2 k_3 + k_4) / 6

are linear in ``z``, ``ẍ_g`` and ``f_dev``; composing them gives
``Φ = I + Ah + (Ah)²/2 + (Ah)³/6 + (Ah)⁴/24`` and the input gains. The ground acceleration
inside the step is linearly interpolated (``(ag0 + ag1)/2`` at the midpoint stages) and the
device force is held.

Because the midpoint value of a smooth ground motion differs from the interpolated one by
``O(h²)``, the scheme is fourth-order accurate for the piecewise-linear ground motion and
free vibration, but only second-order accurate against a smooth (e.g. harmonic) ground
motion known only at the samples.
"""

from __future__ import annotations

import numpy as np

from hybridlab.integrators.base import FloatArray, StructureIntegrator
from hybridlab.integrators.runge_kutta import rk4_advance, rk4_points


class RK4(StructureIntegrator):
    """Classical RK4 for a linear structure, as a precomputed linear map.

    Parameters
    ----------
    structure
        The linear structure (SI).
    dt
        Time step h (s). Stable for ``ω_max h ≤ 2√2 ≈ 2.83`` (undamped structure).
    """

    name = "rk4"

    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        a, b_ground, b_dev = self.structure.state_matrices()
        h = self.dt
        n2 = a.shape[0]
        n_dev = b_dev.shape[1]
        # Each stage is a linear map of the stacked vector [z; ag0; ag1; f_dev].
        width = n2 + 2 + n_dev

        def rhs(z_map: FloatArray, s: float) -> FloatArray:
            """Derivative map at the fraction s of the step: ag(s) = (1 − s) ag0 + s ag1."""
            d = a @ z_map
            d[:, n2] += (1.0 - s) * b_ground
            d[:, n2 + 1] += s * b_ground
            d[:, n2 + 2 :] += b_dev
            return d

        # the compiled stages of the plants (runge_kutta), entry by entry of the maps
        z1 = np.zeros((n2, width))
        z1[:, :n2] = np.eye(n2)
        slopes = [rhs(z1, 0.0)]
        point = np.empty_like(z1)
        for stage, s in enumerate((0.5, 0.5, 1.0)):
            rk4_points(z1.ravel(), slopes[stage].ravel(), stage, h, point.ravel())
            slopes.append(rhs(point, s))
        k1, k2, k3, k4 = (k.ravel() for k in slopes)
        rk4_advance(z1.ravel(), k1, k2, k3, k4, h)
        return z1[:, :n2], z1[:, n2].copy(), z1[:, n2 + 1].copy(), z1[:, n2 + 2 :].copy()
