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
- ``remote``: one of these served by ``hybridlab lab serve`` in another process or on
  another machine (:mod:`hybridlab.net.remote`);
- ``openfresco_target``: one of these behind an OpenFresco predictor–corrector target
  (``ECSpeedgoat``/``ECxPCtarget``-style; :mod:`hybridlab.net.openfresco`).
- ``udp_frames``: a lab's own real-time controller exchanging raw UDP frames of a declared
  byte layout (:mod:`hybridlab.net.udp_frames`).
- ``multi_site``: several of these in one test, one table each under ``[lab.sides.NAME]``
  (an in-process side's own ``specimen`` table in it), in the order of the structure's
  devices (:mod:`hybridlab.net.multi_site`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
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
from hybridlab.plants.shaker import VelocityModeShaker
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


def _servo_lab(plant: object, v: dict[str, Any]) -> VirtualLab:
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


@part(
    "lab",
    "remote",
    {
        "rig": Field("table"),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "deadline": Field("time", None),
        "max_lost": Field("int", 5),
        "secret_env": Field("str", ""),
        "secret_file": Field("str", ""),
    },
    pure=False,
)
def _remote(v: dict[str, Any], ctx: Context) -> Any:
    """A lab served by ``hybridlab lab serve`` (:mod:`hybridlab.net.remote`); ``rig`` is
    the served lab's own ``[lab]`` table; ``deadline`` defaults to ``run.dt``; the secret
    is read from the environment variable ``secret_env`` names, or from ``secret_file``
    (relative to the test file; readable by its owner only)."""
    from hybridlab.net.remote import RemoteLab, secret_from_env, secret_from_file

    if v["rig"].get("type") == "remote":
        raise ConfigError("lab.rig.type", "remote", "the type of the served lab")
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    deadline = ctx.dt if v["deadline"] is None else v["deadline"]
    if v["secret_env"] and v["secret_file"]:
        raise ConfigError("lab.secret_file", v["secret_file"], "no file when secret_env is set")
    if v["secret_file"]:
        path = Path(v["secret_file"]).expanduser()
        secret = secret_from_file(path if path.is_absolute() else ctx.base_dir / path)
    else:
        secret = secret_from_env(v["secret_env"])
    return RemoteLab(rig, v["host"], v["port"], ctx.dt, deadline, v["max_lost"], secret)


@part(
    "lab",
    "openfresco_target",
    {
        "rig": Field("table"),
        "output": Field("str", many=True),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "transport": Field("str", "tcp", choices=("tcp", "udp")),
        "deadline": Field("time", None),
        "max_lost": Field("int", 3),
        "relative_control": Field("str", (), many=True),
        "relative_daq": Field("str", (), many=True),
    },
    pure=False,
)
def _openfresco_target(v: dict[str, Any], ctx: Context) -> Any:
    """The FE side of an OpenFresco predictor–corrector target
    (:mod:`hybridlab.net.openfresco`); ``rig`` is the target's physical side (its
    commands are the trial control points), ``output`` names its channels in daq order;
    ``deadline`` (to reach each target) defaults to ten FE steps."""
    from hybridlab.net.openfresco import OpenFrescoTarget

    if v["rig"].get("type") in ("remote", "openfresco_target"):
        raise ConfigError("lab.rig.type", v["rig"].get("type"), "the type of the target's lab")
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    deadline = 10 * ctx.dt if v["deadline"] is None else v["deadline"]
    return OpenFrescoTarget(
        rig, list(v["output"]), v["host"], v["port"], v["transport"], deadline, v["max_lost"],
        ctx.dt, tuple(v["relative_control"]), tuple(v["relative_daq"]),
    )  # fmt: skip


@part(
    "lab",
    "udp_frames",
    {
        "rig": Field("table"),
        "layout": Field("str", ""),
        "frames": Field("table", {}),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "local_port": Field("int", 0),
        "deadline": Field("time", None),
        "on_lost": Field("str", "hold", choices=("hold", "trip")),
        "max_lost": Field("int", 5),
        "watchdog": Field("time", 0.05),
    },
    pure=False,
)
def _udp_frames(v: dict[str, Any], ctx: Context) -> Any:
    """A controller exchanging raw UDP frames (:mod:`hybridlab.net.udp_frames`); ``rig`` is
    the controlled rig's ``[lab]`` table; the frames are the file ``layout`` (relative to
    the test file, e.g. ``controllers/ifdl_shaker.toml``) or the inline table ``frames``
    (:mod:`hybridlab.net.layout`); ``deadline`` defaults to ``run.dt``."""
    from hybridlab.net.layout import read_layout
    from hybridlab.net.udp_frames import UdpFramesLab

    if v["rig"].get("type") in ("remote", "udp_frames"):
        raise ConfigError("lab.rig.type", v["rig"]["type"], "the type of the controlled rig")
    if bool(v["layout"]) == bool(v["frames"]):
        raise ConfigError("lab.layout", v["layout"] or "(missing)",
                          "either a layout file (layout = 'controllers/….toml') or an inline "
                          "[lab.frames] table")  # fmt: skip
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    source = v["frames"] or v["layout"]
    layout = read_layout(source, rig.command_channels, rig.truth_channels, ctx.base_dir,
                         "lab.frames" if v["frames"] else "lab.layout")  # fmt: skip
    deadline = ctx.dt if v["deadline"] is None else v["deadline"]
    return UdpFramesLab(rig, layout, v["host"], v["port"], v["local_port"], ctx.dt, deadline,
                        v["on_lost"], v["max_lost"], v["watchdog"])  # fmt: skip


@part("lab", "multi_site", {"sides": Field("table")}, pure=False)
def _multi_site(v: dict[str, Any], ctx: Context) -> Any:
    """Several physical sides in one test (:mod:`hybridlab.net.multi_site`): each table of
    ``sides`` is a ``[lab]`` table of its own, with the ``specimen`` table of an
    in-process side."""
    from hybridlab.net.multi_site import MultiSite

    sides = {}
    for name, table in v["sides"].items():
        key = f"lab.sides.{name}"
        if not isinstance(table, dict):
            raise ConfigError(key, table, "a [lab] table of the side")
        if table.get("type") == "multi_site":
            raise ConfigError(f"{key}.type", "multi_site", "the type of one physical side")
        lab = {k: value for k, value in table.items() if k != "specimen"}
        side = dataclasses.replace(ctx, config={**ctx.config, "lab": lab}).build("lab")
        if "specimen" in table:
            own = dataclasses.replace(ctx, config={**ctx.config, "specimen": table["specimen"]})
            side = side.with_specimen(own.build("specimen"))
        elif not getattr(side, "remote", False):
            raise ConfigError(f"{key}.specimen", "(missing)", "the specimen of an in-process side")
        sides[name] = side
    return MultiSite(sides, ctx.dt)
