"""Effective force testing (EFT) and its reference, the shake-table test of the same frame.

**EFT** (003 Eq. (1), Fig. 1, Fig. 2(a)): the frame is anchored to the strong floor and
the actuator, in force control, applies the effective force ``P_eff = −m_est ẍ_g`` to its
mass; the whole structure is physical, so the numerical side is the effective force
alone (the interface transform ``−m ẍ_g``). Each tick of the DSP (003: 2 kHz):

1. ``P_eff(t_k) = −m_est ẍ_g(t_k)`` from the record;
2. the command voltage ``g_lc P_eff`` (load-cell scale, 10 V = 156 kN);
3. plus the velocity-feedback compensation from the measured structural velocity, spool
   opening and applied force (003 Fig. 2(b), :mod:`hybridlab.control.velocity_feedback`);
4. to the servovalve controller (the lab: :class:`~hybridlab.plants.force_actuator.ForceActuator`).

**Shake table** (003 "Experimental program"): the same frame on a table that tracks the
record (:class:`~hybridlab.plants.eft_table.EFTShakeTable`); the command is ``ẍ_g``.

A test file names the frame in ``[frame]`` (003 Table 1 presets, every value
overridable), the lab in ``[lab]`` (``eft_actuator`` with the reference set, or
``eft_shake_table``) and, for EFT, the compensation in ``[compensation]``
(:mod:`hybridlab.methods.eft_compensation`). A lumped multi-story frame in
``[shear_frame]`` instead of ``[frame]`` is the variant of
:mod:`hybridlab.methods.eft_shear_frame`; both are built by the one entry point here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.contracts import Pack, channel_index
from hybridlab.control.velocity_feedback import (
    VelocityFeedbackCompensation,
    velocity_feedback_step,
)
from hybridlab.devices.frame import COLUMNS, Frame
from hybridlab.errors import ConfigError
from hybridlab.methods.eft_compensation import eft_reset as eft_reset  # the kernel's reset
from hybridlab.methods.eft_compensation import read_compensation
from hybridlab.methods.eft_shear_frame import ShearFrameTest, _build_shear
from hybridlab.parts import channels, offsets
from hybridlab.plants.eft_config_types import ActuatorSetup, TableSetup
from hybridlab.plants.eft_table import EFTShakeTable
from hybridlab.plants.force_actuator import ForceActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, excitation_samples, method, read_limits

TABLE_1: dict[str, dict[str, float]] = {
    "eft_no_damper": {"mass": 1.02 * 4590, "stiffness": 1533e3, "damping": 0.35e3,
                      "friction": 4.45},
    "eft_two_dampers": {"mass": 1.02 * 4590, "stiffness": 1519e3, "damping": 13.84e3,
                        "friction": 0.0},
    "table_no_damper": {"mass": 4590.0, "stiffness": 1510e3, "damping": 0.53e3,
                        "friction": 4.45},
    "table_two_dampers": {"mass": 4590.0, "stiffness": 1510e3, "damping": 15.42e3,
                          "friction": 35.6},
}  # fmt: skip
"""003 Table 1 with the masses of "Test Structure" (4590 kg; 2 % more in EFT)."""


@dataclass(frozen=True)
class EFTFrame:
    """The frame's mass (kg) and its restoring force (:class:`~hybridlab.devices.frame.Frame`)."""

    mass: float
    restoring: Frame

    @property
    def natural_frequency(self) -> float:
        """``√(k/m)/2π`` (Hz) of the linear frame."""
        return float(np.sqrt(self.restoring.stiffness / self.mass) / (2 * np.pi))

    @property
    def damping_ratio(self) -> float:
        """``c/(2√(k m))`` of the linearised frame."""
        return self.restoring.linear_damping() / (
            2 * np.sqrt(self.restoring.stiffness * self.mass)
        )


_FRAME = {
    "case": Field("str", "custom", choices=("custom", *TABLE_1)),
    "mass": Field("mass", None),
    "stiffness": Field("stiffness", None),
    "damping": Field("damping", None),
    "damping_ratio": Field("ratio", None),
    "friction": Field("force", None),
    "columns": Field("str", "linear", choices=tuple(COLUMNS)),
    "yield_displacement": Field("length", 0.019),
    "post_yield_ratio": Field("ratio", 0.02),
    "taylor_c": Field("damping", 0.0),
    "taylor_alpha": Field("dimensionless", 1.0),
    "taylor_count": Field("int", 0),
    "shock_c_positive": Field("damping", 0.0),
    "shock_c_negative": Field("damping", 0.0),
    "shock_alpha": Field("dimensionless", 1.0),
    "shock_forward": Field("int", 0),
    "shock_reversed": Field("int", 0),
}


