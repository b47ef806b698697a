"""The force-controlled servo-hydraulic actuator of effective force testing (003).

003 Fig. 2 (Zhao et al.): the actuator pushes on the frame's mass in force control. Per
batch member the model is, in SI (the command and the load cell in volts)::

    e   = V_cmd − g_lc F                                  error (V), g_lc = 10 V / F_fs
    v   = G_p e + G_d ė                                   controller, 003 Eq. (3)
    x_v'' = ω_v² (K_s v − x_v) − 2 ζ_v ω_v x_v'           servovalve, 003 Eq. (4),
                                                          spool |x_v| ≤ 1 (±100 %)
    Q_L = Q₀(x_v) √(1 − sgn(x_v) P_L / P_s)               flow, 003 Eq. (5)
    (V_t / 4β) Ṗ_L = Q_L − A ẋ − C_l P_L                  oil compressibility, leakage
    F   = A P_L                                           piston force
    m ẍ = F − F_frame(x, ẋ)                               the frame (a specimen)

``Q₀`` is the no-load flow curve: piecewise linear through 21 points at 10 % steps of
spool opening (003 "Servovalve flow property", Fig. 3). Its default (the issue's
reference set; Fig. 3 is not numeric) is linear to 10 % and
``Q₀ = Q_nl sgn(x)(u − 0.15 ((u − 0.1)/0.9)²)``, ``u = |x|``, above, 85 % of ``Q_nl``
at full opening. ``Q_nl`` is the valve's no-load flow at full opening under the supply
pressure: the rated flow at a 1000 psi drop scaled by ``√(P_s / 1000 psi)``.

Optionally the flow scatters about the curve (003 Fig. 3's grey dots): ``Q_L`` is
multiplied by ``1 + σ n_k`` with a zero-mean normal draw ``n_k`` per sample (counter
based, :func:`hybridlab.plants.sensors.standard_normal`).

Within one sample the command voltage is held (the DSP's D/A) and the equations are
integrated by ``substeps`` classical RK4 steps; the frame's hysteretic state is committed
after each substep.

Three setups of the same hardware (``mode``):

- ``"force"``: EFT, the actuator on the frame (above);
- ``"stroke"``: displacement control with the actuator detached (003 "Servovalve flow
  property"): ``e = V_cmd − g_x x``, ``P_L = 0``, the piston moves at ``ẋ = Q_L / A``;
- ``"blocked"``: displacement control with the main stage unpressurised and the piston
  at its neutral position (003 "Servo valve response delay"): ``e = V_cmd`` and only the
  valve moves.

The linearisation about rest (:meth:`ServoHydraulics.flow_gain` etc.) is what
:mod:`hybridlab.analysis.eft` uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import channels, offsets, width
from hybridlab.plants.sensors import standard_normal
from hybridlab.plants.transfer_kind import transfer
from hybridlab.runge_kutta import rk4_advance, rk4_points

PSI = 6894.757293168
"""One psi (Pa)."""
SPOOL_POINTS = np.linspace(-1.0, 1.0, 21)
"""Spool openings of the 21 control points of the flow curve (fractions of full opening)."""


def reference_flow_curve() -> np.ndarray:
    """The reference no-load flow curve ``Q₀/Q_nl`` at :data:`SPOOL_POINTS` (issue set):
    linear to 10 %, then ``sgn(x)(u − 0.15((u − 0.1)/0.9)²)``."""
    u = np.abs(SPOOL_POINTS)
    shape = np.where(u <= 0.1, u, u - 0.15 * ((u - 0.1) / 0.9) ** 2)
    return np.sign(SPOOL_POINTS) * shape


@dataclass(frozen=True)
class ServoHydraulics:
    """Parameters of the servo-system (SI); the defaults are the reference set.

    Which values are 003's and which are defaults is listed in ``docs/eft.md``.

    Parameters
    ----------
    piston_area
        ``A`` (m²); default 156 kN / 3000 psi.
    supply_pressure
        ``P_s`` (Pa); 003: 20 MPa.
    rated_flow
        Valve rating at a 1000 psi drop (m³/s); 003: 341 l/min.
    valve_gain
        ``K_s`` (spool fraction per volt); 003: 0.1 /V.
    valve_frequency
        ``ω_v/2π`` (Hz); 003: 57.5 Hz.
    valve_damping
        ``ζ_v``; 003: 0.8.
    p_gain
        ``G_p`` (V/V); 003: 1.
    d_gain
        ``G_d`` (s); 003: "a fraction of a ms", default 0.
    bulk_modulus
        ``β`` of the oil (Pa); default 689 MPa.
    oil_volume
        ``V_t`` (m³); default 1.92 l (the swept volume of ±5 in).
    leakage
        ``C_l`` (m³/(s·Pa)); default 5e-11.
    load_cell_full_scale
        Force read as 10 V (N); default 156 kN.
    stroke_full_scale
        Stroke read as 10 V in displacement control (m); default 5 in.
    flow_curve
        ``Q₀/Q_nl`` at :data:`SPOOL_POINTS` (21 values).
    flow_scatter
        ``σ`` of the zero-mean scatter of the flow about the curve (fraction).
    scatter_seed
        Seed of the scatter's normal sequence.
    substeps
        RK4 steps per sample.
    """

    piston_area: float = 156e3 / (3000 * PSI)
    supply_pressure: float = 20e6
    rated_flow: float = 341e-3 / 60
    valve_gain: float = 0.1
    valve_frequency: float = 57.5
    valve_damping: float = 0.8
    p_gain: float = 1.0
    d_gain: float = 0.0
    bulk_modulus: float = 689e6
    oil_volume: float = 1.92e-3
    leakage: float = 5e-11
    load_cell_full_scale: float = 156e3
    stroke_full_scale: float = 5 * 0.0254
    flow_curve: tuple[float, ...] = field(default_factory=lambda: tuple(reference_flow_curve()))
    flow_scatter: float = 0.0
    scatter_seed: int = 0
    substeps: int = 8

    def __post_init__(self) -> None:
        positive = (
            "piston_area", "supply_pressure", "rated_flow", "valve_gain", "valve_frequency",
            "valve_damping", "bulk_modulus", "oil_volume", "load_cell_full_scale",
            "stroke_full_scale",
        )  # fmt: skip
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(name, value, "a positive value")
        for name in ("p_gain", "d_gain", "leakage", "flow_scatter"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(name, value, "a value of 0 or more")
        curve = np.asarray(self.flow_curve, dtype=float)
        if curve.shape != (21,) or not np.all(np.diff(curve) > 0) or curve[10] != 0.0:
            raise ConfigError(
                "flow_curve", list(curve), "21 increasing flows at -100 %…100 % spool, 0 at 0 %"
            )
        if not 1 <= self.substeps <= 1000:
            raise ConfigError("substeps", self.substeps, "a whole number from 1 to 1000")

    def with_(self, **changes: Any) -> ServoHydraulics:
        """A copy with some values changed."""
        return replace(self, **changes)

    @property
    def no_load_flow(self) -> float:
        """``Q_nl`` (m³/s): the rated flow scaled to a drop of ``P_s``."""
        return self.rated_flow * math.sqrt(self.supply_pressure / (1000 * PSI))

    @property
    def load_cell_gain(self) -> float:
        """``g_lc`` (V/N)."""
        return 10.0 / self.load_cell_full_scale

    @property
    def flow_gain(self) -> float:
        """``K_q = dQ₀/dx_v`` at rest (m³/s per unit spool): the slope of the first segment."""
        return self.no_load_flow * (self.flow_curve[11] - self.flow_curve[10]) / 0.1

    @property
    def force_flow_gain(self) -> float:
        """``K_f = G_p g_lc K_s K_q`` (m³/s per N of force error) at low frequency."""
        return self.p_gain * self.load_cell_gain * self.valve_gain * self.flow_gain

    @property
    def natural_velocity_damping(self) -> float:
        """``c_nat = A / (K_f + C_l/A)`` (N·s/m): the damping of the natural velocity
        feedback (F = g F_c − c_nat ẋ at low frequency, valve and oil dynamics neglected)."""
        a = self.piston_area
        return a / (self.force_flow_gain + self.leakage / a)

    @property
    def valve_delay(self) -> float:
        """Low-frequency delay of Eq. (4), ``2ζ_v/ω_v`` (s): 4.43 ms for 003's valve."""
        return 2 * self.valve_damping / (2 * np.pi * self.valve_frequency)

    @property
    def hydraulic_stiffness(self) -> float:
        """``4 β A² / V_t`` (N/m): the oil column's stiffness."""
        return 4 * self.bulk_modulus * self.piston_area**2 / self.oil_volume


