"""Pseudo-negative-stiffness (PNS) analysis of 000 Ch. 6.

The SDOF structure with an added stiffness ``K_D`` and damping ``C_D`` (000 §6.3
Eq. (6.2)–(6.5)) has the frequency ratio ``γ = K_D/k`` and the damping ratio ``h`` of
``(c + C_D)/m = 2 h √(1+γ) ω``. Its unit-impulse responses to ``z̈ = δ(t)`` are
Eq. (6.7)–(6.9) and their maxima are printed as Eq. (6.13)–(6.15).

Three slips of the printed maxima (all checked against simulation in the tests):

- **Eq. (6.13)** (displacement) is right for every ``0 < h < 1``.
- **Eq. (6.14)** (velocity) takes the principal arctan: for ``h < 1/√2`` the argument is
  negative and the printed value exceeds 1. The velocity starts at ``v(0⁺) = −1`` and
  every later extremum is smaller, so the true maximum magnitude is 1 (the initial value).
- **Eq. (6.15)** (absolute acceleration) is right for ``h ≤ 1/2``; above, the maximum is
  the initial value ``a(0⁺) = 2 h √(1+γ) ω`` (overdamped cases included): the printed
  value is too high for ``1/2 < h < √3/2`` (+214 % at ``h = 0.8``, growing without
  bound towards ``√3/2``, where the principal arctan jumps) and 96–97 % too low above.

:func:`impulse_maxima` gives the true maxima; :func:`printed_maxima` evaluates the
printed formulas as they stand. :func:`index_j` is the index ``J`` of 000 §6.4.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def frequency_ratio_and_damping(
    mass: ArrayLike, stiffness: ArrayLike, damping: ArrayLike, k_d: ArrayLike, c_d: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``γ`` and ``h`` of the structure with added elements, 000 Eq. (6.4)–(6.5).

    ``γ = K_D / k`` and ``h = (c + C_D) / (2 m ω √(1+γ))`` with ``ω = √(k/m)``; SI units
    (kg, N/m, N·s/m). Needs ``1 + γ > 0``.
    """
    m, k, c = (np.asarray(a, dtype=float) for a in (mass, stiffness, damping))
    gamma = np.asarray(k_d, dtype=float) / k
    omega = np.sqrt(k / m)
    h = (c + np.asarray(c_d, dtype=float)) / (2.0 * m * omega * np.sqrt(1.0 + gamma))
    return gamma, h


def impulse_response(
    t: ArrayLike, gamma: float, h: float, omega: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Unit-impulse responses ``x, v, a`` for ``t > 0``, 000 Eq. (6.7)–(6.9), ``h < 1``.

    As printed: ``x`` in s (m per m/s of impulse), ``v`` dimensionless, ``a`` (absolute
    acceleration) in 1/s. The printed ``x`` and ``a`` are the negatives of the response
    to ``z̈ = +δ(t)``; the printed ``v`` has the response's sign. Only magnitudes are used.
    """
    t = np.asarray(t, dtype=float)
    w1 = np.sqrt(1.0 + gamma) * omega
    s = np.sqrt(1.0 - h * h)
    wh = w1 * s
    e = np.exp(-w1 * h * t)
    x = e / (w1 * s) * np.sin(wh * t)
    v = e / s * (h * np.sin(wh * t) - s * np.cos(wh * t))
    a = w1 * e / s * (-2 * h * h * np.sin(wh * t) + 2 * h * s * np.cos(wh * t) + np.sin(wh * t))
    return x, v, a


def printed_maxima(
    gamma: ArrayLike, h: ArrayLike, omega: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The maxima as printed, 000 Eq. (6.13)–(6.15) (principal arctan), for ``0 < h < 1``.

    Returns ``x_max`` (s), ``v_max`` (–), ``a_max`` (1/s) with the printed signs.
    """
    g = np.asarray(gamma, dtype=float)
    h = np.asarray(h, dtype=float)
    w1 = np.sqrt(1.0 + g) * omega
    s = np.sqrt(1.0 - h * h)
    x = -np.exp(-h * np.arctan(s / h) / s) / w1
    v = np.exp(-h * np.arctan(2 * h * s / (2 * h * h - 1)) / s) * np.sign(2 * h * h - 1)
    a = (
        -w1
        * np.exp(-h * np.arctan((4 * h * h - 1) * s / (h * (4 * h * h - 3))) / s)
        * np.sign(4 * h * h - 3)
    )
    return x, v, a


def impulse_maxima(
    gamma: ArrayLike, h: ArrayLike, omega: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """True peak magnitudes of the unit-impulse responses (module docstring).

    - displacement: Eq. (6.13), ``exp(−h θ_d / √(1−h²)) / ω'`` with
      ``θ_d = arctan(√(1−h²)/h)`` (``0 < h < 1``);
    - velocity: the initial value ``|v(0⁺)| = 1``;
    - absolute acceleration: the larger of ``a(0⁺) = 2 h ω'`` and the first interior
      extremum ``ω' exp(−h θ_a/√(1−h²))`` at ``θ_a ∈ (0, π)`` of Eq. (6.12), which exists
      only for ``h < 1/2`` (for ``h ≥ 1/2`` the response decays monotonically in
      magnitude from ``a(0⁺)`` until its first zero). ``ω' = √(1+γ) ω``.

    Parameters
    ----------
    gamma, h
        Frequency ratio ``K_D/k`` and damping ratio (arrays broadcast), ``0 < h < 1``
        for the displacement; any ``h > 0`` for velocity and acceleration.
    omega
        Natural circular frequency of the bare structure ``ω`` (rad/s).

    Returns
    -------
    tuple of numpy.ndarray
        ``|x|_max`` (s), ``|v|_max`` (–), ``|a|_max`` (1/s) per unit ground impulse (m/s).
    """
    g = np.asarray(gamma, dtype=float)
    h = np.asarray(h, dtype=float)
    g, h = np.broadcast_arrays(g, h)
    w1 = np.sqrt(1.0 + g) * omega
    under = h < 1.0
    s = np.sqrt(np.where(under, 1.0 - h * h, 1.0))
    theta_d = np.arctan2(s, h)
    x = np.where(under, np.exp(-h * theta_d / s) / w1, np.nan)
    v = np.ones_like(h)
    interior = h < 0.5
    theta_a = np.arctan2((1.0 - 4 * h * h) * s, h * (3.0 - 4 * h * h))  # in (0, π) for h < 1/2
    a_interior = np.where(interior, w1 * np.exp(-h * theta_a / s), 0.0)
    a = np.maximum(2.0 * h * w1, a_interior)
    return x, v, a


def index_j(
    peak_damper_force: ArrayLike, peak_top_acceleration: ArrayLike, mass: float
) -> NDArray:
    """``J = max|f_D| + M_total · max|ẍ_3F|`` (N), 000 §6.4 (``M_total = 61.17 t`` there).

    ``peak_damper_force`` in N, ``peak_top_acceleration`` (absolute) in m/s², ``mass`` in kg.
    """
    return np.asarray(peak_damper_force, dtype=float) + mass * np.asarray(
        peak_top_acceleration, dtype=float
    )


def force_norm(force: ArrayLike, dt: float) -> NDArray[np.float64]:
    """``N_f = ∫ |f(t)| dt`` (N·s) over the last axis, 000 Eq. (6.17) (trapezoidal rule)."""
    f = np.abs(np.asarray(force, dtype=float))
    return np.asarray(np.trapezoid(f, dx=dt, axis=-1))
