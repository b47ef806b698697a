"""The IFDL test rig: a concrete slab on rubber bearings driven by an inertia shaker.

000 §2.2–2.4 and §3.4.1 Eq. (3.2)–(3.3). The slab (mass ``m_s``, stiffness ``k_s``,
damping ``c_s``; Table 4.1) carries the specimen between itself and the reaction wall, so
the specimen stroke is the slab displacement ``x_s``. The shaker mass ``m_e`` (Table 2.7)
moves relative to the slab by ``x_e``; the motor force ``f`` accelerates it and reacts on
the slab::

    m_s ẍ_s + c_s ẋ_s + k_s x_s + f_D = −f          (3.3a)
    m_e (ẍ_s + ẍ_e) = f                              (3.3b)

Two ways of driving it are modelled:

- :meth:`IFDLRig.step_force` — the motor force is prescribed (an *ideal* transfer system:
  the commanded force reaches the slab, 000 §5.4 and §3.5);
- :meth:`IFDLRig.step_shaker_acceleration` — the shaker's relative motion is prescribed
  (a velocity-mode servo shaker, 000 §2.4.2); the slab then obeys
  ``(m_s + m_e) ẍ_s + c_s ẋ_s + k_s x_s + f_D = −m_e ẍ_e`` and the motor force follows
  from (3.3b).

Both integrate the slab with classical RK4 over one sample with the input held, the
specimen force evaluated at every stage (the specimen is physical, hence continuous).

:class:`IFDLRig` is the transfer system as a compiled part of a virtual lab
(:mod:`hybridlab.plants.virtual_lab`): with ``shaker=None`` the motor force is commanded
directly (the ideal transfer system of 000 §5.4, optionally delayed by ``δt``, §3.5
Eq. (3.11)); with a :class:`~hybridlab.plants.shaker.VelocityModeShaker` the command is
the servo voltage and the motor force saturates at ``motor_force`` (000 Table 5.1).

The ideal drive may carry a stroke-centring loop (``washout``, corner frequency ``f_w``,
``ω_w = 2π f_w``). 000's law (Eq. 3.6) gives the shaker no restoring force, so any mean
imbalance of the commanded force ``f_c`` integrates twice into the shaker's relative
displacement and drifts without bound (an inertial shaker cannot hold a static force, such
as the bearings' reaction to a residual slab offset). The drive subtracts a centring force
on the shaker's own relative displacement, ``f = f_c − m_e C(s) x_e``, with the low-pass

    C(s) = ω_w³ (4 s + ω_w) / (s² + 4 ω_w s + 6 ω_w²),

so that Eq. (3.3b) becomes ``(s² + C(s)) x_e = u`` with ``u = f_c/m_e − ẍ_s``: four poles
at ``−ω_w`` and ``x_e = H(s) · u/s²`` with the washout

    H(s) = s² (s² + 4 ω_w s + 6 ω_w²) / (s + ω_w)⁴.

In the band, ``H − 1 ≈ −4 (ω_w/s)³``: the force the slab sees (and thus its replication of
the structure, Eq. 3.6) changes by about ``4 (ω_w/ω)³`` of the shaker's inertia force at
``ω``; below ``f_w`` the slab no longer follows (docs/ifdl.md "Stroke centring"). A constant
imbalance ``u₀`` settles at ``x_e = 6 u₀/ω_w²``, with the step response
``x_e(t) = (u₀/ω_w²)(6 − e^{−τ}(6 + 6τ + 5τ²/2 + τ³/2))``, ``τ = ω_w t``, instead of
growing as ``u₀ t²/2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.signal
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import channels, offsets, width
from hybridlab.plants.shaker import SHAKER_STATE, VelocityModeShaker, shaker_step
from hybridlab.plants.transfer_kind import transfer
from hybridlab.runge_kutta import rk4_point, rk4_sum


@dataclass(frozen=True)
class IFDLSlab:
    """Dynamic properties of the IFDL slab (SI).

    Parameters
    ----------
    mass
        Slab mass ``m_s`` (kg).
    frequency
        Natural frequency ``f_s`` (Hz).
    damping_ratio
        Equivalent damping ratio ``h_s`` (–).
    """

    mass: float
    frequency: float
    damping_ratio: float

    def __post_init__(self) -> None:
        for name in ("mass", "frequency"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"lab.slab.{name}", value, "a positive number")
        if not (0 <= self.damping_ratio < 1):
            raise ConfigError("lab.slab.damping_ratio", self.damping_ratio, "a ratio in [0, 1)")

    @classmethod
    def table_4_1(cls) -> IFDLSlab:
        """The identified slab of 000 Table 4.1: 24.853 t, 0.55 Hz, 3.86 %."""
        return cls(mass=24.853e3, frequency=0.55, damping_ratio=0.0386)

    @property
    def omega(self) -> float:
        """Natural circular frequency ``ω_s`` (rad/s)."""
        return 2.0 * math.pi * self.frequency

    @property
    def stiffness(self) -> float:
        """``k_s = m_s ω_s²`` (N/m)."""
        return self.mass * self.omega**2

    @property
    def damping(self) -> float:
        """``c_s = 2 h_s ω_s m_s`` (N·s/m)."""
        return 2.0 * self.damping_ratio * self.omega * self.mass


SHAKER_MASS_TABLE_2_7 = 2.0e3
"""Moving mass of the shaker, 000 Table 2.7: 2.0 t (kg)."""

TABLE_5_1_LIMITS: dict[str, float] = {
    "slab_stroke": 0.10,
    "shaker_stroke": 0.50,
    "shaker_velocity": 1.50,
    "motor_force": 15.68e3,
}
"""000 Table 5.1: slab 10 cm, shaker 50 cm and 150 kine, motor 15.68 kN (SI)."""

IFDL_TRUTH_FIELDS = (
    ("slab_displacement", "m"), ("slab_velocity", "m/s"), ("slab_acceleration", "m/s^2"),
    ("damper_force", "N"), ("damper_current", "A"), ("shaker_force", "N"),
    ("shaker_relative_velocity", "m/s"), ("shaker_relative_displacement", "m"),
    ("shaker_command_voltage", "V"),
)  # fmt: skip
"""What the rig's state is at each sample, in this slot order; the command voltage only
with the shaker drive."""
IFDL_TRUTH = channels(IFDL_TRUTH_FIELDS[:-1])
"""The truth channels of the ideal drive."""
TRUTH = offsets(IFDL_TRUTH_FIELDS)
"""Indices of the :data:`IFDL_TRUTH_FIELDS` in the truth (``truth[TRUTH.damper_force]``)."""

# parameter layout of the rig kernel
IFDL_RIG_FIELDS = (
    ("dt", "s"), ("slab_mass", "kg"), ("slab_damping", "N·s/m"), ("slab_stiffness", "N/m"),
    ("shaker_mass", "kg"), ("shaker_drive", "1"), ("motor_force", "N"), ("delay", "s"),
    ("delay_whole", "1"), ("delay_fraction", "1"), ("delay_length", "1"),
    ("shaker_states", "1"), ("washout", "rad/s"),
    ("centring_a11", "1"), ("centring_a12", "1"), ("centring_a21", "1"), ("centring_a22", "1"),
    ("centring_b1", "1"), ("centring_b2", "1"), ("centring_c1", "1/s^2"),
    ("centring_c2", "1/s^2"), ("centring_d", "1/s^2"), ("shaker_row", "1", "its shaker's"),
)  # fmt: skip
"""The row of :func:`ifdl_rig_step`: the sample, the slab, the shaker's mass, its drive
(1: the velocity-mode shaker, 0: an ideal force), the motor-force limit (``inf``: none),
the force delay (s, then its whole samples, fraction and delay-line length), the shaker's
state size, the washout's ``ω_w`` (0: none) and its centring filter ``C(s)`` sampled with
ZOH (``z⁺ = A z + B x_e``, ``c = C z + D x_e``, ``z`` in m), then the shaker's own row."""
R = offsets(IFDL_RIG_FIELDS)
"""Indices of the :data:`IFDL_RIG_FIELDS` in the row (``p[R.slab_mass]``)."""

