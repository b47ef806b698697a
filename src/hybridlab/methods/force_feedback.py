"""Force-feedback "virtual dynamics" tests of a cylinder, 004 (free and forced vibration).

**Free vibration** (004 §Introduction, 1): the fluid force on the cylinder, measured by the
load cells and filtered, drives a simulated mass–spring–damper in real time, and the
linear drive moves the cylinder accordingly. Mass, damping and stiffness are chosen in
software (004 Eq. 23: ``m*``, ``ζ``, ``ω_n`` and the displaced volume ``∀``). Each tick:

1. read the filtered feedback force ``F_f`` the sensors returned at the end of the last
   sample (the value at ``t_k``);
2. add the software force of a frequency-response or pluck test, passed through a copy of
   the force filter (004 §Frequency response: "an external force was generated in
   software and filtered to get the same phase lag as the actual force, and added to the
   feedback force");
3. the loop-shaping controller (:mod:`hybridlab.control.virtual_dynamics`) turns the force
   into the velocity command, held over the sample by the drive.

**Forced vibration** (004 §Introduction, 2): the cylinder follows a prescribed motion
``y_p(t)``; the velocity command is ``(y_p(t_{k+1}) − y_p(t_k))/T``, which the board
integrates back into ``y_p`` (behind the drive's delay).

**Pluck test** (004 §Pluck tests): in free vibration, a software force deflects the
simulated system slowly to a static deflection ``y_0`` (a raised-cosine ramp, then a hold)
and is released; the logarithmic decrement of the decay gives the damping the loop
achieves.

**Damping correction** (004 §Damping ratio correction): with ``damping_target`` the
commanded damping is ``ζ_c = ζ_target − (a ω_mod + b)``, with the line ``a, b`` of the
damping error of this member's loop (the discrete analysis model over ``0.4–1.6 ω_n``,
:func:`~hybridlab.control.virtual_dynamics.damping_error_line`) and ``ω_mod`` at the
expected oscillation frequency (``correction_frequency``; by default the frequency in
water, ``ω_n √(m*/(m* + C_M))``, with the fluid's ``C_M``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig
from numba import njit

from hybridlab.contracts import Channel, Limit, Pack, PhysicalSide, channel_index
from hybridlab.control.linear_drive_stability import stability_check
from hybridlab.control.virtual_dynamics import (
    REFERENCE_ROLL_OFFS,
    DesiredSystem,
    LoopShapingDesign,
    RollOff,
    VirtualDynamicsController,
    check_loop_timing,
    damping_error_line,
    virtual_dynamics_step,
)
from hybridlab.devices.wake_oscillator import WakeOscillator
from hybridlab.errors import ConfigError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import offsets
from hybridlab.plants.linear_drive import (
    REFERENCE_DRIVE,
    REFERENCE_RIG,
    LinearDrive,
    LinearDrivePlant,
    LinearDriveRig,
    Rig,
    butterworth_coefficients,
)
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, excitation_samples, method, read_limits, within

FREE, FORCED = 0.0, 1.0
_FIELDS = (
    ("mode", "1"), ("dt", "s"), ("n_steps", "1"), ("feedback", "1"), ("controller", "1"),
    ("filter", "1"), ("ctl_state", "1"), ("flt_state", "1"),
)  # fmt: skip
"""The header of :func:`force_feedback_step`'s row (:class:`~hybridlab.contracts.Pack`):
the mode (:data:`FREE` or :data:`FORCED`), the sample, the record's length, the feedback
force's channel index, then where the controller's and the software filter's rows and
states start."""
P = offsets(_FIELDS)
"""Indices of the :data:`_FIELDS` in a row (``p[P.feedback]``)."""
_FILTER_FIELDS = (("n", "1"), ("a", "1"), ("b", "1"), ("c", "1"))
"""The header of the software force filter's row (:func:`_filter_step`): its states
``n``, then where ``A`` (n × n), ``B`` and ``C`` (n each) start."""
F = offsets(_FILTER_FIELDS)
"""Indices of the :data:`_FILTER_FIELDS` in the filter's row (``p[F.a]``)."""


