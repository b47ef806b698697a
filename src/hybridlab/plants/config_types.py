"""TOML types of the physical side: ``[lab] type = …`` (a virtual lab of this package).

- ``ideal``: the IFDL rig driven by an ideal, optionally delayed force (000 §5.4, §3.5),
  optionally with a stroke-centring loop on the shaker (``washout``, a corner frequency);
- ``ifdl``: the IFDL rig with the velocity-mode shaker of 000 Eq. (4.7), its motor-force
  saturation, the D/A of the command (16 bit, ±10 V, 000 Table 2.9) and, with a
  ``[sensors]`` table, the sensors of 000 §2.3 with the A/D of Table 2.8;
- ``actuator``: an ideal displacement-controlled actuator (actuator RTHS);
- ``servo_hydraulic``: the RTHS benchmark's linear servo-hydraulic actuator with its moving
  mass and the benchmark's measurement noise (:mod:`hybridlab.plants.servo_hydraulic`);
  the transfer-function coefficients are plain numbers in SI units, as the benchmark
  states them;
- ``servo_hydraulic_nonlinear``: the nonlinear form (spool, orifice flow, oil column);
- ``delayed_actuator``: an ideal actuator ``delay_samples`` whole samples late;
- ``shake_table``: the shake table of :mod:`hybridlab.plants.shake_table` (a second-order
  lag with a pure delay); ``numerical``: the ideal table, with the same keys.

The sides across a link (``remote``, ``openfresco_target``, ``udp_frames``, ``multi_site``)
register in :mod:`hybridlab.net.config_types`.
"""

from __future__ import annotations

from typing import Any

from hybridlab.errors import ConfigError
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.delayed_actuator import DelayedActuator
from hybridlab.plants.ifdl import SHAKER_MASS_TABLE_2_7, TABLE_5_1_LIMITS, IFDLRig, IFDLSlab
from hybridlab.plants.sensors import IFDL_SENSOR_SENSITIVITY, SensorChannel
from hybridlab.plants.servo_hydraulic import (
    BENCHMARK_NOISE,
    NonlinearServoHydraulicActuator,
    ServoHydraulicActuator,
)
from hybridlab.plants.shake_table import ShakeTable
from hybridlab.plants.shaker import VelocityModeShaker
from hybridlab.plants.transfer_kind import TransferSystem
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, part

_SLAB = {
    "mass": Field("mass", 24.853e3),
    "frequency": Field("frequency", 0.55),
    "damping_ratio": Field("ratio", 0.0386),
}
_SENSORS = {
    "bits": Field("int", 12),
    "full_scale": Field("voltage", 10.0),
    "noise": Field("table", {}),
    "seed": Field("int", 0),
}
_NOISE_KINDS = {
    "damper_force": "force",
    "slab_displacement": "length",
    "slab_velocity": "velocity",
    "slab_acceleration": "acceleration",
    "shaker_relative_velocity": "velocity",
    "shaker_relative_displacement": "length",
}


def _slab(v: dict[str, Any], ctx: Context) -> IFDLSlab:
    values = ctx.read(v["slab"], "lab.slab", _SLAB)
    v["slab"] = values
    return IFDLSlab(**values)


_SHAKE_TABLE = {
    "frequency": Field("frequency", 20.0),
    "damping_ratio": Field("ratio", 0.7),
    "delay": Field("time", 0.03),
}


@part("lab", "shake_table", _SHAKE_TABLE, pure=False)
def _shake_table_lab(v: dict[str, Any], ctx: Context) -> Any:
    return VirtualLab(
        ShakeTable(ctx.dt, v["frequency"], v["damping_ratio"], v["delay"], ideal=False)
    )


@part("lab", "numerical", _SHAKE_TABLE, pure=False)
def _numerical(v: dict[str, Any], ctx: Context) -> Any:
    """The ideal table; the shake table's keys are accepted (and not used) so that one
    test file runs both ways by changing ``type`` alone."""
    return VirtualLab(ShakeTable(ctx.dt, ideal=True))


@part(
    "lab",
    "ideal",
    {
        "slab": Field("table", {}),
        "shaker_mass": Field("mass", SHAKER_MASS_TABLE_2_7),
        "delay": Field("time", 0.0),
        "washout": Field("frequency", 0.0),
    },
    pure=False,
)
def _ideal(v: dict[str, Any], ctx: Context) -> VirtualLab:
    if ctx.table("sensors", required=False):
        raise ConfigError("sensors", "(table)", "no [sensors] with the ideal lab")
    rig = IFDLRig(_slab(v, ctx), v["shaker_mass"], ctx.dt, delay=v["delay"], washout=v["washout"])
    return VirtualLab(rig)