IFDL_RIG_MOTION = (
    ("x_s", "m"), ("v_s", "m/s"), ("a_s", "m/s^2"), ("x_e", "m"), ("v_e", "m/s"),
    ("a_e", "m/s^2"), ("f_m", "N"), ("f_d", "N"),
)  # fmt: skip
"""The rig's motion at the end of a sample: the slab's ``x_s, ẋ_s, ẍ_s``, the shaker's
relative ``x_e, ẋ_e, ẍ_e``, the motor force ``f`` and the specimen's force ``f_D``
(module docstring)."""
MOTION_SIZE = width(IFDL_RIG_MOTION)
IFDL_RIG_STATE = (
    *IFDL_RIG_MOTION,
    ("saturated_ticks", "1"), ("first_saturated", "1"), ("delay_head", "1"),
    ("before", "SI", MOTION_SIZE), ("centring", "m", 2), ("centring_next", "m", 2),
    ("shaker", "SI", "its shaker's"), ("delay_line", "N", "delay_length"),
)  # fmt: skip
"""The state of :func:`ifdl_rig_step`: the motion (:data:`IFDL_RIG_MOTION`), the ticks the
motor force saturated and the first of them, the delay line's head, the motion at the
start of the sample (to redo a saturated one), the centring filter's two states ``z`` and
their next values, then the shaker's own state and the force's delay line."""
X = offsets(IFDL_RIG_STATE)
"""Indices of the :data:`IFDL_RIG_STATE` values (``s[X.v_s]``); the delay line
starts ``p[R.shaker_states]`` after ``X.shaker``."""
SH = offsets(SHAKER_STATE)
"""Indices of the shaker's own state values before its discrete state (``SH.acceleration``)."""