def software_force_filter(omega_f: float, dt: float) -> tuple[np.ndarray, ...]:
    """The force filter of 004 Eq. (20) sampled at ``dt`` with its input held: ``(A, B, C)``.

    Fed with the software force at mid-sample it is the very map the rig's filter applies
    to the fluid force (:meth:`~hybridlab.plants.linear_drive.LinearDrivePlant.discrete`).
    """
    a, b, c, _ = sig.tf2ss([1.0], butterworth_coefficients(omega_f))
    n = a.shape[0]
    big = np.zeros((n + 1, n + 1))
    big[:n, :n] = a
    big[:n, n] = b[:, 0]
    e = sla.expm(big * dt)
    return e[:n, :n], e[:n, n], c[0]


class ForceFeedbackTest:
    """A force-feedback test on the linear-drive rig (module docstring).

    Parameters
    ----------
    side
        The physical side: the linear drive (command: velocity) with its feedback force.
    controller
        The discretised loop-shaping controller (``None`` for forced vibration).
    excitation
        ``(N,)``: the software force at mid-sample (N) in free vibration, the prescribed
        displacement at the ticks (m) in forced vibration.
    dt
        Sample time (s).
    filter_frequency
        ``ω_f`` (rad/s) of the software copy of the force filter.
    limits, ramp_time
        Trip limits and the ramp-down time (s).
    """

    name = "force_feedback"
    summary = (
        ("cylinder_displacement", 1e3, "mm"),
        ("feedback_force", 1.0, "N"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.force_feedback", "force_feedback_step", "force_feedback_reset")
    command_outputs: tuple[str | None, ...] = ("velocity_command",)
    output_channels = (
        Channel("software_force", "N"),
        Channel("controller_force", "N"),
        Channel("velocity_command", "m/s"),
        Channel("prescribed_displacement", "m"),
    )

    def __init__(
        self,
        side: PhysicalSide,
        controller: VirtualDynamicsController | None,
        excitation: np.ndarray,
        dt: float,
        filter_frequency: float,
        limits: list[Limit] | None = None,
        ramp_time: float = 0.2,
    ) -> None:
        self.side = side
        self.controller = controller
        self.excitation = np.ascontiguousarray(np.atleast_2d(np.asarray(excitation, float)))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.batch = 1
        self.filter_frequency = filter_frequency
        self.limits = list(limits or [])
        self.ramp_time = ramp_time
        self.integrators: list = []
        self.attributes: dict[str, object] = {"mode": "free" if controller else "forced"}
        self.feedback = channel_index(side.measurement_channels, "feedback_force")

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        mode = "free vibration" if self.controller else "forced vibration"
        return f"force-feedback VIV test, {mode}, {getattr(self.side, 'title', '')}"

    def timing_check(self, lateness: np.ndarray, compute: np.ndarray) -> str:
        """After a real-time run: whether the loop kept the sample time its Tustin map and
        Padé delay were built for (:func:`check_loop_timing`), as one line."""
        return check_loop_timing(lateness, compute, self.dt).message

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`force_feedback_step`."""
        b = self.batch
        pack = Pack(tuple(name for name, _ in _FIELDS), b)
        pack.add("mode", FREE if self.controller else FORCED)
        pack.add("dt", self.dt)
        pack.add("n_steps", self.n_steps)
        pack.add("feedback", self.feedback)
        if self.controller is None:
            ctl, ctl_size = np.zeros((b, 1)), 0
        else:
            ctl = self.controller.parameters(b)
            ctl_size = self.controller.state_size
        a, bf, cf = software_force_filter(self.filter_frequency, self.dt)
        n = a.shape[0]
        flt = Pack(tuple(name for name, _ in _FILTER_FIELDS), b)
        flt.add("n", n)
        flt.add("a", a, (n, n))
        flt.add("b", bf, (n,))
        flt.add("c", cf, (n,))
        pack.add_block("controller", ctl)
        pack.add_block("filter", flt.array())
        pack.add("ctl_state", 0)
        pack.add("flt_state", ctl_size)
        return pack.array(), ctl_size + 2 * n


@njit(cache=True)
def force_feedback_reset(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> None:
    """Controller and software filter at rest."""
    s[:] = 0.0


@njit(cache=True)
def _filter_step(p: np.ndarray, s: np.ndarray, u: np.ndarray) -> float:
    """Software force filter: ``x ← A x + B u`` (``u`` of one value); returns ``C x`` after
    the update."""
    n = int(p[F.n])
    a, b, c = int(p[F.a]), int(p[F.b]), int(p[F.c])
    scratch = s[n : 2 * n]
    linear_map(p[a : a + n * n], p[b : b + n], s, u, scratch)
    y = 0.0
    for i in range(n):
        s[i] = scratch[i]
        y += p[c + i] * s[i]
    return y


@njit(cache=True)
def force_feedback_step(
    k: int, p: np.ndarray, s: np.ndarray, x: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring); ``measured`` is the reading at ``t_k``."""
    if p[P.mode] == FORCED:
        n = int(p[P.n_steps])
        v = (x[k + 1] - x[k]) / p[P.dt] if k + 1 < n else 0.0
        command[0] = v
        out[0], out[1], out[2], out[3] = 0.0, measured[int(p[P.feedback])], command[0], x[k]
        return
    pf = p[int(p[P.filter]) :]
    sf = s[int(p[P.flt_state]) :]
    f_soft = 0.0
    if k > 0:  # step 2: the software force of the last sample, through the filter copy
        f_soft = _filter_step(pf, sf, x[k - 1 : k])
    force = measured[int(p[P.feedback])] + f_soft  # step 1 + 2
    v = virtual_dynamics_step(p[int(p[P.controller]) :], s[int(p[P.ctl_state]) :], force)  # step 3
    command[0] = v
    out[0], out[1], out[2], out[3] = x[k], force, command[0], 0.0


# ----------------------------------------------------------------------------------- TOML

LAB_FIELDS = {
    "type": Field("str", "linear_drive", choices=("linear_drive",)),
    "delay": Field("time", 1.0 / 180.0),
    "filter_frequency": Field("angular_frequency", 2 * math.pi * 33.0),
    "rigid": Field("bool", True),
    "modal_damping": Field("ratio", REFERENCE_RIG.modal_damping),
    "cylinder_mass": Field("mass", None),
    "cylinder_mass_fraction": Field("ratio", 0.15),
    "table_mass": Field("mass", REFERENCE_RIG.table_mass),
    "support_stiffness": Field("stiffness", REFERENCE_RIG.support_stiffness),
    "slide_damping": Field("damping", REFERENCE_RIG.slide_damping),
    "beam_mass": Field("mass", REFERENCE_RIG.beam_mass),
    "beam_stiffness": Field("stiffness", REFERENCE_RIG.beam_stiffness),
    "beam_damping": Field("damping", REFERENCE_RIG.beam_damping),
    "cylinder_vibrating_mass": Field("mass", REFERENCE_RIG.cylinder_vibrating_mass),
    "cylinder_stiffness": Field("stiffness", REFERENCE_RIG.cylinder_stiffness),
    "cylinder_damping": Field("damping", REFERENCE_RIG.cylinder_damping),
    "torque_gain": Field("dimensionless", REFERENCE_DRIVE.torque_gain),
    "encoder_gain": Field("dimensionless", REFERENCE_DRIVE.encoder_gain),
    "gear_ratio": Field("dimensionless", REFERENCE_DRIVE.gear_ratio),
    "kp": Field("dimensionless", REFERENCE_DRIVE.kp),
    "kd": Field("dimensionless", REFERENCE_DRIVE.kd),
    "drive_time_constant": Field("time", REFERENCE_DRIVE.time_constant),
}
"""``[lab]`` of a force-feedback test (SI; the drive's gains in N·m/V, count/m, rad/m, V/count
and V·s/count). ``cylinder_mass`` defaults to ``cylinder_mass_fraction`` of the simulated
mass; ``modal_damping`` applies to a flexible rig (``rigid = false``)."""

DYNAMICS_FIELDS = {
    "mass_ratio": Field("dimensionless", 4.0),
    "natural_frequency": Field("angular_frequency", None),
    "reduced_velocity": Field("dimensionless", None),
    "damping_ratio": Field("ratio", 0.0),
    "damping_target": Field("ratio", None),
    "correction_frequency": Field("angular_frequency", None),
    "diameter": Field("length", 0.0762),
    "span": Field("length", 0.6),
    "density": Field("density", 1000.0),
    "inertia_mass": Field("mass", None),
    "roll_off_frequencies": Field(
        "angular_frequency", [r.frequency for r in REFERENCE_ROLL_OFFS], many=True
    ),
    "roll_off_damping": Field("ratio", [r.damping for r in REFERENCE_ROLL_OFFS], many=True),
    "lead": Field("angular_frequency", None),
}
"""``[virtual_dynamics]``: the simulated system (004 Eq. 23) and its controller (Eq. 29/32).
``natural_frequency`` or ``reduced_velocity`` (``V_rn = 2πU/(ω_n D)`` with the fluid's
towing speed); ``damping_ratio`` is commanded as given unless ``damping_target`` asks for
the corrected command."""

_EXCITATION = {
    "type": Field("str", choices=("sine_force", "pluck", "sine_motion", "none")),
    "amplitude": Field("table", None),
    "frequency": Field("angular_frequency", None),
    "deflection": Field("length", None),
    "ramp": Field("time", 0.0),
    "hold": Field("time", 1.0),
    "duration": Field("time"),
}


def _excitation(ctx: Context, desired: DesiredSystem, dt: float) -> tuple[np.ndarray, bool]:
    """The excitation samples and whether the test is free (``True``) or forced."""
    table = dict(ctx.table("excitation"))
    amplitude = table.pop("amplitude", None)
    v = ctx.read(table, "excitation", _EXCITATION)
    kind = v["type"]
    if not v["duration"] > 0:
        raise ConfigError("excitation.duration", v["duration"], "a positive duration")
    n = math.floor(v["duration"] / dt + 1e-9) + 1
    t_mid = (np.arange(n) + 0.5) * dt
    if kind in ("sine_force", "sine_motion"):
        if v["frequency"] is None or not v["frequency"] > 0:
            raise ConfigError("excitation.frequency", v["frequency"], "a positive frequency")
        if amplitude is None:
            raise ConfigError("excitation.amplitude", "(missing)", "an amplitude")
        unit = "force" if kind == "sine_force" else "length"
        amp = ctx.quantity(amplitude, unit, "excitation.amplitude")
        v["amplitude"] = amp
        ctx.excitation_frequency = v["frequency"] / (2 * math.pi)
        ramp = v["ramp"]
        if kind == "sine_force":
            env = np.clip(t_mid / ramp, 0.0, 1.0) if ramp > 0 else np.ones(n)
            x = amp * env * np.sin(v["frequency"] * t_mid)
        else:
            t = np.arange(n) * dt
            env = np.clip(t / ramp, 0.0, 1.0) if ramp > 0 else np.ones(n)
            x = amp * env * np.sin(v["frequency"] * t)
    elif kind == "pluck":
        if v["deflection"] is None:
            raise ConfigError("excitation.deflection", "(missing)", "a static deflection")
        ramp = v["ramp"] if v["ramp"] > 0 else 2.0
        v["ramp"] = ramp
        f0 = desired.stiffness * v["deflection"]
        release = round((ramp + v["hold"]) / dt) * dt
        shape = 0.5 * (1.0 - np.cos(np.pi * np.clip(t_mid / ramp, 0.0, 1.0)))
        x = np.where(t_mid < release, f0 * shape, 0.0)
        ctx.attributes["release_time"] = release
    else:
        x = np.zeros(n)
    ctx.resolved["excitation"] = v
    return x, kind != "sine_motion"


def _plant(ctx: Context, lab: dict[str, Any], mass: float) -> LinearDrivePlant:
    """The rig and drive of ``[lab]`` (``cylinder_mass`` from the simulated mass)."""
    if lab["cylinder_mass"] is None:
        lab["cylinder_mass"] = lab["cylinder_mass_fraction"] * mass
    rig = Rig(
        **{
            k: lab[k]
            for k in (
                "table_mass",
                "support_stiffness",
                "slide_damping",
                "beam_mass",
                "beam_stiffness",
                "beam_damping",
                "cylinder_mass",
                "cylinder_vibrating_mass",
                "cylinder_stiffness",
                "cylinder_damping",
                "rigid",
            )
        },
        modal_damping=None if lab["rigid"] else lab["modal_damping"],
    )
    drive = LinearDrive(
        lab["torque_gain"],
        lab["encoder_gain"],
        lab["gear_ratio"],
        lab["kp"],
        lab["kd"],
        lab["drive_time_constant"],
    )
    return LinearDrivePlant(drive, rig, lab["delay"], lab["filter_frequency"])


@method(
    "force_feedback",
    ("virtual_dynamics", "lab", "excitation", "specimen", "limits", "calibration"),
)
def _from_toml(ctx: Context) -> ForceFeedbackTest:
    """``[run] method = "force_feedback"``: one batch member of a force-feedback test.

    A ``[calibration]`` table is read by ``hybridlab viv-calibrate`` only
    (:mod:`hybridlab.analysis.damping_error`); a run leaves it alone.
    """
    vd = ctx.values("virtual_dynamics", DYNAMICS_FIELDS)
    lab = ctx.values("lab", LAB_FIELDS)
    fluid = None
    if ctx.table("specimen", required=False):
        fluid = ctx.build("specimen")
        if not isinstance(fluid, WakeOscillator):
            raise ConfigError(
                "specimen.type",
                ctx.table("specimen").get("type"),
                "'wake_oscillator' (the fluid of a force-feedback test)",
            )
        for key in ("diameter", "span", "density"):
            if not math.isclose(getattr(fluid, key), vd[key], rel_tol=1e-12):
                raise ConfigError(
                    f"specimen.{key}",
                    getattr(fluid, key),
                    f"the cylinder's {key} of [virtual_dynamics] ({vd[key]})",
                )
    if (vd["natural_frequency"] is None) == (vd["reduced_velocity"] is None):
        raise ConfigError(
            "virtual_dynamics.natural_frequency",
            vd["natural_frequency"],
            "either natural_frequency or reduced_velocity (one)",
        )
    if vd["reduced_velocity"] is not None:
        if fluid is None:
            raise ConfigError(
                "virtual_dynamics.reduced_velocity",
                vd["reduced_velocity"],
                "a [specimen] fluid whose towing speed defines it",
            )
        if not vd["reduced_velocity"] > 0:
            raise ConfigError(
                "virtual_dynamics.reduced_velocity",
                vd["reduced_velocity"],
                "a positive reduced velocity",
            )
        omega_n = 2 * math.pi * fluid.towing_speed / (vd["reduced_velocity"] * vd["diameter"])
    else:
        omega_n = vd["natural_frequency"]
    volume = math.pi / 4 * vd["diameter"] ** 2 * vd["span"]
    with within("virtual_dynamics"):
        desired = DesiredSystem.from_viv(
            vd["mass_ratio"], vd["damping_ratio"], omega_n, volume, vd["density"]
        )
    with within("lab"):
        plant = _plant(ctx, lab, desired.mass)
    dt = ctx.dt
    excitation, free = _excitation(ctx, desired, dt)
    excitation = excitation_samples(ctx, excitation)  # run.duration, when given
    if len(vd["roll_off_frequencies"]) != len(vd["roll_off_damping"]):
        raise ConfigError(
            "virtual_dynamics.roll_off_damping",
            list(vd["roll_off_damping"]),
            "one damping ratio per roll-off frequency",
        )
    roll_offs = tuple(
        RollOff(float(w), float(z))
        for w, z in zip(vd["roll_off_frequencies"], vd["roll_off_damping"], strict=True)
    )
    inertia = vd["inertia_mass"] if vd["inertia_mass"] is not None else plant.rig.cylinder_mass
    vd["inertia_mass"] = inertia

    def design_for(d: DesiredSystem) -> LoopShapingDesign:
        with within("virtual_dynamics"):
            return LoopShapingDesign(d, plant.filter_frequency, inertia, roll_offs, vd["lead"])

    controller = None
    if free:
        if vd["damping_target"] is not None:
            target = vd["damping_target"]
            c_m = fluid.added_mass_coefficient if fluid is not None else 0.0
            w_s = vd["correction_frequency"]
            if w_s is None:
                w_s = omega_n * math.sqrt(vd["mass_ratio"] / (vd["mass_ratio"] + c_m))
                vd["correction_frequency"] = w_s
            slope, intercept = damping_error_line(
                plant, design_for(desired.with_damping_ratio(target)), dt
            )
            commanded = target - (slope * omega_n * (1 - (w_s / omega_n) ** 2) + intercept)
            ctx.attributes["commanded_damping_ratio"] = commanded
            desired = desired.with_damping_ratio(commanded)
        design = design_for(desired)
        if not plant.rig.rigid:
            check = stability_check(plant, design.state_space())
            if not check.stable:
                raise ConfigError("lab.rigid", False, f"a stable loop; {check.message}")
        controller = VirtualDynamicsController(design, dt)
    rig = LinearDriveRig(plant, dt)
    side = VirtualLab(rig, fluid)
    limits = read_limits(ctx, rig.limit_kinds, rig.limit_presets)
    ramp_time = limits.pop("ramp_time")
    test = ForceFeedbackTest(
        side,
        controller,
        excitation,
        dt,
        plant.filter_frequency,
        limits=rig.limits(limits),
        ramp_time=ramp_time,
    )
    test.attributes.update(ctx.attributes)
    return test