def read_frame(ctx: Context) -> EFTFrame:
    """``[frame]``: a Table 1 case and/or values; ``damping_ratio`` instead of ``damping``."""
    v = ctx.values("frame", _FRAME, required=True)
    base = TABLE_1.get(v["case"], {})
    for name in ("mass", "stiffness", "damping", "friction"):
        if v[name] is None and name in base:
            v[name] = base[name]
    for name in ("mass", "stiffness"):
        if v[name] is None or not v[name] > 0:
            raise ConfigError(f"frame.{name}", v[name], "a positive value (or a Table 1 case)")
    if v["damping_ratio"] is not None:  # replaces the case's damping
        v["damping"] = 2 * v["damping_ratio"] * np.sqrt(v["stiffness"] * v["mass"])
    restoring = Frame(
        stiffness=v["stiffness"],
        damping=v["damping"] or 0.0,
        columns=v["columns"],
        yield_displacement=v["yield_displacement"],
        post_yield_ratio=v["post_yield_ratio"],
        taylor_c=v["taylor_c"],
        taylor_alpha=v["taylor_alpha"],
        taylor_count=v["taylor_count"],
        shock_c_positive=v["shock_c_positive"],
        shock_c_negative=v["shock_c_negative"],
        shock_alpha=v["shock_alpha"],
        shock_forward=v["shock_forward"],
        shock_reversed=v["shock_reversed"],
        friction=v["friction"] or 0.0,
    )
    return EFTFrame(v["mass"], restoring)


FIELDS = (
    ("mode", "1"), ("velocity", "1"), ("spool", "1"), ("force", "1"),
    ("load_cell_gain", "V/N"), ("mass_estimate", "kg"), ("comp", "1"),
)  # fmt: skip
"""The header of :func:`eft_step`'s row (:class:`~hybridlab.contracts.Pack`): the mode
(−1 the shake table, 0 EFT without compensation, 1 with it), the channel indices of the
measured frame velocity, spool opening and applied force, the load cell's gain
``g_lc``, ``m_est`` and where the compensation's row starts."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.mass_estimate]``)."""
EFT_OUTPUTS = (
    ("ground_acceleration", "m/s^2"), ("effective_force_command", "N"),
    ("compensation_voltage", "V"),
)  # fmt: skip
"""The outputs of :func:`eft_step`: the ground acceleration, ``P_eff`` and the velocity
feedback's compensation voltage."""
OUT = offsets(EFT_OUTPUTS)
"""Indices of the :data:`EFT_OUTPUTS` (``out[OUT.compensation_voltage]``)."""