MODES = {"force": 0, "stroke": 1, "blocked": 2}
FORCE_ACTUATOR_FIELDS = (
    ("mode", "1"), ("dt", "s"), ("substeps", "1"), ("area", "m^2"),
    ("supply_pressure", "Pa"), ("no_load_flow", "m^3/s"), ("valve_gain", "1/V"),
    ("valve_omega", "rad/s"), ("valve_damping", "1"), ("p_gain", "V/V"), ("d_gain", "s"),
    ("bulk_modulus", "Pa"), ("oil_volume", "m^3"), ("leakage", "m^3/(s·Pa)"),
    ("load_cell_gain", "V/N"), ("stroke_gain", "V/m"), ("mass", "kg"),
    ("flow_scatter", "1"), ("scatter_seed", "1"), ("flow_curve", "1", SPOOL_POINTS.size),
)  # fmt: skip
"""The row of :func:`force_actuator_step`: the mode (:data:`MODES`), the sample, the
servo-system's parameters, then the 21 points of the flow curve ``Q₀/Q_nl``."""
H = offsets(FORCE_ACTUATOR_FIELDS)
"""Indices of the :data:`FORCE_ACTUATOR_FIELDS` in a row (``p[H.area]``)."""
PARAMETER_SIZE = width(FORCE_ACTUATOR_FIELDS)
MOTION = (
    ("x", "m"), ("v", "m/s"), ("pressure", "Pa"), ("spool", "1"), ("spool_rate", "1/s"),
)  # fmt: skip
"""``y``, what RK4 integrates: the frame's ``x``, ``ẋ``, the load pressure ``P_L``, the
spool opening ``x_v`` and its rate."""
Y = offsets(MOTION)
"""Indices of the :data:`MOTION` values in ``y`` (``y[Y.spool]``)."""
STATE_SIZE = width(MOTION)
FORCE_ACTUATOR_STATE = (
    ("y", "SI", STATE_SIZE), ("k1", "SI", STATE_SIZE), ("k2", "SI", STATE_SIZE),
    ("k3", "SI", STATE_SIZE), ("k4", "SI", STATE_SIZE), ("point", "SI", STATE_SIZE),
)  # fmt: skip
"""The state: ``y`` (:data:`MOTION`), then the RK4 slopes and the point at which a stage
evaluates them, kept in the state so that a tick allocates nothing."""
Q = offsets(FORCE_ACTUATOR_STATE)
"""Indices of the :data:`FORCE_ACTUATOR_STATE` blocks (``s[Q.k1 : Q.k2]``)."""

