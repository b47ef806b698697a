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

import math

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from hybridlab.integrators.base import FloatArray, StructureIntegrator
from hybridlab.runge_kutta import rk4_advance, rk4_points

RK4_UNDAMPED_LIMIT = 2.0 * math.sqrt(2.0)
"""``ω h`` at which classical RK4 becomes unstable for an undamped mode: ``2√2 ≈ 2.828``."""


def _rk4_growth(r: NDArray[np.float64] | float, theta: float) -> NDArray[np.float64] | float:
    """``|R(r e^{iθ})|² − 1`` with the RK4 stability function ``R(z) = Σ_{k≤4} z^k/k!``."""
    z = r * np.exp(1j * theta)
    rz = 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))
    return np.abs(rz) ** 2 - 1.0


def _rk4_ray_radius(theta: float) -> float:
    """Largest ``r`` with ``|R(ρ e^{iθ})| ≤ 1`` for all ``ρ ≤ r``, for ``π/2 ≤ θ ≤ π``.

    ``θ = π/2`` (undamped) gives ``2√2`` exactly, ``θ = π`` (real axis) ``2.7853``. The
    region holds every ``|z| ≤ 0.5`` of the closed left half-plane, so the first exit is
    searched on a grid from 0.5 to 4 (outside ``|z| = 4`` RK4 is unstable) and refined with
    Brent's method.
    """
    if theta <= 0.5 * math.pi:
        return RK4_UNDAMPED_LIMIT
    theta = min(theta, math.pi)
    grid = np.linspace(0.5, 4.0, 3501)
    growth = _rk4_growth(grid, theta)
    first = int(np.argmax(growth > 0.0))
    return float(
        scipy.optimize.brentq(
            lambda r: float(_rk4_growth(r, theta)), grid[first - 1], grid[first], xtol=1e-15
        )
    )


def rk4_stable_step(eigenvalues: ArrayLike) -> float:
    """Largest RK4 step (s) for the continuous eigenvalues ``λ_i`` of ``ż = A z`` (1/s).

    RK4 applied to ``ż = A z`` gives ``Φ = R(A h)``, whose eigenvalues are ``R(λ_i h)``; the
    step is stable while every ``|R(λ_i h)| ≤ 1``, i.e. ``h ≤ r*(arg λ_i)/|λ_i|``
    (:func:`_rk4_ray_radius`). Rigid-body (``λ ≈ 0``) and growing (``Re λ > 0``) modes set
    no limit: no time step makes the latter decay. ``math.inf`` when nothing limits.
    """
    lam = np.asarray(eigenvalues, dtype=np.complex128).reshape(-1)
    size = np.abs(lam)
    scale = float(size.max()) if size.size else 0.0
    limit = math.inf
    for value, magnitude in zip(lam, size, strict=True):
        if value.imag < 0.0 or magnitude <= 1e-9 * scale or value.real > 1e-8 * magnitude:
            continue  # conjugates give the same limit; rigid-body and growing modes none
        theta = math.atan2(abs(value.imag), value.real)
        limit = min(limit, _rk4_ray_radius(theta) / float(magnitude))
    return limit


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

    def _stable_step(self, omega: float, zeta: float) -> float:
        """``h ≤ r*(θ)/ω`` with ``r*(θ)`` the radius of the RK4 stability region
        ``|1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1`` along the ray of ``z = λh``,
        ``λ = ω(−ζ + i√(1−ζ²))`` (real ``λ = −ω(ζ + √(ζ²−1))`` for ``ζ ≥ 1``). Undamped:
        ``|R(iωh)|² = 1 − (ωh)⁶/72 + (ωh)⁸/576``, so ``ωh ≤ 2√2`` exactly; light damping
        widens it slightly (``ζ = 0.02``: 2.87), the real axis gives 2.785 (Hairer &
        Wanner, *Solving Ordinary Differential Equations II*, §IV.2)."""
        if omega == 0.0:
            return math.inf
        if zeta == 0.0:
            return RK4_UNDAMPED_LIMIT / omega
        if zeta < 1.0:
            lam = omega * complex(-zeta, math.sqrt(1.0 - zeta * zeta))
        else:
            lam = complex(-omega * (zeta + math.sqrt(zeta * zeta - 1.0)), 0.0)
        return rk4_stable_step([lam])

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
