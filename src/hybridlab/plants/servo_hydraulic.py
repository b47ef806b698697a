"""Servo-hydraulic actuators in displacement control, with the specimen they load.

Two forms, both with an inner displacement loop closed on the true piston position ``x``
and both carrying the moving mass ``m_e`` of the rod and specimen, so that the specimen's
motion acts back on the actuator (control–structure interaction, Dyke et al. 1995).

**Linear (the RTHS benchmark's control plant,** Silva et al. 2020, restated in
``../shared/benchmarks/rths_benchmark.md`` "Control plant")::

    e = g u − x
    q̈ = a₁β₀ e − β₁ q̇ − β₂ q                          (servo-valve, 2nd order)
    ḟ = q − a₂ ẋ − a₃ f                                 (actuator, 1st order with the CSI term)
    m_e ẍ = f − f_s(x, ẋ)                               (specimen coupling)

with ``u`` the command (m), ``f`` the actuator force (N) and ``f_s`` the specimen's
restoring force (for the benchmark ``k_e x + c_e ẋ``). From ``u`` to ``x`` with
``f_s = k_e x + c_e ẋ`` this is the benchmark's transfer function

    G(s) = g a₁β₀ / [(s² + β₁s + β₂)((s + a₃)(m_e s² + c_e s + k_e) + a₂ s) + a₁β₀]

(DC gain ``g·K/(1+K)``, ``K = a₁β₀/(β₂ a₃ k_e)``: 1.0075 with the nominal values).

**Nonlinear** (servo-valve spool dynamics, the square-root orifice flow with load-pressure
dependence of 003 Eq. (5), oil-column compressibility and leakage)::

    v = k_p (g u − x)                                     (inner P loop, V)
    ẍ_v = ω_v² (K_s v − x_v) − 2ζ_v ω_v ẋ_v              (spool, 003 Eq. (4))
    Q_L = K_v x_v √(1 − sgn(x_v) P_L/P_s)                (orifice flow, 003 Eq. (5))
    Ṗ_L = (4β_e/V_t) (Q_L − A ẋ − C_l P_L)               (oil column, leakage C_l)
    m_e ẍ = A P_L − f_s(x, ẋ)

Beyond the supply pressure the root is taken with its sign (the flow reverses) and it is
continued linearly in a narrow band about ``P_L = P_s`` (:func:`_signed_root`). At small
load pressure it is the linear form with ``β₂ = ω_v²``, ``β₁ = 2ζ_vω_v``,
``a₂ = 4β_eA²/V_t``, ``a₃ = 4β_eC_l/V_t``, ``a₁β₀ = (4β_eA/V_t) K_v K_s k_p ω_v²``;
:meth:`NonlinearServoHydraulicActuator.equivalent_to` builds it so.

Both are integrated by classical RK4 over ``substeps`` equal parts of each sample with the
command held (the D/A's zero-order hold). The load cell reads the actuator force ``f``
(``A P_L``), which is the specimen's restoring force plus its inertia force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import channels, offsets, width
from hybridlab.plants.transfer_kind import transfer
from hybridlab.runge_kutta import rk4_advance, rk4_points

SERVO_TRUTH_FIELDS = (
    ("actuator_displacement", "m"), ("actuator_velocity", "m/s"), ("specimen_force", "N"),
)  # fmt: skip
"""The truth of both forms: piston displacement and velocity, load-cell force."""
SERVO_TRUTH = channels(SERVO_TRUTH_FIELDS)
TRUTH = offsets(SERVO_TRUTH_FIELDS)
"""Indices of the :data:`SERVO_TRUTH_FIELDS` in the truth."""

BENCHMARK_NOISE = {"actuator_displacement": 1.6e-5, "specimen_force": 2.18}
"""Standard deviation of the benchmark's measurement noise (m, N): ``√(cov·f_s)`` of the
band-limited white noise with covariances 6.25e-14 and 1.16e-3 at 4096 Hz
(``rths_benchmark.md`` "Interface")."""


def _positive(name: str, value: float | np.ndarray) -> None:
    arr = np.asarray(value, dtype=float)
    if not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise ConfigError(name, value, "a positive value")


_SAMPLE = (("dt", "s"), ("substeps", "1"))
LINEAR_FIELDS = (
    *_SAMPLE,
    ("a1_beta0", "N/(m·s^3)"), ("a2", "N/m"), ("a3", "1/s"), ("beta1", "1/s"),
    ("beta2", "1/s^2"), ("gain", "1"), ("moving_mass", "kg"),
)  # fmt: skip
"""The row of the linear form: the sample, then its parameters in declaration order."""
NONLINEAR_FIELDS = (
    *_SAMPLE,
    ("kp", "V/m"), ("valve_gain", "m/V"), ("valve_frequency", "rad/s"),
    ("valve_damping", "1"), ("flow_gain", "m^2/s"), ("supply_pressure", "Pa"),
    ("area", "m^2"), ("bulk_modulus", "Pa"), ("volume", "m^3"),
    ("leakage", "m^3/(s·Pa)"), ("gain", "1"), ("moving_mass", "kg"),
)  # fmt: skip
"""The row of the nonlinear form."""
S, L, N = offsets(_SAMPLE), offsets(LINEAR_FIELDS), offsets(NONLINEAR_FIELDS)
"""Indices of the sample's, the linear and the nonlinear form's fields in a row."""
MOTION = (
    ("valve", "SI"), ("valve_rate", "SI"), ("force", "SI"),
    ("displacement", "m"), ("velocity", "m/s"),
)  # fmt: skip
"""``z``, what both forms integrate: the valve's state and its rate (``q``, ``q̇`` of the
linear form; the spool's ``x_v``, ``ẋ_v``), the force state (``f``, N; ``P_L``, Pa), the
piston's ``x`` and ``ẋ``."""
Z = offsets(MOTION)
"""Indices of the :data:`MOTION` values in ``z`` (``z[Z.velocity]``)."""
Z_SIZE = width(MOTION)
SERVO_STATE = (
    ("z", "SI", Z_SIZE), ("k1", "SI", Z_SIZE), ("k2", "SI", Z_SIZE), ("k3", "SI", Z_SIZE),
    ("k4", "SI", Z_SIZE), ("point", "SI", Z_SIZE),
)  # fmt: skip
"""The state of both forms: ``z`` (:data:`MOTION`), then the RK4 slopes and the point at
which a stage evaluates them."""
Q = offsets(SERVO_STATE)
"""Indices of the :data:`SERVO_STATE` blocks (``s[Q.k1 : Q.k2]``)."""
STATE_SIZE = width(SERVO_STATE)