FORCE_ACTUATOR_TRUTH = (
    ("frame_displacement", "m"), ("frame_velocity", "m/s"), ("frame_acceleration", "m/s^2"),
    ("applied_force", "N"), ("spool_opening", ""), ("load_pressure", "Pa"),
    ("valve_command", "V"),
)  # fmt: skip
"""The truth of :func:`force_actuator_step`, in slot order."""
ACTUATOR_TRUTH = channels(FORCE_ACTUATOR_TRUTH)
T = offsets(FORCE_ACTUATOR_TRUTH)
"""Indices of the :data:`FORCE_ACTUATOR_TRUTH` in the truth."""


@njit(cache=True)
def no_load_flow(p: np.ndarray, xv: float) -> float:
    """``Q₀(x_v)`` (m³/s): linear interpolation of the 21-point curve, ``|x_v| ≤ 1``."""
    u = min(max(xv, -1.0), 1.0)
    pos = (u + 1.0) * 10.0
    i = min(int(pos), 19)
    w = pos - i
    c = H.flow_curve + i
    return p[H.no_load_flow] * (p[c] * (1.0 - w) + p[c + 1] * w)


@njit(cache=True)
def valve_flow(p: np.ndarray, xv: float, pl: float) -> float:
    """``Q_L = Q₀(x_v) √(1 − sgn(x_v) P_L / P_s)`` (m³/s), 003 Eq. (5); no flow against a
    load pressure above the supply."""
    if xv == 0.0:
        return 0.0
    sgn = 1.0 if xv > 0.0 else -1.0
    return no_load_flow(p, xv) * math.sqrt(max(0.0, 1.0 - sgn * pl / p[H.supply_pressure]))