class EFTTest:
    """EFT or its shake-table twin as a compiled method (module docstring).

    Parameters
    ----------
    side
        The lab: the force actuator on the frame (EFT) or the shake table.
    ground_acceleration
        ``(N,)`` or ``(B, N)`` record (m/s²).
    dt
        Sample time (s).
    frame
        The frame (for its mass and the report).
    compensation
        The velocity-feedback compensation (EFT only).
    mass_estimate
        ``m_est`` of ``P_eff`` (kg); default the frame's mass.
    limits, ramp_time
        Trip limits and the ramp-down time (s).
    """

    summary = (
        ("frame_displacement", 1e3, "mm"),
        ("applied_force", 1e-3, "kN"),
        ("spool_opening", 1e2, "%"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.eft", "eft_step", "eft_reset")
    command_outputs: tuple[str | None, ...] = ()
    output_channels = channels(EFT_OUTPUTS)
    batch = 1

    def __init__(
        self,
        side: VirtualLab,
        ground_acceleration: np.ndarray,
        dt: float,
        frame: EFTFrame,
        compensation: VelocityFeedbackCompensation | None = None,
        mass_estimate: float | None = None,
        limits: list | None = None,
        ramp_time: float = 0.2,
    ) -> None:
        self.side = side
        self.table = isinstance(side.plant, EFTShakeTable)
        self.name = "shake_table_frame" if self.table else "eft"
        self.excitation = np.ascontiguousarray(np.atleast_2d(ground_acceleration))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.frame = frame
        self.compensation = compensation
        self.mass_estimate = frame.mass if mass_estimate is None else mass_estimate
        self.limits = list(limits or [])
        self.ramp_time = ramp_time
        self.integrators: list = []
        self.attributes: dict[str, object] = {
            "frame_frequency_hz": frame.natural_frequency,
            "frame_damping_ratio": frame.damping_ratio,
            "compensation": "table" if self.table else getattr(compensation, "mode", "none"),
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        f, z = self.frame.natural_frequency, self.frame.damping_ratio * 100
        what = "shake-table test" if self.table else "effective force test"
        return f"{what} of a {f:.3f} Hz, {z:.2f} % frame; {self.side.title}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`eft_step`."""
        pack = Pack(tuple(name for name, _ in FIELDS), self.batch)
        channels = self.side.measurement_channels
        plant = self.side.plant
        if not isinstance(plant, ForceActuator):  # the shake table
            pack.add("mode", -1.0)
            for name in ("velocity", "spool", "force"):
                pack.add(name, 0)
            pack.add("load_cell_gain", 0.0)
            pack.add_block("comp", np.zeros((self.batch, 1)))
        else:
            comp = self.compensation
            pack.add("mode", 0.0 if comp is None else 1.0)
            pack.add("velocity", channel_index(channels, "frame_velocity"))
            pack.add("spool", channel_index(channels, "spool_opening"))
            pack.add("force", channel_index(channels, "applied_force"))
            pack.add("load_cell_gain", plant.hydraulics.load_cell_gain)
            block = comp.parameters(self.batch) if comp else np.zeros((self.batch, 1))
            pack.add_block("comp", block)
        pack.add("mass_estimate", self.mass_estimate)
        return pack.array(), 2


@njit(cache=True)
def eft_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: steps 1–4 of the module docstring (the table: the record itself)."""
    peff = -p[P.mass_estimate] * ag[k]
    out[OUT.ground_acceleration] = ag[k]
    out[OUT.effective_force_command] = peff
    if p[P.mode] < 0.0:  # shake table
        out[OUT.compensation_voltage] = 0.0
        command[0] = ag[k]
        return
    comp = 0.0
    if p[P.mode] > 0.0:
        comp = velocity_feedback_step(
            p[int(p[P.comp]) :], s,
            measured[int(p[P.velocity])], measured[int(p[P.spool])], measured[int(p[P.force])],
        )  # fmt: skip
    out[OUT.compensation_voltage] = comp
    command[0] = p[P.load_cell_gain] * peff + comp


def _build(ctx: Context) -> EFTTest:
    frame = read_frame(ctx)
    ag = excitation_samples(ctx, ctx.build("excitation"))
    lab = ctx.build("lab")
    extra = ctx.values("eft", {"mass_estimate": Field("mass", None)})
    if isinstance(lab, TableSetup):
        if ctx.table("compensation", required=False):
            raise ConfigError("compensation", "(table)", "no [compensation] on a shake table")
        table = lab.table(ctx.dt, frame.mass, extra["mass_estimate"])
        limits = read_limits(ctx, table.limit_kinds, table.limit_presets)
        ramp = limits.pop("ramp_time")
        side = VirtualLab(table, frame.restoring)
        return EFTTest(side, ag, ctx.dt, frame, None, extra["mass_estimate"],
                       table.limits(limits), ramp)  # fmt: skip
    if not isinstance(lab, ActuatorSetup) or lab.mode != "force":
        raise ConfigError("lab.type", ctx.table("lab").get("type"),
                          "'eft_actuator' in mode 'force', or 'eft_shake_table'")  # fmt: skip
    comp = read_compensation(ctx, lab.hydraulics)
    side = lab.lab(ctx.dt, frame.mass, frame.restoring)
    limits = read_limits(ctx, ForceActuator.limit_kinds, ForceActuator.limit_presets)
    ramp = limits.pop("ramp_time")
    return EFTTest(side, ag, ctx.dt, frame, comp, extra["mass_estimate"],
                   side.plant.limits(limits), ramp)  # fmt: skip


def _either(ctx: Context) -> EFTTest | ShearFrameTest:
    """The single-story ``[frame]`` or the lumped multi-story ``[shear_frame]``."""
    if ctx.table("shear_frame", required=False):
        if ctx.table("frame", required=False):
            raise ConfigError("shear_frame", "(table)", "[frame] or [shear_frame], not both")
        return _build_shear(ctx)
    return _build(ctx)


@method("eft", ("excitation", "frame", "shear_frame", "lab", "compensation", "eft", "limits"))
def _eft(ctx: Context) -> EFTTest | ShearFrameTest:
    """``[run] method = "eft"``: the effective force test (or, with ``eft_shake_table``,
    the shake-table test of the same frame)."""
    return _either(ctx)


@method("shake_table_frame", ("excitation", "frame", "shear_frame", "lab", "eft", "limits"))
def _table(ctx: Context) -> EFTTest | ShearFrameTest:
    """``[run] method = "shake_table_frame"``: the frame on the shake table (EFT's twin)."""
    if ctx.table("lab").get("type") != "eft_shake_table":
        raise ConfigError("lab.type", ctx.table("lab").get("type"), "'eft_shake_table'")
    return _either(ctx)