@njit(cache=True)
def servo_linear_step(
    k: int, p: np.ndarray, s: np.ndarray, specimen: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the linear form (:func:`servo_hydraulic_step`)."""
    servo_hydraulic_step(0, p, s, specimen, sp, ss, command, truth)


@njit(cache=True)
def servo_nonlinear_step(
    k: int, p: np.ndarray, s: np.ndarray, specimen: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the nonlinear form (:func:`servo_hydraulic_step`)."""
    servo_hydraulic_step(1, p, s, specimen, sp, ss, command, truth)


class _Actuator:
    """What both forms share: channels, limits, the packed parameters."""

    limit_kinds: ClassVar[dict[str, str]] = {
        "actuator_stroke": "length",
        "actuator_force": "force",
    }
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {
        "benchmark": {"actuator_force": 8900.0},
    }
    """``benchmark``: the benchmark actuator's force capacity, 8900 N."""
    controller_default: dict | None = None
    command_channels = (Channel("actuator_displacement_command", "m"),)
    truth_channels = SERVO_TRUTH
    _skip: ClassVar[tuple[str, ...]] = ("dt", "substeps")

    dt: float
    substeps: int

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits: ``actuator_stroke`` (m) and ``actuator_force`` (N)."""
        known = {
            "actuator_stroke": ("actuator_displacement", "mm", 1e3),
            "actuator_force": ("specimen_force", "kN", 1e-3),
        }
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """``[dt, substeps, model parameters in declaration order]`` per member."""
        values = [self.dt, float(self.substeps)]
        values += [getattr(self, f.name) for f in fields(self) if f.name not in self._skip]  # type: ignore[arg-type]
        cols = [np.broadcast_to(np.asarray(v, dtype=float), (batch,)) for v in values]
        return np.ascontiguousarray(np.stack(cols, axis=1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """The actuator reports nothing of its own (force capacity is a limit)."""
        return []


@transfer("servo_hydraulic", LINEAR_FIELDS, state_size=STATE_SIZE, step=servo_linear_step)
@dataclass
class ServoHydraulicActuator(_Actuator):
    """The linear benchmark actuator (module docstring), SI units throughout.

    Parameters
    ----------
    dt
        Sample time (s).
    a1_beta0
        Servo-valve gain ``a₁β₀`` (N/(m·s²)·… as the benchmark gives it, 2.1283e13).
    a2
        Control–structure interaction gain ``a₂`` (N·s/m, 4.2297e6).
    a3
        Actuator pole ``a₃`` (1/s, 3.3).
    beta1, beta2
        Servo-valve denominator ``s² + β₁ s + β₂`` (1/s, 1/s²; 425 and 9.9976e4).
    gain
        Inner-loop command gain ``g`` (–, 1.0261).
    moving_mass
        ``m_e`` (kg), rod and specimen mass (29.13 kg).
    substeps
        RK4 steps per sample.
    """

    dt: float
    a1_beta0: float | np.ndarray = 2.1283e13
    a2: float | np.ndarray = 4.2297e6
    a3: float | np.ndarray = 3.3
    beta1: float | np.ndarray = 425.0
    beta2: float | np.ndarray = 9.9976e4
    gain: float | np.ndarray = 1.0261
    moving_mass: float | np.ndarray = 29.13
    substeps: int = 1

    title = "servo-hydraulic actuator (RTHS benchmark linear form)"
    kind: ClassVar[int] = 0

    def __post_init__(self) -> None:
        for name in ("dt", "a1_beta0", "a2", "beta1", "beta2", "gain", "moving_mass"):
            _positive(name, getattr(self, name))
        if not np.all(np.asarray(self.a3) >= 0):
            raise ConfigError("a3", self.a3, "a pole of 0 1/s or more")
        if self.substeps < 1:
            raise ConfigError("substeps", self.substeps, "at least one RK4 step per sample")

    def transfer_function(self, stiffness: float, damping: float) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` of ``x/u`` with a linear specimen ``k_e x + c_e ẋ`` (module
        docstring), polynomial coefficients in descending powers of ``s``."""
        servo = np.array([1.0, float(self.beta1), float(self.beta2)])
        spec = np.array([float(self.moving_mass), damping, stiffness])
        act = np.polyadd(np.polymul([1.0, float(self.a3)], spec), [float(self.a2), 0.0])
        den = np.polyadd(np.polymul(servo, act), [float(self.a1_beta0)])
        return np.array([float(self.gain) * float(self.a1_beta0)]), den


@transfer(
    "servo_hydraulic_nonlinear",
    NONLINEAR_FIELDS,
    state_size=STATE_SIZE,
    step=servo_nonlinear_step,
)
@dataclass
class NonlinearServoHydraulicActuator(_Actuator):
    """The nonlinear actuator (module docstring), SI units throughout. The defaults are
    the small-load equivalent of the benchmark's nominal linear form with a 10 cm² piston,
    oil of 690 MPa and a 20.7 MPa supply (:meth:`equivalent_to`, to four digits).

    Parameters
    ----------
    dt
        Sample time (s).
    kp
        Inner-loop proportional gain ``k_p`` (V/m).
    valve_gain
        ``K_s`` (m of spool per V).
    valve_frequency, valve_damping
        ``ω_v`` (rad/s) and ``ζ_v`` (–) of the spool, 003 Eq. (4).
    flow_gain
        No-load flow gain ``K_v`` (m³/s per m of spool), 003 Eq. (5).
    supply_pressure
        ``P_s`` (Pa).
    area
        Piston area ``A`` (m²).
    bulk_modulus
        Oil bulk modulus ``β_e`` (Pa).
    volume
        Total oil volume ``V_t`` (m³).
    leakage
        Leakage coefficient ``C_l`` (m³/(s·Pa)).
    gain
        Command gain ``g`` (–).
    moving_mass
        ``m_e`` (kg).
    substeps
        RK4 steps per sample.
    """

    dt: float
    kp: float | np.ndarray = 1.0
    valve_gain: float | np.ndarray = 1.0
    valve_frequency: float | np.ndarray = 316.19
    valve_damping: float | np.ndarray = 0.6721
    flow_gain: float | np.ndarray = 0.05033
    supply_pressure: float | np.ndarray = 20.7e6
    area: float | np.ndarray = 1.0e-3
    bulk_modulus: float | np.ndarray = 6.9e8
    volume: float | np.ndarray = 6.5253e-4
    leakage: float | np.ndarray = 7.802e-13
    gain: float | np.ndarray = 1.0261
    moving_mass: float | np.ndarray = 29.13
    substeps: int = 2

    title = "servo-hydraulic actuator (nonlinear flow, oil column)"
    kind: ClassVar[int] = 1

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name not in ("substeps", "leakage"):
                _positive(f.name, getattr(self, f.name))
        if not np.all(np.asarray(self.leakage) >= 0):
            raise ConfigError("leakage", self.leakage, "a leakage coefficient of 0 or more")
        if self.substeps < 1:
            raise ConfigError("substeps", self.substeps, "at least one RK4 step per sample")

    @classmethod
    def equivalent_to(
        cls,
        linear: ServoHydraulicActuator,
        area: float = 1.0e-3,
        bulk_modulus: float = 6.9e8,
        supply_pressure: float = 20.7e6,
        substeps: int = 2,
    ) -> NonlinearServoHydraulicActuator:
        """The nonlinear actuator whose small-load linearisation is ``linear``
        (module docstring; ``k_p = K_s = 1``)."""
        oil = float(linear.a2) / area**2  # 4β_e/V_t = a₂/A²
        return cls(
            dt=linear.dt,
            valve_frequency=math.sqrt(float(linear.beta2)),
            valve_damping=float(linear.beta1) / (2.0 * math.sqrt(float(linear.beta2))),
            flow_gain=float(linear.a1_beta0) / (oil * area * float(linear.beta2)),
            supply_pressure=supply_pressure,
            area=area,
            bulk_modulus=bulk_modulus,
            volume=4.0 * bulk_modulus / oil,
            leakage=float(linear.a3) / oil,
            gain=float(linear.gain),
            moving_mass=float(linear.moving_mass),
            substeps=substeps,
        )


ROOT_LINEAR = 1e-4
"""Below this ``|1 − sgn(x_v) P_L/P_s|`` the orifice root is continued linearly."""


@njit(cache=True)
def _signed_root(r: float) -> float:
    """``sgn(r)√|r|``, continued linearly (slope ``1/√ε``) for ``|r| < ε``: beyond the
    supply pressure the flow reverses, and the root's infinite slope at ``P_L = P_s``
    would make the oil column infinitely stiff there (ε = :data:`ROOT_LINEAR`)."""
    if abs(r) < ROOT_LINEAR:
        return r / math.sqrt(ROOT_LINEAR)
    return math.copysign(math.sqrt(abs(r)), r)


@njit(cache=True)
def _derivative(
    kind: int, p: np.ndarray, z: np.ndarray, u: float,
    specimen: int, sp: np.ndarray, ss: np.ndarray, dz: np.ndarray,
) -> float:  # fmt: skip
    """``ż`` of ``z`` (:data:`MOTION`); returns the actuator force."""
    x, v = z[Z.displacement], z[Z.velocity]
    valve, rate = z[Z.valve], z[Z.valve_rate]
    fs = specimen_force(specimen, sp, ss, x, v, 0.0)
    if kind == 0:
        a1b0, a2, a3 = p[L.a1_beta0], p[L.a2], p[L.a3]
        b1, b2, g, me = p[L.beta1], p[L.beta2], p[L.gain], p[L.moving_mass]
        dz[Z.valve] = rate
        dz[Z.valve_rate] = a1b0 * (g * u - x) - b1 * rate - b2 * valve
        dz[Z.force] = valve - a2 * v - a3 * z[Z.force]
        force = z[Z.force]
    else:
        kp, ks, wv, zv = p[N.kp], p[N.valve_gain], p[N.valve_frequency], p[N.valve_damping]
        kv, ps, area, be = p[N.flow_gain], p[N.supply_pressure], p[N.area], p[N.bulk_modulus]
        vt, cl, g, me = p[N.volume], p[N.leakage], p[N.gain], p[N.moving_mass]
        dz[Z.valve] = rate
        dz[Z.valve_rate] = wv * wv * (ks * kp * (g * u - x) - valve) - 2.0 * zv * wv * rate
        pl = z[Z.force]
        ratio = 1.0 - (pl / ps if valve >= 0.0 else -pl / ps)
        flow = kv * valve * _signed_root(ratio)
        dz[Z.force] = 4.0 * be / vt * (flow - area * v - cl * pl)
        force = area * pl
    dz[Z.displacement] = v
    dz[Z.velocity] = (force - fs) / me
    return force


@njit(cache=True)
def servo_hydraulic_step(
    kind: int, p: np.ndarray, s: np.ndarray, specimen: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the actuator form ``kind`` (0 linear, 1 nonlinear) with the command
    held: ``substeps`` RK4 steps of the module docstring's equations; then the specimen's
    internal state is committed and ``truth = [x, ẋ, f]`` written."""
    n_sub = int(p[S.substeps])
    h = p[S.dt] / n_sub
    u = command[0]
    y = s[Q.z : Q.k1]
    k1, k2, k3, k4, z = (
        s[Q.k1 : Q.k2],
        s[Q.k2 : Q.k3],
        s[Q.k3 : Q.k4],
        s[Q.k4 : Q.point],
        s[Q.point :],
    )
    for _ in range(n_sub):
        _derivative(kind, p, y, u, specimen, sp, ss, k1)
        rk4_points(y, k1, 0, h, z)
        _derivative(kind, p, z, u, specimen, sp, ss, k2)
        rk4_points(y, k2, 1, h, z)
        _derivative(kind, p, z, u, specimen, sp, ss, k3)
        rk4_points(y, k3, 2, h, z)
        _derivative(kind, p, z, u, specimen, sp, ss, k4)
        rk4_advance(y, k1, k2, k3, k4, h)
    force = y[Z.force] if kind == 0 else p[N.area] * y[Z.force]
    specimen_commit(specimen, sp, ss, y[Z.displacement], y[Z.velocity], 0.0, p[S.dt])
    truth[TRUTH.actuator_displacement] = y[Z.displacement]
    truth[TRUTH.actuator_velocity] = y[Z.velocity]
    truth[TRUTH.specimen_force] = force