@njit(cache=True)
def _derivatives(
    p: np.ndarray, y: np.ndarray, dy: np.ndarray, volts: float, scatter: float,
    kind: int, sp: np.ndarray, ss: np.ndarray,
) -> None:  # fmt: skip
    """``dy/dt`` of ``y`` (:data:`MOTION`) with the command ``volts`` held."""
    mode = int(p[H.mode])
    a, wv, zv = p[H.area], p[H.valve_omega], p[H.valve_damping]
    x, v, pl, spool_rate = y[Y.x], y[Y.v], y[Y.pressure], y[Y.spool_rate]
    xv = min(max(y[Y.spool], -1.0), 1.0)
    q = valve_flow(p, xv, pl) * scatter
    de = 0.0
    if mode == 0:
        pdot = 4.0 * p[H.bulk_modulus] / p[H.oil_volume] * (q - a * v - p[H.leakage] * pl)
        e = volts - p[H.load_cell_gain] * a * pl
        de = -p[H.load_cell_gain] * a * pdot
        dy[Y.x] = v
        dy[Y.v] = (a * pl - specimen_force(kind, sp, ss, x, v, 0.0)) / p[H.mass]
        dy[Y.pressure] = pdot
    elif mode == 1:
        e = volts - p[H.stroke_gain] * x
        dy[Y.x] = q / a
        dy[Y.v] = 0.0
        dy[Y.pressure] = 0.0
    else:
        e = volts
        dy[Y.x] = 0.0
        dy[Y.v] = 0.0
        dy[Y.pressure] = 0.0
    u = p[H.p_gain] * e + p[H.d_gain] * de
    dy[Y.spool] = spool_rate
    dy[Y.spool_rate] = wv * wv * (p[H.valve_gain] * u - y[Y.spool]) - 2.0 * zv * wv * spool_rate


