"""From a desired damper force to a command current: inverse MR models and driver compensation.

- :func:`inverse_gavin` — 000 §4.3.2 Eq. (4.4), clipped to ``[0, i_max]``; 0 A where the
  desired force would not dissipate (``F ẋ ≤ 0``: the device's minimum force stands in,
  000 §6.3) or where the demanded controllable force has the sign opposite to
  ``tanh(x/d0 + ẋ/v0)`` (the device cannot deliver it).
- :func:`inverse_bingham` — 001 Eq. (1) solved for the current: a desired force of the sign
  of the velocity sets the Coulomb level ``|f| − c|v|``; the smaller root of
  ``c₂ I² + c₁ I + c₀ = level`` is taken (the polynomial's rising branch), clipped.
- :func:`driver_compensation` — the inverse of the current driver ``p/(s + p)`` of
  000 Eq. (6.18), made proper by a first-order roll-off at ``ω_f`` (000 §6.5.3
  "improper differentiation")::

      C(s) = (s + p)/p · ω_f/(s + ω_f) = ω_f/p + (1 − ω_f/p) · ω_f/(s + ω_f)

  The low-pass part is discretised exactly (ZOH); the static gain is 1.

All forces in N, strokes in m, velocities in m/s, currents in A.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GAVIN_INVERSE, BINGHAM_INVERSE = 0, 1
INVERSE_KINDS = {"gavin": GAVIN_INVERSE, "bingham": BINGHAM_INVERSE}
"""Configuration name → kernel code of each inverse model."""


@njit(cache=True)
def inverse_gavin(
    q: np.ndarray, force: float, x: float, v: float, i_max: float
) -> float:  # fmt: skip
    """000 Eq. (4.4): ``I = (F − k0 x − c0 ẋ)/(α tanh(x/d0 + ẋ/v0)) − β/α`` in ``[0, i_max]``.

    ``q = [α (N/A), β (N), d0 (m), v0 (m/s), k0 (N/m), c0 (N·s/m)]``.
    """
    th = math.tanh(x / q[2] + v / q[3])
    demand = force - q[4] * x - q[5] * v
    if force * v <= 0.0 or abs(th) < 1e-6 or demand * th <= 0.0:
        return 0.0
    current = demand / (q[0] * th) - q[1] / q[0]
    return min(max(current, 0.0), i_max)


@njit(cache=True)
def inverse_bingham(q: np.ndarray, force: float, v: float, i_max: float) -> float:
    """001 Eq. (1) solved for ``I`` (module docstring); ``q = [c₂, c₁, c₀, c]`` in SI."""
    if force * v <= 0.0:
        return 0.0
    level = abs(force) - q[3] * abs(v)
    rise = level - q[2]
    if rise <= 0.0:
        return 0.0
    disc = q[1] * q[1] + 4.0 * q[0] * rise
    if disc < 0.0:
        return i_max  # beyond the top of the polynomial
    current = 2.0 * rise / (q[1] + math.sqrt(disc))
    return min(max(current, 0.0), i_max)


@njit(cache=True)
def driver_compensation(
    current: float, state: np.ndarray, pole: float, roll_off: float, dt: float
) -> float:
    """One sample of the proper inverse driver (module docstring); ``pole``, ``roll_off``
    in rad/s (``pole = 0``: no compensation). ``state[0]`` holds the low-pass output."""
    if pole <= 0.0:
        return current
    out = roll_off / pole * current + (1.0 - roll_off / pole) * state[0]
    a = math.exp(-roll_off * dt)
    state[0] = a * state[0] + (1.0 - a) * current
    return out
