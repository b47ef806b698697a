"""Steady-state capacity of the IFDL test system under harmonic ground motion (000 §3.6).

The slab replicates an undamped hypothetical SDOF structure (``m_a, k_a``) carrying a linear
viscous specimen ``C_D``; the shaker (moving mass ``m_e``) supplies the force of
000 §3.4.1 Eq. (3.5)::

    m_s ẍ_s + c_s ẋ_s + k_s x_s + C_D ẋ_s + f(t) = 0,   m_e (ẍ_s + ẍ_e) = f(t)   (3.24)
    m_a ẍ_a + C_D ẋ_a + k_a x_a = −m_a a e^{iωt}                                 (3.25)

With ``β = ω_s/ω``, ``γ = ω_a/ω_s``, ``α = m_a/m_s`` the complex steady-state amplitudes
are 000 Eqs. (3.30)–(3.33); at resonance ``β = 1/γ`` their moduli are Eqs. (3.34)–(3.37).
The maxima are compared with the rig limits of 000 §3.6.1 / Table 5.1 to find the largest
ground-acceleration amplitude the rig can follow.

All quantities are SI: kg, N·s/m, N/m, rad/s, m/s² (ground amplitude ``a``), m, N, m/s.
Parameters may be floats or arrays that broadcast against each other.

Notes on the seed's algebra: Eqs. (3.26)–(3.37) were re-derived and agree with a direct
solution of Eqs. (3.4), (3.5) and (3.24) (the tests solve that linear system at
``s = iω``); no slip was found. Because the slab tracks the hypothetical structure
exactly in this loop, the slab displacement equals ``x_a`` (Eq. (3.30)/(3.34)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.analysis.delay_effect import checked_parameter
from hybridlab.errors import ConfigError

FloatOrArray = float | NDArray[np.float64]

SHAKER_MASS_TABLE_2_7: float = 2.0e3
"""Moving mass of the shaker ``m_e`` (kg): "Weight of Mass 2.0 tonf", 000 Table 2.7."""

SPECIMEN_DAMPING_FIG_3_11: float = 200e3
"""Specimen damping ``C_D`` used for 000 Fig. 3.11 (N·s/m): 200 kN/m/sec."""

RESPONSE_KEYS: tuple[str, ...] = (
    "slab_displacement",
    "shaker_force",
    "shaker_relative_acceleration",
    "shaker_relative_velocity",
)
"""Keys of the dicts returned here: ``x_a`` (m), ``f`` (N), ``ẍ_e`` (m/s²), ``ẋ_e`` (m/s)."""


def _arr(key: str, value: ArrayLike, *, positive: bool, what: str) -> NDArray[np.float64]:
    return np.asarray(checked_parameter(key, value, positive=positive, what=what))


def _real_out(x: ArrayLike) -> FloatOrArray:
    """A real result; a 0-d one as a Python float."""
    arr = np.asarray(x, dtype=np.float64)
    return float(arr) if arr.ndim == 0 else arr


def _complex_out(x: ArrayLike) -> complex | NDArray[np.complex128]:
    """A complex result; a 0-d one as a Python complex."""
    arr = np.asarray(x, dtype=np.complex128)
    return complex(arr) if arr.ndim == 0 else arr


def _common(
    m_s: ArrayLike,
    c_s: ArrayLike,
    k_s: ArrayLike,
    m_e: ArrayLike,
    m_a: ArrayLike,
    k_a: ArrayLike,
    c_d: ArrayLike,
    *,
    c_d_positive: bool,
) -> tuple[NDArray[np.float64], ...]:
    m_s_ = _arr("steady_state.m_s", m_s, positive=True, what="slab mass in kg")
    c_s_ = _arr("steady_state.c_s", c_s, positive=False, what="slab damping in N*s/m")
    k_s_ = _arr("steady_state.k_s", k_s, positive=True, what="slab stiffness in N/m")
    m_e_ = _arr("steady_state.m_e", m_e, positive=True, what="shaker mass in kg")
    m_a_ = _arr("steady_state.m_a", m_a, positive=True, what="structure mass in kg")
    k_a_ = _arr("steady_state.k_a", k_a, positive=True, what="structure stiffness in N/m")
    c_d_ = _arr("steady_state.c_d", c_d, positive=c_d_positive, what="specimen damping in N*s/m")
    return m_s_, c_s_, k_s_, m_e_, m_a_, k_a_, c_d_


def steady_state_amplitudes(
    m_s: ArrayLike,
    c_s: ArrayLike,
    k_s: ArrayLike,
    m_e: ArrayLike,
    m_a: ArrayLike,
    k_a: ArrayLike,
    c_d: ArrayLike,
    a: ArrayLike,
    omega: ArrayLike,
) -> dict[str, complex | NDArray[np.complex128]]:
    """Complex steady-state amplitudes at excitation frequency ``ω``: 000 Eqs. (3.30)–(3.33).

    With ``β = ω_s/ω``, ``γ = ω_a/ω_s``, ``α = m_a/m_s`` and
    ``D = γ² − 1/β² + i C_D/(α m_s ω_s β)``::

        x_a  = −a / (ω_s² D)                                                    (3.30)
        f    = m_s a (1 − 1/β² + i(c_s + C_D)/(m_s ω_s β)) / D                  (3.31)
        ẍ_e  = a ((m_s/m_e)(1 − 1/β² + i(c_s + C_D)/(β m_s ω_s)) − 1/β²) / D    (3.32)
        ẋ_e  = β ẍ_e / (i ω_s)                                                  (3.33)

    Each is the phasor multiplying ``e^{iωt}``; its modulus is the amplitude.

    Parameters
    ----------
    m_s, c_s, k_s
        Slab mass (kg), damping (N·s/m), stiffness (N/m).
    m_e
        Moving mass of the shaker (kg).
    m_a, k_a
        Mass (kg) and stiffness (N/m) of the undamped hypothetical structure.
    c_d
        Specimen damping coefficient ``C_D`` (N·s/m).
    a
        Ground-acceleration amplitude (m/s²).
    omega
        Excitation circular frequency ``ω`` (rad/s), positive.

    Returns
    -------
    dict
        Keys :data:`RESPONSE_KEYS`: ``slab_displacement`` (m), ``shaker_force`` (N),
        ``shaker_relative_acceleration`` (m/s²), ``shaker_relative_velocity`` (m/s),
        complex.
    """
    m_s_, c_s_, k_s_, m_e_, m_a_, k_a_, c_d_ = _common(
        m_s, c_s, k_s, m_e, m_a, k_a, c_d, c_d_positive=False
    )
    a_ = np.asarray(a, dtype=float)
    w = _arr("steady_state.omega", omega, positive=True, what="circular frequency in rad/s")
    w_s = np.sqrt(k_s_ / m_s_)
    beta = w_s / w
    gamma = np.sqrt(k_a_ / m_a_) / w_s
    alpha = m_a_ / m_s_
    d = gamma**2 - 1.0 / beta**2 + 1j * c_d_ / (alpha * m_s_ * w_s * beta)
    slab_term = 1.0 - 1.0 / beta**2 + 1j * (c_s_ + c_d_) / (m_s_ * w_s * beta)
    x_a = -a_ / (w_s**2 * d)
    f = m_s_ * a_ * slab_term / d
    xe_dd = a_ * ((m_s_ / m_e_) * slab_term - 1.0 / beta**2) / d
    xe_d = beta * xe_dd / (1j * w_s)
    return {
        "slab_displacement": _complex_out(x_a),
        "shaker_force": _complex_out(f),
        "shaker_relative_acceleration": _complex_out(xe_dd),
        "shaker_relative_velocity": _complex_out(xe_d),
    }


def resonance_maxima(
    m_s: ArrayLike,
    c_s: ArrayLike,
    k_s: ArrayLike,
    m_e: ArrayLike,
    m_a: ArrayLike,
    k_a: ArrayLike,
    c_d: ArrayLike,
    a: ArrayLike,
) -> dict[str, FloatOrArray]:
    """Steady-state maxima when driven at ``ω = ω_a`` (``β = 1/γ``): 000 Eqs. (3.34)–(3.37).

    ::

        |x_a|  = α m_s a / (C_D γ ω_s)                                               (3.34)
        |f|    = (ω_s α m_s² a / C_D) √(((c_s + C_D)/(m_s ω_s))² + (γ − 1/γ)²)       (3.35)
        |ẍ_e|  = (a α m_s ω_s / (m_e C_D)) √(((c_s + C_D)/ω_s)²
                                               + (m_s(γ − 1/γ) + m_e γ)²)          (3.36)
        |ẋ_e|  = (a α m_s / (m_e C_D)) √(((c_s + C_D)/(γ ω_s))²
                                          + (m_s(1 − 1/γ²) + m_e)²)                (3.37)

    Parameters
    ----------
    m_s, c_s, k_s
        Slab mass (kg), damping (N·s/m), stiffness (N/m).
    m_e
        Moving mass of the shaker (kg).
    m_a, k_a
        Mass (kg) and stiffness (N/m) of the undamped hypothetical structure.
    c_d
        Specimen damping ``C_D`` (N·s/m), positive (it alone bounds the resonance).
    a
        Ground-acceleration amplitude (m/s²).

    Returns
    -------
    dict
        Keys :data:`RESPONSE_KEYS`: ``slab_displacement`` (m), ``shaker_force`` (N),
        ``shaker_relative_acceleration`` (m/s²), ``shaker_relative_velocity`` (m/s).

    Raises
    ------
    ConfigError
        When a mass or stiffness is not positive, ``c_s < 0`` or ``C_D ≤ 0``.
    """
    m_s_, c_s_, k_s_, m_e_, m_a_, k_a_, c_d_ = _common(
        m_s, c_s, k_s, m_e, m_a, k_a, c_d, c_d_positive=True
    )
    a_ = np.abs(np.asarray(a, dtype=float))
    w_s = np.sqrt(k_s_ / m_s_)
    g = np.sqrt(k_a_ / m_a_) / w_s
    al = m_a_ / m_s_
    c_tot = c_s_ + c_d_
    x_a = al * m_s_ * a_ / (c_d_ * g * w_s)
    f = (w_s * al * m_s_**2 * a_ / c_d_) * np.hypot(c_tot / (m_s_ * w_s), g - 1.0 / g)
    xe_dd = (a_ * al * m_s_ * w_s / (m_e_ * c_d_)) * np.hypot(
        c_tot / w_s, m_s_ * (g - 1.0 / g) + m_e_ * g
    )
    xe_d = (a_ * al * m_s_ / (m_e_ * c_d_)) * np.hypot(
        c_tot / (g * w_s), m_s_ * (1.0 - 1.0 / g**2) + m_e_
    )
    return {
        "slab_displacement": _real_out(x_a),
        "shaker_force": _real_out(f),
        "shaker_relative_acceleration": _real_out(xe_dd),
        "shaker_relative_velocity": _real_out(xe_d),
    }


def response_ratios(
    gamma: ArrayLike,
    m_s: ArrayLike,
    c_s: ArrayLike,
    k_s: ArrayLike,
    m_e: ArrayLike = SHAKER_MASS_TABLE_2_7,
    c_d: ArrayLike = SPECIMEN_DAMPING_FIG_3_11,
) -> dict[str, FloatOrArray]:
    """Maximum-response ratios of 000 §3.6.2 / Fig. 3.11: each maximum over its ``γ = 1`` value.

    ``R_xa = |x_a|/|x_a|_base``, ``R_f``, ``R_ẍe``, ``R_ẋe`` likewise, from
    Eqs. (3.34)–(3.37), where *base* is the same structure with ``γ = 1``. The mass ratio
    ``α`` and the ground level ``a`` cancel (every maximum is proportional to ``α a``), so
    ``R_xa = 1/γ`` and the others depend on ``γ``, the slab, ``m_e`` and ``C_D`` only.

    Parameters
    ----------
    gamma
        Frequency ratio ``γ = ω_a/ω_s`` (–), positive.
    m_s, c_s, k_s
        Slab mass (kg), damping (N·s/m), stiffness (N/m).
    m_e
        Shaker moving mass (kg); default 000 Table 2.7 (2.0 t).
    c_d
        Specimen damping ``C_D`` (N·s/m); default 200 kN·s/m as for Fig. 3.11.

    Returns
    -------
    dict
        Keys :data:`RESPONSE_KEYS`, dimensionless ratios.
    """
    g = _arr("steady_state.gamma", gamma, positive=True, what="frequency ratio")
    m_s_ = _arr("steady_state.m_s", m_s, positive=True, what="slab mass in kg")
    k_s_ = _arr("steady_state.k_s", k_s, positive=True, what="slab stiffness in N/m")
    w_s2 = k_s_ / m_s_
    m_a = m_s_  # α = 1; any α cancels
    at = resonance_maxima(m_s, c_s, k_s, m_e, m_a, m_a * g**2 * w_s2, c_d, 1.0)
    base = resonance_maxima(m_s, c_s, k_s, m_e, m_a, m_a * w_s2, c_d, 1.0)
    return {k: _real_out(np.asarray(at[k]) / np.asarray(base[k])) for k in RESPONSE_KEYS}


@dataclass(frozen=True)
class IFDLLimits:
    """Physical limits of the shaker and the IFDL system: 000 §3.6.1 and Table 5.1 (SI).

    Parameters
    ----------
    slab_stroke
        Slab stroke ``X_slim`` (m); 10 cm.
    shaker_stroke
        Shaker-mass stroke ``X_elim`` (m); 50 cm.
    shaker_velocity
        Shaker-mass relative velocity ``V_elim`` (m/s); 150 kine.
    motor_force
        Servo-motor force ``f_elim`` (N); 15.68 kN.
    """

    slab_stroke: float = 0.10
    shaker_stroke: float = 0.50
    shaker_velocity: float = 1.50
    motor_force: float = 15.68e3

    def __post_init__(self) -> None:
        for name in ("slab_stroke", "shaker_stroke", "shaker_velocity", "motor_force"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"limits.{name}", value, "a finite positive number in SI")


def ifdl_table_5_1() -> IFDLLimits:
    """The limits of 000 Table 5.1: 10 cm, 50 cm, 150 kine, 15.68 kN."""
    return IFDLLimits()


def velocity_stroke_corner_frequency(v_max: float, x_max: float) -> float:
    """Frequency where a harmonic stroke ``x_max`` needs velocity ``v_max``: 000 Eq. (3.23).

    ``v_max / (2π f) = x_max``, so ``f = v_max / (2π x_max)``; for 150 kine and 50 cm,
    0.477 Hz. Above it the velocity limit binds before the stroke limit.

    Parameters
    ----------
    v_max
        Velocity limit (m/s).
    x_max
        Stroke limit (m).

    Returns
    -------
    float
        Corner frequency (Hz).
    """
    if not (math.isfinite(v_max) and v_max > 0):
        raise ConfigError("v_max", v_max, "a finite positive velocity in m/s")
    if not (math.isfinite(x_max) and x_max > 0):
        raise ConfigError("x_max", x_max, "a finite positive stroke in m")
    return v_max / (2.0 * math.pi * x_max)


CONSTRAINT_NAMES: tuple[str, ...] = (
    "slab_stroke",
    "motor_force",
    "shaker_velocity",
    "shaker_stroke",
)
"""Names :func:`max_ground_level` reports for the binding constraint."""


def max_ground_level(
    m_s: ArrayLike,
    c_s: ArrayLike,
    k_s: ArrayLike,
    m_e: ArrayLike,
    m_a: ArrayLike,
    k_a: ArrayLike,
    c_d: ArrayLike,
    limits: IFDLLimits | None = None,
) -> tuple[FloatOrArray, str | NDArray[np.str_]]:
    """Largest resonant ground-acceleration amplitude the rig can follow (000 §3.6.2).

    Solves the simultaneous inequality below Eq. (3.37) for the ground level ``a``,
    using that every maximum of Eqs. (3.34)–(3.37) is proportional to ``a``::

        |x_a| < X_slim,   |f| < f_elim,   |ẋ_e| < V_elim

    and, in addition, the shaker stroke ``|x_e| = |ẋ_e|/ω_a < X_elim`` of Table 5.1, which
    the seed leaves out because it cannot bind above the 0.477 Hz of Eq. (3.23).
    The returned level is the supremum (the limits are strict).

    Parameters
    ----------
    m_s, c_s, k_s
        Slab mass (kg), damping (N·s/m), stiffness (N/m).
    m_e
        Shaker moving mass (kg).
    m_a, k_a
        Mass (kg) and stiffness (N/m) of the undamped hypothetical structure.
    c_d
        Specimen damping ``C_D`` (N·s/m), positive.
    limits
        Rig limits; default :func:`ifdl_table_5_1`.

    Returns
    -------
    level : float or numpy.ndarray
        Ground-acceleration amplitude (m/s²).
    binding : str or numpy.ndarray of str
        Which of :data:`CONSTRAINT_NAMES` sets the level.
    """
    lim = ifdl_table_5_1() if limits is None else limits
    per_unit = resonance_maxima(m_s, c_s, k_s, m_e, m_a, k_a, c_d, 1.0)
    w_a = np.sqrt(np.asarray(k_a, dtype=float) / np.asarray(m_a, dtype=float))
    levels = np.broadcast_arrays(
        lim.slab_stroke / np.asarray(per_unit["slab_displacement"]),
        lim.motor_force / np.asarray(per_unit["shaker_force"]),
        lim.shaker_velocity / np.asarray(per_unit["shaker_relative_velocity"]),
        lim.shaker_stroke * w_a / np.asarray(per_unit["shaker_relative_velocity"]),
    )
    stacked = np.stack(levels, axis=-1)
    idx = np.argmin(stacked, axis=-1)
    level = np.take_along_axis(stacked, idx[..., None], axis=-1)[..., 0]
    names = np.asarray(CONSTRAINT_NAMES)[idx]
    if level.ndim == 0:
        return float(level), str(names)
    return level, names