@njit(cache=True)
def _slab_rhs(
    x: float, v: float, mass: float, load: float, c_s: float, k_s: float, f_d: float
) -> float:
    return (load - c_s * v - k_s * x - f_d) / mass


@njit(cache=True)
def _advance_slab(
    p: np.ndarray, s: np.ndarray, mass: float, load: float,
    kind: int, sp: np.ndarray, ss: np.ndarray, current: float,
) -> float:  # fmt: skip
    """RK4 over one sample of ``mass ẍ_s + c_s ẋ_s + k_s x_s + f_D = load``, load held
    (Eq. 3.3a, or its shaker-driven form); returns the end-of-sample slab acceleration."""
    h, c_s, k_s = p[R.dt], p[R.slab_damping], p[R.slab_stiffness]
    x, v = s[X.x_s], s[X.v_s]
    k1x = v
    k1v = _slab_rhs(x, v, mass, load, c_s, k_s, specimen_force(kind, sp, ss, x, v, current))
    x2, v2 = rk4_point(x, k1x, 0, h), rk4_point(v, k1v, 0, h)
    k2x = v2
    k2v = _slab_rhs(x2, v2, mass, load, c_s, k_s, specimen_force(kind, sp, ss, x2, v2, current))
    x3, v3 = rk4_point(x, k2x, 1, h), rk4_point(v, k2v, 1, h)
    k3x = v3
    k3v = _slab_rhs(x3, v3, mass, load, c_s, k_s, specimen_force(kind, sp, ss, x3, v3, current))
    x4, v4 = rk4_point(x, k3x, 2, h), rk4_point(v, k3v, 2, h)
    k4x = v4
    k4v = _slab_rhs(x4, v4, mass, load, c_s, k_s, specimen_force(kind, sp, ss, x4, v4, current))
    x = rk4_sum(x, k1x, k2x, k3x, k4x, h)
    v = rk4_sum(v, k1v, k2v, k3v, k4v, h)
    s[X.x_s], s[X.v_s] = x, v
    s[X.f_d] = specimen_force(kind, sp, ss, x, v, current)
    s[X.a_s] = _slab_rhs(x, v, mass, load, c_s, k_s, s[X.f_d])
    return s[X.a_s]


@njit(cache=True)
def _step_force(
    p: np.ndarray, s: np.ndarray, force: float,
    kind: int, sp: np.ndarray, ss: np.ndarray, current: float,
) -> None:  # fmt: skip
    """One sample with the motor force ``f`` (N) held: slab by Eq. (3.3a); shaker relative
    motion from Eq. (3.3b), ``ẍ_e = f/m_e − ẍ_s``, integrated exactly over the sample:
    ``Δẋ_e = f h/m_e − Δẋ_s``, ``Δx_e = ẋ_e0 h + f h²/(2 m_e) − (Δx_s − ẋ_s0 h)``."""
    h, m_e = p[R.dt], p[R.shaker_mass]
    x_s0, v_s0, v_e0 = s[X.x_s], s[X.v_s], s[X.v_e]
    a_s = _advance_slab(p, s, p[R.slab_mass], -force, kind, sp, ss, current)
    s[X.x_e] = s[X.x_e] + v_e0 * h + force * h**2 / (2.0 * m_e) - (s[X.x_s] - x_s0 - v_s0 * h)
    s[X.v_e] = v_e0 + force * h / m_e - (s[X.v_s] - v_s0)
    s[X.a_e] = force / m_e - a_s
    s[X.f_m] = force


