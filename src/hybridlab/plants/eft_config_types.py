"""TOML types of the EFT labs (003): ``[lab] type = "eft_actuator"`` and ``"eft_shake_table"``.

- ``eft_actuator``: the servo-hydraulic actuator of 003 in force control (or in stroke
  control, or blocked, for the identification tests) with the reference set of
  ``docs/eft.md``, every value overridable, and additive sensor noise;
- ``eft_shake_table``: the shake table that tracks the record in the reference test of the
  same frame (:class:`~hybridlab.plants.eft_table.EFTShakeTable`).

Each builds the setup of the lab; the EFT method (:mod:`hybridlab.methods.eft`) builds the
lab from it with the frame it carries.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hybridlab.devices.frame import Frame
from hybridlab.errors import ConfigError
from hybridlab.plants.eft_table import EFTShakeTable
from hybridlab.plants.force_actuator import MODES, ForceActuator, ServoHydraulics
from hybridlab.plants.sensors import SensorChannel
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, part


@dataclass(frozen=True)
class ActuatorSetup:
    """The ``[lab] type = "eft_actuator"`` table: the servo-system, its setup, its sensors."""

    hydraulics: ServoHydraulics
    mode: str
    sensors: dict[str, SensorChannel]

    def lab(self, dt: float, mass: float = 0.0, frame: Frame | None = None) -> VirtualLab:
        """The virtual lab of this setup carrying ``frame`` of ``mass`` (kg)."""
        return VirtualLab(ForceActuator(self.hydraulics, dt, mass, self.mode), frame, self.sensors)


@dataclass(frozen=True)
class TableSetup:
    """The ``[lab] type = "eft_shake_table"`` table: the table's tracking."""

    frequency: float
    damping_ratio: float
    substeps: int

    def table(self, dt: float, mass: float, mass_estimate: float | None) -> EFTShakeTable:
        """The table carrying a frame of ``mass`` (kg)."""
        return EFTShakeTable(
            mass, dt, self.frequency, self.damping_ratio, mass_estimate, self.substeps
        )


_HYD_KINDS = {
    "piston_area": "area", "supply_pressure": "pressure", "rated_flow": "flow_rate",
    "valve_gain": "dimensionless", "valve_frequency": "frequency", "valve_damping": "ratio",
    "p_gain": "dimensionless", "d_gain": "time", "bulk_modulus": "pressure",
    "oil_volume": "volume", "leakage": "leakage", "load_cell_full_scale": "force",
    "stroke_full_scale": "length", "flow_scatter": "ratio",
}  # fmt: skip
_NOISE_KINDS = {
    "frame_displacement": "length",
    "frame_velocity": "velocity",
    "applied_force": "force",
    "spool_opening": "dimensionless",
}
"""Measured channels that may carry additive sensor noise (RMS, SI; no range, no A/D)."""


@part(
    "lab",
    "eft_actuator",
    {
        "preset": Field("str", "reference", choices=("reference",)),
        "mode": Field("str", "force", choices=tuple(MODES)),
        **{name: Field(kind, None) for name, kind in _HYD_KINDS.items()},
        "flow_curve": Field("dimensionless", None, many=True),
        "scatter_seed": Field("int", 0),
        "substeps": Field("int", 8),
        "noise": Field("table", {}),
        "noise_seed": Field("int", 0),
    },
)
def _eft_actuator(v: dict[str, Any], ctx: Context) -> ActuatorSetup:
    """The servo-hydraulic actuator of 003 with the reference set (``docs/eft.md``)."""
    changes = {name: v[name] for name in _HYD_KINDS if v[name] is not None}
    if v["flow_curve"] is not None:
        changes["flow_curve"] = tuple(float(q) for q in v["flow_curve"])
    hyd = ServoHydraulics(scatter_seed=v["scatter_seed"], substeps=v["substeps"], **changes)
    for name in _HYD_KINDS:
        v[name] = getattr(hyd, name)
    v["flow_curve"] = list(hyd.flow_curve)
    sensors = {}
    for name, value in v["noise"].items():
        if name not in _NOISE_KINDS:
            raise ConfigError(f"noise.{name}", value, "one of " + ", ".join(_NOISE_KINDS))
        noise = ctx.quantity(value, _NOISE_KINDS[name], f"lab.noise.{name}")
        sensors[name] = SensorChannel(1.0, noise, full_scale=np.inf, bits=0)
    return ActuatorSetup(hyd, v["mode"], sensors)


@part(
    "lab",
    "eft_shake_table",
    {
        "frequency": Field("frequency", 80.0),
        "damping_ratio": Field("ratio", 0.7),
        "substeps": Field("int", 4),
    },
)
def _eft_table(v: dict[str, Any], ctx: Context) -> TableSetup:
    """The shake table's tracking (defaults, not 003's: it gives none)."""
    return TableSetup(v["frequency"], v["damping_ratio"], v["substeps"])