@part(
    "lab",
    "ifdl",
    {
        "slab": Field("table", {}),
        "shaker_mass": Field("mass", SHAKER_MASS_TABLE_2_7),
        "shaker": Field("str", "eq_4_7", choices=("eq_4_7",)),
        "motor_force": Field("force", TABLE_5_1_LIMITS["motor_force"]),
    },
    pure=False,
)
def _ifdl(v: dict[str, Any], ctx: Context) -> VirtualLab:
    rig = IFDLRig(
        _slab(v, ctx),
        v["shaker_mass"],
        ctx.dt,
        shaker=VelocityModeShaker(ctx.dt),
        motor_force=v["motor_force"],
    )
    if not ctx.table("sensors", required=False):
        return VirtualLab(rig)
    sv = ctx.values("sensors", _SENSORS)
    noise = {}
    for name, value in sv["noise"].items():
        if name not in _NOISE_KINDS:
            raise ConfigError(f"sensors.noise.{name}", value, "one of " + ", ".join(_NOISE_KINDS))
        noise[name] = ctx.quantity(value, _NOISE_KINDS[name], f"sensors.noise.{name}")
    sv["noise"] = noise
    sensors = {
        name: SensorChannel(sens, noise.get(name, 0.0), sv["full_scale"], sv["bits"])
        for name, sens in IFDL_SENSOR_SENSITIVITY.items()
    }
    dac = {"shaker_command_voltage": SensorChannel(1.0, 0.0, full_scale=10.0, bits=16)}
    return VirtualLab(rig, None, sensors, dac, seed=sv["seed"])


@part("lab", "actuator", {}, pure=False)
def _actuator(v: dict[str, Any], ctx: Context) -> VirtualLab:
    return VirtualLab(IdealActuator(ctx.dt))


_SERVO_SENSORS = {
    "displacement_noise": Field("length", BENCHMARK_NOISE["actuator_displacement"]),
    "force_noise": Field("force", BENCHMARK_NOISE["specimen_force"]),
    "seed": Field("int", 0),
    "substeps": Field("int", 1),
}


def _servo_lab(plant: TransferSystem, v: dict[str, Any]) -> VirtualLab:
    """The actuator with the benchmark's sensors: additive noise only, no range or A/D
    (the benchmark's A/D and D/A belong to its controller)."""
    sensors = {
        "actuator_displacement": SensorChannel(1.0, v["displacement_noise"], 1e9, 0),
        "specimen_force": SensorChannel(1.0, v["force_noise"], 1e12, 0),
    }
    return VirtualLab(plant, None, sensors, seed=v["seed"])


_LINEAR = {
    "a1_beta0": Field("dimensionless", 2.1283e13),
    "a2": Field("dimensionless", 4.2297e6),
    "a3": Field("dimensionless", 3.3),
    "beta1": Field("dimensionless", 425.0),
    "beta2": Field("dimensionless", 9.9976e4),
    "gain": Field("dimensionless", 1.0261),
    "moving_mass": Field("mass", 29.13),
}


@part("lab", "servo_hydraulic", {**_LINEAR, **_SERVO_SENSORS}, pure=False)
def _servo_hydraulic(v: dict[str, Any], ctx: Context) -> VirtualLab:
    plant = ServoHydraulicActuator(ctx.dt, **{k: v[k] for k in _LINEAR}, substeps=v["substeps"])
    return _servo_lab(plant, v)


_NONLINEAR = {
    "kp": Field("dimensionless", 1.0),
    "valve_gain": Field("dimensionless", 1.0),
    "valve_frequency": Field("angular_frequency", 316.19),
    "valve_damping": Field("ratio", 0.6721),
    "flow_gain": Field("dimensionless", 0.05033),
    "supply_pressure": Field("pressure", 20.7e6),
    "area": Field("area", 1.0e-3),
    "bulk_modulus": Field("pressure", 6.9e8),
    "volume": Field("volume", 6.5253e-4),
    "leakage": Field("leakage", 7.802e-13),
    "gain": Field("dimensionless", 1.0261),
    "moving_mass": Field("mass", 29.13),
}


@part(
    "lab",
    "servo_hydraulic_nonlinear",
    {**_NONLINEAR, **_SERVO_SENSORS, "substeps": Field("int", 2)},
    pure=False,
)
def _servo_hydraulic_nonlinear(v: dict[str, Any], ctx: Context) -> VirtualLab:
    plant = NonlinearServoHydraulicActuator(
        ctx.dt, **{k: v[k] for k in _NONLINEAR}, substeps=v["substeps"]
    )
    return _servo_lab(plant, v)


@part("lab", "delayed_actuator", {"delay_samples": Field("int", 0)}, pure=False)
def _delayed_actuator(v: dict[str, Any], ctx: Context) -> VirtualLab:
    return VirtualLab(DelayedActuator(ctx.dt, v["delay_samples"]))
