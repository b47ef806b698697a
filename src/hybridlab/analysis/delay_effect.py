"""Closed-form effect of a force-transmission delay on the IFDL loop (000 §3.5).

The IFDL slab (``m_s, c_s, k_s``) replicates a hypothetical SDOF structure
(``m_a, c_a, k_a``) that shares the measured force of a linear viscous specimen
``f_D = C_D ẋ_s``. The shaker force of 000 §3.4.1 Eq. (3.5) reaches the slab ``δt`` late::

    m_s ẍ_s + c_s ẋ_s + k_s x_s + C_D ẋ_s + f(t − δt) = 0          000 Eq. (3.11)
    m_a ẍ_a + c_a ẋ_a + k_a x_a + C_D ẋ_s = −m_a z̈                 000 Eq. (3.4)
    f = −(m_s ẍ_a + c_s ẋ_a + k_s x_a) − C_D ẋ_s                     000 Eq. (3.5)

With ``A(s) = m_a s² + c_a s + k_a`` and ``B(s) = m_s s² + c_s s + k_s`` the Laplace
transform of the slab displacement for a unit-impulse ground acceleration ``z̈ = δ(t)``
(zero initial state) is 000 Eq. (3.17); without delay it reduces to Eq. (3.18), the
hypothetical structure with the specimen attached.

Every function takes the Laplace variable ``s`` (rad/s, complex; use ``s = 2πi f`` for a
frequency response) and the delay ``dt`` (s) as floats or arrays that broadcast against
each other and against array-valued model parameters. Everything is SI: kg, N·s/m, N/m,
rad/s, s; transfer functions are in m per (m/s²·s) of ground impulse for displacement,
multiplied by ``s`` (velocity) or ``s²`` (acceleration) for the variants of
000 Figs. 3.5–3.7.

Notes on the seed's algebra (checked symbolically and by the tests):

- Eqs. (3.12)–(3.18) are consistent with one another; Eq. (3.18) is Eq. (3.17) at
  ``δt = 0``.
- Both lines of Eq. (3.21) are the same expression once ``A`` and ``B`` are divided by
  ``m_a`` and ``m_s``: ``A = m_a(s² + 2h_sζγω_s s + γ²ω_s²)``,
  ``B = m_s(s² + 2h_sω_s s + ω_s²)``, ``C_D s/m_a = (C_D s/m_s)/α``.
- The definition printed under Eq. (3.21), ``ζ = h_a/h_s = αγ c_a/c_s``, has a slip:
  with ``c_a = 2h_aω_a m_a`` and ``c_s = 2h_sω_s m_s`` one gets
  ``h_a/h_s = c_a/(αγ c_s)``. This module uses ``ζ = h_a/h_s``.
- The exact ratio factors as ``Hr = 1 + (e^{sδt} − 1)·G(s)`` with
  ``G = A(B + C_D s)/(B(A + C_D s))``, so Eq. (3.21) only drops
  ``(e^{sδt} − 1 − sδt)·G`` (second order in ``δt``). Because ``G(iω_a) = 0`` when
  ``ζ = 0``, the delay leaves the response at ``s = iω_a`` unchanged *exactly*, not only
  to first order (seed remark below Eq. (3.22)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

Response = Literal["displacement", "velocity", "acceleration"]
"""Which slab response a transfer function maps to: ``x_s`` (×1), ``ẋ_s`` (×s), ``ẍ_s`` (×s²)."""

_RESPONSE_POWER: dict[str, int] = {"displacement": 0, "velocity": 1, "acceleration": 2}

FloatOrArray = float | NDArray[np.float64]


def checked_parameter(key: str, value: ArrayLike, *, positive: bool, what: str) -> FloatOrArray:
    """A finite positive (or non-negative) parameter, float or array; else ``ConfigError``."""
    arr = np.asarray(value, dtype=float)
    ok = np.isfinite(arr) & ((arr > 0) if positive else (arr >= 0))
    if not np.all(ok):
        sign = "positive" if positive else "non-negative"
        raise ConfigError(key, value, f"a finite {sign} {what}")
    return float(arr) if arr.ndim == 0 else arr


@dataclass(frozen=True)
class IFDLDelayModel:
    """Linear IFDL loop of 000 §3.5: slab, hypothetical SDOF and viscous specimen (SI).

    Parameters
    ----------
    m_s, c_s, k_s
        Slab mass (kg), damping (N·s/m) and stiffness (N/m); ``B(s) = m_s s² + c_s s + k_s``.
    m_a, c_a, k_a
        Hypothetical SDOF mass (kg), damping (N·s/m) and stiffness (N/m);
        ``A(s) = m_a s² + c_a s + k_a``.
    c_d
        Damping coefficient ``C_D`` of the linear viscous specimen (N·s/m).

    Each parameter may be a float or an array (broadcasting with ``s`` and ``dt``).

    Raises
    ------
    ConfigError
        When a mass or stiffness is not positive or a damping is negative.
    """

    m_s: FloatOrArray
    c_s: FloatOrArray
    k_s: FloatOrArray
    m_a: FloatOrArray
    c_a: FloatOrArray
    k_a: FloatOrArray
    c_d: FloatOrArray

    def __post_init__(self) -> None:
        spec = {
            "m_s": (True, "mass in kg"),
            "c_s": (False, "damping in N*s/m"),
            "k_s": (True, "stiffness in N/m"),
            "m_a": (True, "mass in kg"),
            "c_a": (False, "damping in N*s/m"),
            "k_a": (True, "stiffness in N/m"),
            "c_d": (False, "damping in N*s/m"),
        }
        for name, (positive, what) in spec.items():
            checked = checked_parameter(
                f"ifdl_delay.{name}", getattr(self, name), positive=positive, what=what
            )
            object.__setattr__(self, name, checked)

    @classmethod
    def from_ratios(
        cls,
        m_s: ArrayLike,
        f_s_hz: ArrayLike,
        h_s: ArrayLike,
        gamma: ArrayLike,
        alpha: ArrayLike,
        zeta: ArrayLike,
        c_d: ArrayLike,
    ) -> IFDLDelayModel:
        """Build the model from the slab and the ratios of 000 §3.5 (below Eq. (3.21)).

        ``ω_s = 2π f_s``, ``k_s = m_s ω_s²``, ``c_s = 2 h_s ω_s m_s``;
        ``ω_a = γ ω_s``, ``m_a = α m_s``, ``h_a = ζ h_s``, ``k_a = m_a ω_a²``,
        ``c_a = 2 h_a ω_a m_a``.

        Parameters
        ----------
        m_s
            Slab mass (kg).
        f_s_hz
            Slab natural frequency (Hz).
        h_s
            Slab damping ratio (–).
        gamma
            Frequency ratio ``γ = ω_a/ω_s`` (–).
        alpha
            Mass ratio ``α = m_a/m_s`` (–).
        zeta
            Damping-ratio ratio ``ζ = h_a/h_s`` (–).
        c_d
            Specimen damping coefficient ``C_D`` (N·s/m).

        Returns
        -------
        IFDLDelayModel
        """
        m_s_ = checked_parameter("ifdl_delay.m_s", m_s, positive=True, what="mass in kg")
        f_s = checked_parameter("ifdl_delay.f_s", f_s_hz, positive=True, what="frequency in Hz")
        h_s_ = checked_parameter("ifdl_delay.h_s", h_s, positive=False, what="damping ratio")
        g = checked_parameter("ifdl_delay.gamma", gamma, positive=True, what="frequency ratio")
        a = checked_parameter("ifdl_delay.alpha", alpha, positive=True, what="mass ratio")
        z = checked_parameter("ifdl_delay.zeta", zeta, positive=False, what="damping-ratio ratio")
        omega_s = 2.0 * math.pi * np.asarray(f_s)
        omega_a = g * omega_s
        m_a = a * np.asarray(m_s_)
        return cls(
            m_s=m_s_,
            c_s=2.0 * h_s_ * omega_s * m_s_,
            k_s=m_s_ * omega_s**2,
            m_a=m_a,
            c_a=2.0 * (z * h_s_) * omega_a * m_a,
            k_a=m_a * omega_a**2,
            c_d=checked_parameter("ifdl_delay.c_d", c_d, positive=False, what="damping in N*s/m"),
        )

    @classmethod
    def seed_section_3_5(cls, alpha: float = 10.0) -> IFDLDelayModel:
        """The case simulated in 000 §3.5 (Figs. 3.5–3.10).

        Slab of 000 Table 4.1 (24.853 t, 0.55 Hz, 3.86 %), ``γ = 1.8182``
        (``ω_a ≈ 2π·1 rad/s``), ``ζ = 0``, ``C_D = 200 kN·s/m``.

        The seed lists "``α = 20`` (``m_a = 248.53 ton``)", which disagree:
        ``248.53 t = 10 m_s``. The mass is the one of the SDOF structure used in the
        experiments (000 Table 5.5: "248.53 (10 × m_s)", 1.0 Hz), so the default is
        ``α = 10``; pass ``alpha=20.0`` for the printed ratio (``m_a = 497.06 t``).

        Parameters
        ----------
        alpha
            Mass ratio ``α = m_a/m_s`` (–).
        """
        return cls.from_ratios(
            m_s=24.853e3, f_s_hz=0.55, h_s=0.0386, gamma=1.8182, alpha=alpha, zeta=0.0, c_d=200e3
        )

    @property
    def omega_s(self) -> FloatOrArray:
        """Slab natural circular frequency ``ω_s = √(k_s/m_s)`` (rad/s)."""
        return np.sqrt(np.divide(self.k_s, self.m_s))

    @property
    def h_s(self) -> FloatOrArray:
        """Slab damping ratio ``h_s = c_s/(2 m_s ω_s)`` (–)."""
        return np.divide(self.c_s, 2.0 * np.multiply(self.m_s, self.omega_s))

    @property
    def omega_a(self) -> FloatOrArray:
        """Hypothetical-structure natural circular frequency ``ω_a = √(k_a/m_a)`` (rad/s)."""
        return np.sqrt(np.divide(self.k_a, self.m_a))

    @property
    def h_a(self) -> FloatOrArray:
        """Hypothetical-structure damping ratio ``h_a = c_a/(2 m_a ω_a)`` (–)."""
        return np.divide(self.c_a, 2.0 * np.multiply(self.m_a, self.omega_a))

    @property
    def gamma(self) -> FloatOrArray:
        """Frequency ratio ``γ = ω_a/ω_s`` (–)."""
        return np.divide(self.omega_a, self.omega_s)

    @property
    def alpha(self) -> FloatOrArray:
        """Mass ratio ``α = m_a/m_s`` (–)."""
        return np.divide(self.m_a, self.m_s)

    @property
    def zeta(self) -> FloatOrArray:
        """Damping-ratio ratio ``ζ = h_a/h_s`` (–); ``c_a/(αγ c_s)``, see the module notes."""
        return np.divide(self.h_a, self.h_s)

    def a_poly(self, s: ArrayLike) -> NDArray[np.complex128]:
        """``A(s) = m_a s² + c_a s + k_a`` (N/m), 000 §3.5 below Eq. (3.14)."""
        sc = np.asarray(s, dtype=np.complex128)
        return self.m_a * sc**2 + self.c_a * sc + self.k_a

    def b_poly(self, s: ArrayLike) -> NDArray[np.complex128]:
        """``B(s) = m_s s² + c_s s + k_s`` (N/m), 000 §3.5 below Eq. (3.14)."""
        sc = np.asarray(s, dtype=np.complex128)
        return self.m_s * sc**2 + self.c_s * sc + self.k_s


def _power(response: str) -> int:
    if response not in _RESPONSE_POWER:
        raise ConfigError(
            "response", response, "one of 'displacement', 'velocity', 'acceleration'"
        )
    return _RESPONSE_POWER[response]


def _delay(dt: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(dt, dtype=float)
    if not np.all(np.isfinite(arr) & (arr >= 0)):
        raise ConfigError("dt", dt, "a finite non-negative delay in s")
    return arr


def transfer_with_delay(
    model: IFDLDelayModel, s: ArrayLike, dt: ArrayLike, response: Response = "displacement"
) -> NDArray[np.complex128]:
    """Ground impulse → slab response with a force delay ``δt``: 000 §3.5 Eq. (3.17).

    ``H_s(w/)(s) = −m_a / (A e^{sδt} + (A/B · e^{sδt} + (1 − A/B)) C_D s)``, multiplied by
    ``s^p`` with ``p = 0, 1, 2`` for displacement, velocity, acceleration
    (000 Figs. 3.5–3.7). Evaluated in the equivalent pole-free form
    ``−m_a B / (B A e^{sδt} + (A e^{sδt} + B − A) C_D s)`` (Eq. (3.16) × ``e^{sδt}``).

    Parameters
    ----------
    model
        The loop parameters.
    s
        Laplace variable (rad/s, complex), e.g. ``2j*np.pi*f``.
    dt
        Force-transmission delay ``δt`` (s), broadcasting with ``s``.
    response
        ``"displacement"`` (m·s), ``"velocity"`` (m) or ``"acceleration"`` (m/s) per unit
        ground-acceleration impulse (m/s² · s).

    Returns
    -------
    numpy.ndarray
        Complex transfer function values.
    """
    s = np.asarray(s, dtype=complex)
    e = np.exp(s * _delay(dt))
    a = model.a_poly(s)
    b = model.b_poly(s)
    h = -model.m_a * b / (b * a * e + (a * e + b - a) * model.c_d * s)
    return h * s ** _power(response)


def transfer_without_delay(
    model: IFDLDelayModel, s: ArrayLike, response: Response = "displacement"
) -> NDArray[np.complex128]:
    """Ground impulse → slab response without delay: 000 §3.5 Eq. (3.18).

    ``H_s(w/o)(s) = −m_a / (A(s) + C_D s)``, times ``s^p`` as in
    :func:`transfer_with_delay`.

    Parameters
    ----------
    model
        The loop parameters.
    s
        Laplace variable (rad/s, complex).
    response
        ``"displacement"``, ``"velocity"`` or ``"acceleration"``.

    Returns
    -------
    numpy.ndarray
        Complex transfer function values (units as in :func:`transfer_with_delay`).
    """
    s = np.asarray(s, dtype=complex)
    h = -model.m_a / (model.a_poly(s) + model.c_d * s)
    return h * s ** _power(response)


def ratio_exact(model: IFDLDelayModel, s: ArrayLike, dt: ArrayLike) -> NDArray[np.complex128]:
    """Exact transfer-function ratio ``Hr = H_s(w/o)/H_s(w/)``: 000 §3.5 Eq. (3.19).

    The same for displacement, velocity and acceleration (the factor ``s^p`` cancels).

    Parameters
    ----------
    model
        The loop parameters.
    s
        Laplace variable (rad/s, complex).
    dt
        Delay ``δt`` (s).

    Returns
    -------
    numpy.ndarray
        Complex, dimensionless.
    """
    return transfer_without_delay(model, s) / transfer_with_delay(model, s, dt)


def ratio_first_order(
    model: IFDLDelayModel, s: ArrayLike, dt: ArrayLike
) -> NDArray[np.complex128]:
    """First-order-in-``δt`` ratio, first line of 000 §3.5 Eq. (3.21).

    ``Hr(s) ≈ 1 + A(s)(B(s) + C_D s) s δt / (B(s)(C_D s + A(s)))``, obtained from
    Eq. (3.19) with ``e^{sδt} ≈ 1 + sδt`` (Eq. (3.20)). The second, normalised line of
    Eq. (3.21) is the same expression (:func:`ratio_first_order_normalised`).

    Parameters
    ----------
    model
        The loop parameters.
    s
        Laplace variable (rad/s, complex).
    dt
        Delay ``δt`` (s).

    Returns
    -------
    numpy.ndarray
        Complex, dimensionless.
    """
    s = np.asarray(s, dtype=complex)
    a = model.a_poly(s)
    b = model.b_poly(s)
    cds = model.c_d * s
    return 1.0 + a * (b + cds) * s * _delay(dt) / (b * (cds + a))


def ratio_first_order_normalised(
    model: IFDLDelayModel, s: ArrayLike, dt: ArrayLike
) -> NDArray[np.complex128]:
    """Second line of 000 §3.5 Eq. (3.21), written in ``ω_s, h_s, γ, α, ζ``.

    ``Hr ≈ 1 + sδt (s² + 2h_sζγω_s s + γ²ω_s²)(s² + 2h_sω_s s + ω_s² + C_D s/m_s)
    / ((s² + 2h_sω_s s + ω_s²)(s² + 2h_sζγω_s s + γ²ω_s² + C_D s/(α m_s)))``.

    Parameters
    ----------
    model
        The loop parameters (``γ, α, ζ`` are taken from its properties).
    s
        Laplace variable (rad/s, complex).
    dt
        Delay ``δt`` (s).

    Returns
    -------
    numpy.ndarray
        Complex, dimensionless; equal to :func:`ratio_first_order` up to rounding.
    """
    sc = np.asarray(s, dtype=np.complex128)
    w_s, h_s = model.omega_s, model.h_s
    g, al, z = model.gamma, model.alpha, model.zeta
    cds_m = model.c_d * sc / model.m_s
    a_n = sc**2 + 2.0 * h_s * z * g * w_s * sc + g**2 * w_s**2
    b_n = sc**2 + 2.0 * h_s * w_s * sc + w_s**2
    return 1.0 + sc * _delay(dt) * (a_n * (b_n + cds_m)) / (b_n * (a_n + cds_m / al))
