"""Velocity-feedback compensation of EFT, 003 "Velocity Feedback Compensation", Fig. 2(b).

The actuator's piston velocity takes away flow ``A ẋ`` from the force loop (natural
velocity feedback). The compensation adds, to the effective-force command voltage, the
voltage whose spool opening supplies that flow (003 Fig. 2(b), left to right)::

    q   = A ẋ_meas                                 measured structural velocity × area
    q  ← q / √(1 − sgn(x_v) P_L / P_s)             load-pressure correction, P_L = F_meas/A
    x_r = Q̂₀⁻¹(q)                                  inverse flow-curve look-up
    u   = x_r / K_s                                ÷ valve gain
    u  ← (1 + T_ld s)/(1 + α T_ld s) u             phase lead, T_ld = T_d/(1 − α)
    V_c = u / G_p                                  ÷ controller P gain (003: H_c⁻¹ ≈ 1/G_p)

``Q̂₀`` is the flow curve the compensation believes (identified, 21 points); ``ε`` scales
it as ``Q̂₀ = Q₀/(1 + ε)``, so that ``ε > 0`` asks for ``1 + ε`` times the spool opening
needed: a sustained over-compensation (003 "Tests without dampers"). The **linear**
variant replaces the look-up by the first segment's slope and drops the load-pressure
correction. The lead is discretised by Tustin's rule at the DSP's sample time (003:
2 kHz). ``mode``: 0 none, 1 linear, 2 nonlinear (003).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.errors import ConfigError
from hybridlab.parts import offsets, width
from hybridlab.plants.force_actuator import SPOOL_POINTS, ServoHydraulics

COMPENSATIONS = {"none": 0, "linear": 1, "nonlinear": 2}
VELOCITY_FEEDBACK_FIELDS = (
    ("mode", "1"), ("area", "m^2"), ("supply_pressure", "Pa"), ("valve_gain", "1/V"),
    ("p_gain", "V/V"), ("b0", "1"), ("b1", "1"), ("a1", "1"),
    ("load_pressure_correction", "1"), ("no_load_flow", "m^3/s"),
    ("flow_curve", "1", SPOOL_POINTS.size),
)  # fmt: skip
"""The row of :func:`velocity_feedback_step`: the mode (:data:`COMPENSATIONS`), the
piston area ``A``, the supply pressure ``P_s``, the valve gain ``K_s``, the controller's
P gain ``G_p``, the lead's ``b0, b1, a1`` (:func:`lead_coefficients`), the load-pressure
correction (1: on), the believed no-load flow ``Q_nl/(1 + ε)``, then the 21 points of the
flow curve ``Q₀/Q_nl``."""
C = offsets(VELOCITY_FEEDBACK_FIELDS)
"""Indices of the :data:`VELOCITY_FEEDBACK_FIELDS` in a row (``p[C.supply_pressure]``)."""
PARAMETER_SIZE = width(VELOCITY_FEEDBACK_FIELDS)
STATE_SIZE = 2  # last input and output of the lead
MIN_PRESSURE_FACTOR = 0.05
"""Smallest ``1 − sgn(x_v) P_L/P_s`` the load-pressure correction divides by (its root ≥ 0.22)."""


def lead_coefficients(lead_time: float, alpha: float, dt: float) -> tuple[float, float, float]:
    """Tustin ``(b0, b1, a1)`` of ``(1 + T s)/(1 + α T s)``: ``y = b0 u + b1 u₋₁ − a1 y₋₁``."""
    c = 2.0 / dt
    den = 1.0 + alpha * lead_time * c
    return (
        (1.0 + lead_time * c) / den,
        (1.0 - lead_time * c) / den,
        (1.0 - alpha * lead_time * c) / den,
    )


@dataclass(frozen=True)
class VelocityFeedbackCompensation:
    """The compensation of the module docstring, as designed from identified parameters.

    Parameters
    ----------
    hydraulics
        The servo-system as identified (``A``, ``P_s``, ``K_s``, ``G_p``, the flow curve).
    dt
        The DSP's sample time (s).
    mode
        ``"none"``, ``"linear"`` or ``"nonlinear"`` (003).
    delay
        ``T_d`` (s) the lead counteracts; 003: 5 ms.
    alpha
        ``α`` of the lead; 003: 0.1.
    epsilon
        Over-compensation ``ε`` of the flow-curve estimate (fraction; may be negative).
    load_pressure_correction
        Divide by ``√(1 − sgn(x_v) P_L/P_s)`` (nonlinear mode).
    """

    hydraulics: ServoHydraulics
    dt: float
    mode: str = "nonlinear"
    delay: float = 5e-3
    alpha: float = 0.1
    epsilon: float = 0.0
    load_pressure_correction: bool = True

    def __post_init__(self) -> None:
        if self.mode not in COMPENSATIONS:
            raise ConfigError("mode", self.mode, "one of " + ", ".join(COMPENSATIONS))
        if not 0.0 < self.alpha < 1.0:
            raise ConfigError("alpha", self.alpha, "a lead constant between 0 and 1")
        if not self.delay >= 0.0:
            raise ConfigError("delay", self.delay, "a delay of 0 s or more")
        if not self.epsilon > -1.0:
            raise ConfigError("epsilon", self.epsilon, "an over-compensation above -100 %")

    @property
    def lead_time(self) -> float:
        """``T_ld = T_d/(1 − α)`` (s)."""
        return self.delay / (1.0 - self.alpha)

    def parameters(self, batch: int) -> np.ndarray:
        """Packed ``(B, P)`` parameters of :func:`velocity_feedback_step`."""
        h = self.hydraulics
        b0, b1, a1 = lead_coefficients(self.lead_time, self.alpha, self.dt)
        row = np.zeros(PARAMETER_SIZE)
        row[: C.flow_curve] = (
            COMPENSATIONS[self.mode], h.piston_area, h.supply_pressure, h.valve_gain,
            max(h.p_gain, 1e-12), b0, b1, a1, float(self.load_pressure_correction),
            h.no_load_flow / (1.0 + self.epsilon),
        )  # fmt: skip
        row[C.flow_curve :] = h.flow_curve
        return np.tile(row, (batch, 1))

    def frequency_response(self, frequency: np.ndarray) -> np.ndarray:
        """Compensation voltage per unit velocity (V/(m/s)) of the linear(ised) block at
        ``frequency`` (Hz): ``A/(K̂_q K_s G_p)`` times the discrete lead at ``e^{jωT}``."""
        if self.mode == "none":
            return np.zeros(np.shape(frequency), dtype=complex)
        h = self.hydraulics
        b0, b1, a1 = lead_coefficients(self.lead_time, self.alpha, self.dt)
        z1 = np.exp(-2j * np.pi * np.asarray(frequency) * self.dt)
        lead = (b0 + b1 * z1) / (1.0 + a1 * z1)
        kq = h.flow_gain / (1.0 + self.epsilon)
        return h.piston_area / (kq * h.valve_gain * h.p_gain) * lead


@njit(cache=True)
def inverse_flow(p: np.ndarray, q: float) -> float:
    """The spool opening whose no-load flow is ``q`` on the believed curve (clipped ±1)."""
    qn = q / p[C.no_load_flow]
    c = C.flow_curve
    if qn <= p[c]:
        return -1.0
    if qn >= p[c + 20]:
        return 1.0
    i = 0
    while p[c + i + 1] < qn:
        i += 1
    w = (qn - p[c + i]) / (p[c + i + 1] - p[c + i])
    return -1.0 + 0.1 * (i + w)


@njit(cache=True)
def velocity_feedback_step(
    p: np.ndarray, s: np.ndarray, velocity: float, spool: float, force: float
) -> float:
    """The compensation voltage (V) of this sample from the measured structural velocity
    (m/s), spool opening (fraction) and applied force (N); module docstring."""
    mode = int(p[C.mode])
    if mode == 0:
        return 0.0
    a = p[C.area]
    q = a * velocity
    if mode == 1:
        xr = q / (p[C.no_load_flow] * (p[C.flow_curve + 11] - p[C.flow_curve + 10]) / 0.1)
    else:
        if p[C.load_pressure_correction] > 0.0 and spool != 0.0:
            sgn = 1.0 if spool > 0.0 else -1.0
            q /= math.sqrt(max(MIN_PRESSURE_FACTOR, 1.0 - sgn * force / a / p[C.supply_pressure]))
        xr = inverse_flow(p, q)
    u = xr / p[C.valve_gain]
    y = p[C.b0] * u + p[C.b1] * s[0] - p[C.a1] * s[1]
    s[0], s[1] = u, y
    return y / p[C.p_gain]
