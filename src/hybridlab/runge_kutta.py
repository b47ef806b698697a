"""Classical fourth-order Runge–Kutta stages, compiled, for the nonlinear ODEs of the plants
and the specimens (the wake oscillator).

One step of ``ẏ = F(y)`` (inputs held over the step) is

.. math::

    k_1 = F(y),\\quad k_2 = F(y + \\tfrac{h}{2} k_1),\\quad
    k_3 = F(y + \\tfrac{h}{2} k_2),\\quad k_4 = F(y + h k_3),

    y^+ = y + \\tfrac{h}{6} (k_1 + 2 k_2 + 2 k_3 + k_4),

local error ``O(h⁵)``. A plant evaluates its own rates ``F``; the points at which it does
(:func:`rk4_point`, :func:`rk4_points`) and the combination of the four slopes
(:func:`rk4_sum`, :func:`rk4_advance`) are these, for scalars and for arrays. The float
operations are those of the plain formula, in its order: ``y + (c h) k`` and
``y + (h/6)(k₁ + 2k₂ + 2k₃ + k₄)``. The linear structure's RK4 map is
:class:`hybridlab.integrators.rk4.RK4`.

The module imports nothing of the package and sits in its bottom layer (``docs/engine.md``,
"Layers"), so that ``devices``, below ``integrators`` and ``plants``, may step with it too.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def rk4_point(y: float, slope: float, stage: int, h: float) -> float:
    """The point ``y + c h k`` at which stage ``stage + 1`` evaluates the rates, from the
    slope ``k`` of stage ``stage`` (0, 1, 2: ``c = ½, ½, 1``); ``h`` the step (s)."""
    c = 0.5 if stage < 2 else 1.0
    return y + (c * h) * slope


@njit(cache=True)
def rk4_sum(y: float, k1: float, k2: float, k3: float, k4: float, h: float) -> float:
    """``y⁺ = y + (h/6)(k₁ + 2k₂ + 2k₃ + k₄)``: the state after the step ``h`` (s)."""
    return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@njit(cache=True)
def rk4_points(y: np.ndarray, slope: np.ndarray, stage: int, h: float, out: np.ndarray) -> None:
    """:func:`rk4_point` of the first ``len(slope)`` entries of ``y``, into ``out``."""
    for i in range(slope.size):
        out[i] = rk4_point(y[i], slope[i], stage, h)


@njit(cache=True)
def rk4_advance(
    y: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, h: float
) -> None:
    """:func:`rk4_sum` of the first ``len(k1)`` entries of ``y``, in place."""
    for i in range(k1.size):
        y[i] = rk4_sum(y[i], k1[i], k2[i], k3[i], k4[i], h)
