"""Effective force testing of a lumped multi-story frame, and its shake-table twin.

The ``[shear_frame]`` variant of ``[run] method = "eft"`` (and ``"shake_table_frame"``,
:mod:`hybridlab.methods.eft`, which dispatches to :func:`_build_shear`): floor masses and
one story per floor, bottom up, on the lab of
:class:`~hybridlab.plants.eft_shear_frame.ShearFrameLab`. Every floor has its own actuator
applying ``P_eff,i = −m_est,i ẍ_g`` with its own velocity-feedback compensation (003
Eq. (1), Fig. 2(b)); on the shake table the command is the record ``ẍ_g``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.contracts import Pack
from hybridlab.control.velocity_feedback import STATE_SIZE as LEAD_STATE
from hybridlab.control.velocity_feedback import (
    VelocityFeedbackCompensation,
    velocity_feedback_step,
)
from hybridlab.devices.frame import COLUMNS, Frame
from hybridlab.errors import ConfigError
from hybridlab.methods.eft_compensation import eft_reset as eft_reset  # the kernel's reset
from hybridlab.methods.eft_compensation import read_compensation
from hybridlab.parts import channels, layout, offsets, slot
from hybridlab.plants.eft_config_types import ActuatorSetup, TableSetup
from hybridlab.plants.eft_shear_frame import PER_FLOOR, ShearFrameLab, T
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, excitation_samples, read_limits

_SHEAR_FRAME = {
    "masses": Field("mass", many=True),
    "stiffnesses": Field("stiffness", many=True),
    "dampings": Field("damping", None, many=True),
    "frictions": Field("force", None, many=True),
    "columns": Field("str", "linear", choices=tuple(COLUMNS)),
    "yield_displacements": Field("length", None, many=True),
    "post_yield_ratio": Field("ratio", 0.02),
}


def read_shear_frame(ctx: Context) -> tuple[list[float], list[Frame]]:
    """``[shear_frame]``: floor masses and one story (stiffness, damping, friction,
    columns) per floor, bottom up."""
    v = ctx.values("shear_frame", _SHEAR_FRAME, required=True)
    n = len(v["masses"])
    for key in ("stiffnesses", "dampings", "frictions", "yield_displacements"):
        if v[key] is not None and len(v[key]) != n:
            raise ConfigError(f"shear_frame.{key}", list(v[key]), f"{n} values, one per story")
    if not np.all(np.asarray(v["stiffnesses"]) > 0) or not np.all(np.asarray(v["masses"]) > 0):
        raise ConfigError("shear_frame.masses", list(v["masses"]), "positive masses, stiffnesses")
    stories = [
        Frame(
            stiffness=float(v["stiffnesses"][i]),
            damping=0.0 if v["dampings"] is None else float(v["dampings"][i]),
            columns=v["columns"],
            yield_displacement=0.019
            if v["yield_displacements"] is None
            else float(v["yield_displacements"][i]),
            post_yield_ratio=v["post_yield_ratio"],
            friction=0.0 if v["frictions"] is None else float(v["frictions"][i]),
        )
        for i in range(n)
    ]
    return [float(m) for m in v["masses"]], stories


SHEAR_FIELDS = (
    ("mode", "1"), ("floors", "1"), ("load_cell_gain", "V/N"), ("mass_estimate", "1"),
    ("comp", "1"),
)  # fmt: skip
"""The header of :func:`shear_eft_step`'s row (:class:`~hybridlab.contracts.Pack`): the
mode (−1 the shake table, 0 EFT without compensation, 1 with it), the floors, the load
cell's gain ``g_lc``, then where the floors' ``m_est,i`` and the compensation's row
start."""
P = offsets(SHEAR_FIELDS)
"""Indices of the :data:`SHEAR_FIELDS` in a row (``p[P.floors]``)."""
SHEAR_EFT_OUTPUTS = (
    ("ground_acceleration", "m/s^2"), ("effective_force_command", "N", "floors"),
    ("compensation_voltage", "V", "floors"),
)  # fmt: skip
"""The outputs of :func:`shear_eft_step`: the ground acceleration, each floor's ``P_eff``
and compensation voltage."""
SHEAR_OUT = layout(SHEAR_EFT_OUTPUTS, ("floors",))
"""Where the :data:`SHEAR_EFT_OUTPUTS` start for ``(n,)``."""


class ShearFrameTest:
    """EFT of a lumped multi-story frame, one actuator per floor with its own
    compensation (``P_eff,i = −m_est,i ẍ_g``), or its shake-table twin.

    Parameters
    ----------
    plant
        The frame with its actuators or its table (in a virtual lab of its own).
    ground_acceleration
        ``(N,)`` or ``(B, N)`` record (m/s²).
    dt
        Sample time (s).
    compensation
        The velocity-feedback compensation of every actuator (EFT only).
    limits, ramp_time
        Trip limits and the ramp-down time (s).
    """

    kernel = ("hybridlab.methods.eft_shear_frame", "shear_eft_step", "eft_reset")
    command_outputs: tuple[str | None, ...] = ()
    batch = 1

    def __init__(
        self,
        plant: ShearFrameLab,
        ground_acceleration: np.ndarray,
        dt: float,
        compensation: VelocityFeedbackCompensation | None = None,
        limits: list | None = None,
        ramp_time: float = 0.2,
    ) -> None:
        self.plant = plant
        self.side = VirtualLab(plant)
        self.table = plant.hydraulics is None
        self.name = "shake_table_frame" if self.table else "eft"
        self.n = plant.n
        self.excitation = np.ascontiguousarray(np.atleast_2d(ground_acceleration))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.compensation = compensation
        self.limits = list(limits or [])
        self.ramp_time = ramp_time
        self.integrators: list = []
        self.output_channels = channels(SHEAR_EFT_OUTPUTS, floors=self.n)
        self.summary = (("floor_displacement_1", 1e3, "mm"), (f"floor_displacement_{self.n}",
                        1e3, "mm"))  # fmt: skip
        self.attributes: dict[str, object] = {
            "floors": self.n,
            "compensation": "table" if self.table else getattr(compensation, "mode", "none"),
        }
        what = "shake-table test" if self.table else "effective force test"
        self.title = f"{what} of a {self.n}-story frame; {plant.title}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`shear_eft_step`."""
        plant = self.plant
        pack = Pack(tuple(name for name, _ in SHEAR_FIELDS), self.batch)
        comp = self.compensation
        pack.add("mode", -1.0 if self.table else (0.0 if comp is None else 1.0))
        pack.add("floors", self.n)
        hydraulics = plant.hydraulics  # None on the table
        pack.add("load_cell_gain", 0.0 if hydraulics is None else hydraulics.load_cell_gain)
        pack.add("mass_estimate", plant.mass_estimates, (self.n,))
        block = comp.parameters(self.batch) if comp else np.zeros((self.batch, 1))
        pack.add_block("comp", block)
        return pack.array(), LEAD_STATE * self.n