@njit(cache=True)
def force_actuator_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the actuator (and the frame) under the held command voltage.

    ``s``: :data:`FORCE_ACTUATOR_STATE`; ``truth`` gets :data:`FORCE_ACTUATOR_TRUTH` at the
    end.
    """
    n = int(p[H.substeps])
    h = p[H.dt] / n
    volts = command[0]
    scatter = 1.0
    if p[H.flow_scatter] > 0.0:
        scatter = 1.0 + p[H.flow_scatter] * standard_normal(int(p[H.scatter_seed]), k)
    y = s[Q.y : Q.k1]
    k1, k2, k3, k4 = s[Q.k1 : Q.k2], s[Q.k2 : Q.k3], s[Q.k3 : Q.k4], s[Q.k4 : Q.point]
    tmp = s[Q.point : Q.point + STATE_SIZE]
    for _ in range(n):
        _derivatives(p, y, k1, volts, scatter, kind, sp, ss)
        rk4_points(y, k1, 0, h, tmp)
        _derivatives(p, tmp, k2, volts, scatter, kind, sp, ss)
        rk4_points(y, k2, 1, h, tmp)
        _derivatives(p, tmp, k3, volts, scatter, kind, sp, ss)
        rk4_points(y, k3, 2, h, tmp)
        _derivatives(p, tmp, k4, volts, scatter, kind, sp, ss)
        rk4_advance(y, k1, k2, k3, k4, h)
        if y[Y.spool] > 1.0 or y[Y.spool] < -1.0:  # the spool stops at ±100 %
            y[Y.spool] = min(max(y[Y.spool], -1.0), 1.0)
            y[Y.spool_rate] = 0.0
        if int(p[H.mode]) == 0:
            specimen_commit(kind, sp, ss, y[Y.x], y[Y.v], 0.0, h)
    _derivatives(p, y, k1, volts, scatter, kind, sp, ss)
    truth[T.frame_displacement] = y[Y.x]
    truth[T.frame_velocity] = y[Y.v] if int(p[H.mode]) == 0 else k1[Y.x]
    truth[T.frame_acceleration] = k1[Y.v]
    truth[T.applied_force] = p[H.area] * y[Y.pressure]
    truth[T.spool_opening] = y[Y.spool]
    truth[T.load_pressure] = y[Y.pressure]
    truth[T.valve_command] = volts


@transfer(
    "force_actuator",
    FORCE_ACTUATOR_FIELDS,
    state_size=width(FORCE_ACTUATOR_STATE),
    step=force_actuator_step,
)
class ForceActuator:
    """The servo-hydraulic actuator as a transfer system (module docstring).

    Parameters
    ----------
    hydraulics
        The servo-system.
    dt
        Sample time (s), the DSP's.
    mass
        The frame's mass the actuator pushes (kg; mode ``"force"``).
    mode
        ``"force"``, ``"stroke"`` or ``"blocked"``.
    """

    limit_kinds: ClassVar[dict[str, str]] = {
        "actuator_stroke": "length",
        "actuator_force": "force",
    }
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {
        "mts_244_52": {"actuator_stroke": 5 * 0.0254, "actuator_force": 156e3}
    }
    controller_default: dict | None = None

    def __init__(
        self, hydraulics: ServoHydraulics, dt: float, mass: float = 0.0, mode: str = "force"
    ) -> None:
        if mode not in MODES:
            raise ConfigError("mode", mode, "one of " + ", ".join(MODES))
        if mode == "force" and not mass > 0:
            raise ConfigError("mass", mass, "a positive frame mass")
        self.hydraulics = hydraulics
        self.dt = dt
        self.mass = mass
        self.mode = mode
        command = "force_command" if mode == "force" else "stroke_command"
        self.command_channels = (Channel(f"{command}_voltage", "V"),)
        self.truth_channels = ACTUATOR_TRUTH
        self.title = {
            "force": "servo-hydraulic actuator in force control on the frame (EFT)",
            "stroke": "servo-hydraulic actuator in stroke control, detached",
            "blocked": "servovalve with the piston blocked at neutral",
        }[mode]

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits ``actuator_stroke`` (m) and ``actuator_force`` (N)."""
        known = {
            "actuator_stroke": ("frame_displacement", "mm", 1e3),
            "actuator_force": ("applied_force", "kN", 1e-3),
        }
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """The packed parameter vector of :func:`force_actuator_step`, per member."""
        h = self.hydraulics
        row = np.zeros(PARAMETER_SIZE)
        row[: H.flow_curve] = (
            MODES[self.mode], self.dt, h.substeps, h.piston_area, h.supply_pressure,
            h.no_load_flow, h.valve_gain, 2 * np.pi * h.valve_frequency, h.valve_damping,
            h.p_gain, h.d_gain, h.bulk_modulus, h.oil_volume, h.leakage, h.load_cell_gain,
            10.0 / h.stroke_full_scale, self.mass, h.flow_scatter, h.scatter_seed,
        )  # fmt: skip
        row[H.flow_curve :] = h.flow_curve
        return np.tile(row, (batch, 1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Nothing to report after a run."""
        return []