@njit(cache=True)
def _step_shaker_acceleration(
    p: np.ndarray, s: np.ndarray, a_e: float, v_e: float, x_e: float,
    kind: int, sp: np.ndarray, ss: np.ndarray, current: float,
) -> None:  # fmt: skip
    """One sample with the shaker's mean relative acceleration ``ā_e`` held: the slab obeys
    ``(m_s + m_e) ẍ_s + c_s ẋ_s + k_s x_s + f_D = −m_e ā_e``; ``f = m_e (ẍ_s + ā_e)``."""
    m_e = p[R.shaker_mass]
    a_s = _advance_slab(p, s, p[R.slab_mass] + m_e, -m_e * a_e, kind, sp, ss, current)
    s[X.x_e], s[X.v_e], s[X.a_e] = x_e, v_e, a_e
    s[X.f_m] = m_e * (a_s + a_e)


@njit(cache=True)
def _delayed(p: np.ndarray, s: np.ndarray, value: float) -> float:
    """``f(t_k − δt)`` by linear interpolation in a delay line; zero before it fills."""
    if p[R.delay] == 0.0:
        return value
    whole, frac, length = int(p[R.delay_whole]), p[R.delay_fraction], int(p[R.delay_length])
    base = X.shaker + int(p[R.shaker_states])
    head = int(s[X.delay_head])
    s[base + head] = value
    i0 = (head - whole) % length
    i1 = (head - whole - 1) % length
    s[X.delay_head] = (head + 1) % length
    return (1.0 - frac) * s[base + i0] + frac * s[base + i1]


@njit(cache=True)
def _centring_force(p: np.ndarray, s: np.ndarray) -> float:
    """Centring force ``m_e C(s) x_e`` of the washout (module docstring) for the sample
    ahead, from ``x_e`` at its start (N); ``C`` sampled with ZOH (:func:`centring_filter`).
    Zero without a washout."""
    if p[R.washout] == 0.0:
        return 0.0
    x_e = s[X.x_e]
    lag, ahead = s[X.centring : X.centring + 2], s[X.centring_next : X.centring_next + 2]
    c = p[R.centring_c1] * lag[0] + p[R.centring_c2] * lag[1] + p[R.centring_d] * x_e
    a, b = p[R.centring_a11 : R.centring_b1], p[R.centring_b1 : R.centring_c1]
    linear_map(a, b, lag, s[X.x_e : X.x_e + 1], ahead)
    lag[:] = ahead
    return p[R.shaker_mass] * c