@njit(cache=True)
def shear_eft_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` of every floor's actuator (the table: the record itself)."""
    n = int(p[P.floors])
    floors = (n,)
    out[slot(SHEAR_OUT.ground_acceleration, floors)] = ag[k]
    forces = slot(SHEAR_OUT.effective_force_command, floors)
    voltages = slot(SHEAR_OUT.compensation_voltage, floors)
    for i in range(n):
        peff = -p[int(p[P.mass_estimate]) + i] * ag[k]
        out[forces + i] = peff
        comp = 0.0
        if p[P.mode] > 0.0:
            floor = measured[PER_FLOOR * i : PER_FLOOR * (i + 1)]
            comp = velocity_feedback_step(
                p[int(p[P.comp]) :], s[LEAD_STATE * i : LEAD_STATE * (i + 1)],
                floor[T.floor_velocity], floor[T.spool_opening], floor[T.floor_force],
            )  # fmt: skip
        out[voltages + i] = comp
        if p[P.mode] >= 0.0:
            command[i] = p[P.load_cell_gain] * peff + comp
    if p[P.mode] < 0.0:
        command[0] = ag[k]


def _build_shear(ctx: Context) -> ShearFrameTest:
    masses, stories = read_shear_frame(ctx)
    ag = excitation_samples(ctx, ctx.build("excitation"))
    lab = ctx.build("lab")
    extra = ctx.values("eft", {"mass_estimate": Field("mass", None)})
    if extra["mass_estimate"] is not None:
        raise ConfigError("eft.mass_estimate", extra["mass_estimate"], "none with [shear_frame]")
    if isinstance(lab, TableSetup):
        if ctx.table("compensation", required=False):
            raise ConfigError("compensation", "(table)", "no [compensation] on a shake table")
        plant = ShearFrameLab(masses, stories, ctx.dt, table=(lab.frequency, lab.damping_ratio),
                              substeps=lab.substeps)  # fmt: skip
        comp = None
    elif isinstance(lab, ActuatorSetup) and lab.mode == "force":
        plant = ShearFrameLab(masses, stories, ctx.dt, hydraulics=lab.hydraulics,
                              substeps=lab.hydraulics.substeps)  # fmt: skip
        comp = read_compensation(ctx, lab.hydraulics)
    else:
        raise ConfigError("lab.type", ctx.table("lab").get("type"),
                          "'eft_actuator' in mode 'force', or 'eft_shake_table'")  # fmt: skip
    limits = read_limits(ctx, plant.limit_kinds, plant.limit_presets)
    ramp = limits.pop("ramp_time")
    return ShearFrameTest(plant, ag, ctx.dt, comp, plant.limits(limits), ramp)