@njit(cache=True)
def ifdl_rig_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` of the rig: apply ``command = [drive, current]`` over one sample and
    write the rig's state at the end of it into ``truth`` (:data:`IFDL_TRUTH` order).

    Ideal drive: the (delayed) motor force, less the centring force of the washout on the
    shaker's relative displacement at the start of the sample, is held. Shaker drive: the
    servo voltage is held; Eq. (4.7) discretised with ZOH gives the shaker's velocity
    ``v_{k+1}``, its mean relative acceleration ``ā_e = (v_{k+1} − v_k)/dt`` drives the
    slab; when the motor force that takes exceeds the saturation, the sample is redone with
    the force clipped.
    """
    current = command[1]
    if p[R.shaker_drive] == 0.0:
        centring = _centring_force(p, s)
        _step_force(p, s, _delayed(p, s, command[0]) - centring, kind, sp, ss, current)
    else:
        u = command[0]
        shaker = s[X.shaker : X.shaker + int(p[R.shaker_states])]
        shaker_step(p[R.shaker_row :], shaker, command[0:1])
        a_e = shaker[SH.acceleration]  # the servo's mean relative acceleration
        before = s[X.before : X.before + MOTION_SIZE]
        before[:] = s[:MOTION_SIZE]
        v_e = before[X.v_e] + a_e * p[R.dt]
        x_e = before[X.x_e] + 0.5 * p[R.dt] * (before[X.v_e] + v_e)
        _step_shaker_acceleration(p, s, a_e, v_e, x_e, kind, sp, ss, current)
        limit = p[R.motor_force]
        if abs(s[X.f_m]) > limit:  # the motor cannot give that force: saturate it
            free = s[X.f_m]
            s[:MOTION_SIZE] = before
            _step_force(p, s, min(max(free, -limit), limit), kind, sp, ss, current)
            if s[X.saturated_ticks] == 0.0:
                s[X.first_saturated] = k
            s[X.saturated_ticks] += 1.0
        truth[TRUTH.shaker_command_voltage] = u
    specimen_commit(kind, sp, ss, s[X.x_s], s[X.v_s], current, p[R.dt])
    truth[TRUTH.slab_displacement] = s[X.x_s]
    truth[TRUTH.slab_velocity] = s[X.v_s]
    truth[TRUTH.slab_acceleration] = s[X.a_s]
    truth[TRUTH.damper_force] = s[X.f_d]
    truth[TRUTH.damper_current] = current
    truth[TRUTH.shaker_force] = s[X.f_m]
    truth[TRUTH.shaker_relative_velocity] = s[X.v_e]
    truth[TRUTH.shaker_relative_displacement] = s[X.x_e]


def _state_size(rig: IFDLRig) -> int:
    """The rig's own state, the shaker's and the force's delay line."""
    return X.shaker + rig._shaker_state + rig._delay_length


@transfer("ifdl_rig", IFDL_RIG_FIELDS, state_size=_state_size, step=ifdl_rig_step)
class IFDLRig:
    """Slab + shaker mass (+ the specimen between slab and wall), a transfer system.

    Its limits (``[limits]`` keys): ``slab_stroke``, ``shaker_stroke``, ``shaker_velocity``
    and ``motor_force``; ``preset = "table_5_1"`` gives those of 000 Table 5.1.

    Parameters
    ----------
    slab
        Slab properties (000 Table 4.1).
    shaker_mass
        Moving mass of the shaker ``m_e`` (kg), 000 Table 2.7.
    dt
        Sample time (s).
    shaker
        The velocity-mode servo shaker of 000 Eq. (4.7); ``None`` for the ideal transfer
        system whose command is the motor force itself.
    delay
        Pure delay ``δt`` (s) of the commanded force (ideal transfer system only, 000 §3.5),
        linearly interpolated between samples.
    motor_force
        Saturation of the motor force (N) of the shaker drive; ``None`` for none.
    washout
        Corner frequency ``f_w`` (Hz) of the ideal drive's stroke-centring loop (module
        docstring); 0 for none, 000's law unchanged.
    """

    limit_kinds: ClassVar[dict[str, str]] = {
        "slab_stroke": "length",
        "shaker_stroke": "length",
        "shaker_velocity": "velocity",
        "motor_force": "force",
    }
    controller_default: dict | None = None
    """The ``[controller]`` a drive needs when none is given (``None``: it takes none)."""
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {"table_5_1": TABLE_5_1_LIMITS}

    def __init__(
        self,
        slab: IFDLSlab,
        shaker_mass: float,
        dt: float,
        shaker: VelocityModeShaker | None = None,
        delay: float = 0.0,
        motor_force: float | None = None,
        washout: float = 0.0,
    ) -> None:
        if not (math.isfinite(shaker_mass) and shaker_mass > 0):
            raise ConfigError("shaker_mass", shaker_mass, "a positive mass")
        if not (math.isfinite(delay) and delay >= 0):
            raise ConfigError("delay", delay, "a delay of 0 s or more")
        if shaker is not None and delay:
            raise ConfigError("delay", delay, "0 s (a delay is a property of the ideal lab)")
        if motor_force is not None and not motor_force > 0:
            raise ConfigError("motor_force", motor_force, "a positive force")
        if not (math.isfinite(washout) and washout >= 0):
            raise ConfigError("washout", washout, "a corner frequency of 0 Hz or more")
        if shaker is not None and washout:
            raise ConfigError(
                "washout", washout, "0 Hz with the shaker drive (its K_di centres the stroke)"
            )
        self.slab = slab
        self.shaker_mass = shaker_mass
        self.dt = dt
        self.shaker = shaker
        self.delay = delay
        self.motor_force = motor_force
        self.washout = washout
        # the servo voltage of the shaker is made by the tracking compensator of Fig. 4.20
        self.controller_default = None if shaker is None else {"type": "pid"}
        drive = "shaker_force" if shaker is None else "shaker_command_voltage"
        self.command_channels = (
            Channel(drive, "N" if shaker is None else "V"),
            Channel("damper_current", "A"),
        )
        self.truth_channels = IFDL_TRUTH if shaker is None else channels(IFDL_TRUTH_FIELDS)
        samples = delay / dt
        self._delay = (samples, math.floor(samples), samples - math.floor(samples))
        self._delay_length = math.floor(samples) + 2
        self._shaker_state = 0 if shaker is None else shaker.state_size

    @property
    def title(self) -> str:
        """What drives the slab, in a few words."""
        if self.shaker is not None:
            return "shaker + compensation"
        centring = f" with {self.washout:g} Hz stroke centring" if self.washout else ""
        return "ideal transfer system" + centring

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits on the rig's channels (000 Table 5.1) from ``{name: value}``.

        The motor force trips an ideal transfer system; with the shaker drive it saturates
        instead (``motor_force``), so it is no trip limit there.
        """
        known = {
            "slab_stroke": ("slab_displacement", "cm", 1e2),
            "shaker_stroke": ("shaker_relative_displacement", "cm", 1e2),
            "shaker_velocity": ("shaker_relative_velocity", "kine", 1e2),
        }
        if self.shaker is None:
            known["motor_force"] = ("shaker_force", "kN", 1e-3)
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """The rig's parameter vector (common to all members), :data:`IFDL_RIG_FIELDS`."""
        s = self.slab
        head = np.zeros(R.shaker_row)
        head[R.dt] = self.dt
        head[R.slab_mass], head[R.slab_damping], head[R.slab_stiffness] = (
            s.mass,
            s.damping,
            s.stiffness,
        )
        head[R.shaker_mass] = self.shaker_mass
        head[R.shaker_drive] = 0.0 if self.shaker is None else 1.0
        head[R.motor_force] = math.inf if self.motor_force is None else self.motor_force
        head[R.delay], head[R.delay_whole], head[R.delay_fraction] = self._delay
        head[R.delay_length] = self._delay_length
        head[R.shaker_states] = self._shaker_state
        head[R.washout] = 2.0 * math.pi * self.washout
        if self.washout:
            head[R.centring_a11 : R.shaker_row] = centring_filter(self.washout, self.dt)
        row = head if self.shaker is None else np.concatenate((head, self.shaker.parameters()))
        return np.broadcast_to(row, (batch, row.size)).copy()

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Motor-force saturation of the shaker drive, from the final states ``(B, S)``."""
        ticks = state[:, X.saturated_ticks]
        if self.motor_force is None or not np.any(ticks > 0):
            return []
        dt = self.dt
        first = float(np.min(state[ticks > 0, X.first_saturated]))
        worst = int(np.max(ticks))
        limit = f"{self.motor_force / 1e3:.2f} kN"
        return [
            Event(first * dt, "saturation", f"motor force saturated at {limit}"),
            Event(
                n_ticks * dt,
                "saturation",
                f"motor force saturated during {worst} ticks ({worst * dt:.3f} s, "
                f"{100 * worst / max(n_ticks, 1):.1f} % of the run)",
            ),
        ]


def centring_filter(washout: float, dt: float) -> np.ndarray:
    """The centring filter ``C(s)`` of the washout (module docstring) sampled with ZOH.

    Parameters
    ----------
    washout
        Corner frequency ``f_w`` (Hz).
    dt
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        ``[A (row-major 2×2), B (2), C (2), D]`` of ``z ← A z + B x_e``,
        ``c = C z + D x_e`` (``c`` in m/s² per m of ``x_e``).
    """
    w = 2.0 * math.pi * washout
    a, b, c, d = scipy.signal.tf2ss([4.0 * w**3, w**4], [1.0, 4.0 * w, 6.0 * w**2])
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), dt, method="zoh")
    return np.concatenate((ad.ravel(), bd.ravel(), cd.ravel(), np.ravel(dd)))
