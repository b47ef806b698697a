"""Test files: TOML in, a ready-to-run test method out.

A test is one TOML file with one table per part — ``[run]``, ``[structure]``,
``[excitation]``, ``[specimen]``, ``[lab]`` (and, for a lab with real dynamics,
``[controller]``, ``[sensors]``, ``[limits]``). Every value may be a plain number (SI) or a
string with a unit (``"30 gal"``, ``"248.53 t"``). A list where one number is expected
makes a batch: one run per element, evaluated in one pass.

Every mistake — an unknown key, a wrong unit, a missing file, a non-numeric value —
raises :class:`~hybridlab.errors.ConfigError` naming the key, the value and what was
expected.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab import integrators, signals, structures
from hybridlab.control.filters import EQ_4_10_GAIN, EQ_4_10_SOS
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import ShakerCompensator
from hybridlab.devices import GavinMRDamper, LinearViscousDamper
from hybridlab.engine.guards import (
    check_memory,
    check_time_step,
    excitation_frequency_warning,
    highest_frequency,
    nyquist_warning,
    samples_per_period_warning,
)
from hybridlab.engine.virtual_lab import VirtualLab
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.methods.ifdl import IFDLTest
from hybridlab.methods.shaker_characterisation import ShakerCharacterisation
from hybridlab.plants.ifdl import SHAKER_MASS_TABLE_2_7, TABLE_5_1_LIMITS, IFDLRig, IFDLSlab
from hybridlab.plants.sensors import IFDL_SENSOR_SENSITIVITY, SensorChannel
from hybridlab.plants.shaker import VelocityModeShaker
from hybridlab.units import parse_quantity

_REQUIRED = object()


@dataclass(frozen=True)
class Field:
    """One key of a configuration table.

    ``kind`` is a quantity kind of :func:`hybridlab.units.parse_quantity`, or one of
    ``"str"``, ``"int"``, ``"bool"``, ``"path"``, ``"table"``. ``batch`` allows a list
    (one value per batch member); ``many`` requires a list (e.g. story stiffnesses).
    """

    kind: str
    default: Any = _REQUIRED
    choices: tuple[str, ...] = ()
    batch: bool = False
    many: bool = False


def _parse_one(key: str, value: Any, spec: Field, base_dir: Path) -> Any:
    kind = spec.kind
    if kind == "str":
        if not isinstance(value, str):
            raise ConfigError(key, value, "a string")
        if spec.choices and value not in spec.choices:
            raise ConfigError(key, value, "one of " + ", ".join(repr(c) for c in spec.choices))
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, value, "a whole number")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(key, value, "true or false")
        return value
    if kind == "path":
        if not isinstance(value, str) or not value:
            raise ConfigError(key, value, "a file path (relative to the test file)")
        path = (base_dir / value).resolve() if not Path(value).is_absolute() else Path(value)
        if not path.is_file():
            raise ConfigError(key, value, f"an existing file (looked for {path})")
        return path
    if kind == "table":
        if not isinstance(value, dict):
            raise ConfigError(key, value, "a table")
        return value
    return parse_quantity(value, kind, key)


def read_table(
    table: Mapping[str, Any], prefix: str, fields: Mapping[str, Field], base_dir: Path
) -> dict[str, Any]:
    """Check and parse one configuration table against its fields.

    Returns the parsed values (SI floats, ``(B,)`` arrays for batch lists) with defaults
    filled in; raises :class:`ConfigError` for unknown keys, missing required keys and bad
    values.
    """
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise ConfigError(
            f"{prefix}.{unknown[0]}", table[unknown[0]], "one of the keys " + ", ".join(fields)
        )
    out: dict[str, Any] = {}
    for name, spec in fields.items():
        key = f"{prefix}.{name}"
        if name not in table:
            if spec.default is _REQUIRED:
                raise ConfigError(key, "(missing)", f"a value for the required key {name!r}")
            out[name] = spec.default
            continue
        value = table[name]
        if spec.many or (spec.batch and isinstance(value, list)):
            if not isinstance(value, list) or not value:
                raise ConfigError(key, value, "a non-empty list")
            items = [_parse_one(f"{key}[{i}]", v, spec, base_dir) for i, v in enumerate(value)]
            out[name] = np.array(items) if spec.kind not in ("str", "path", "table") else items
        else:
            out[name] = _parse_one(key, value, spec, base_dir)
    return out


@contextmanager
def _within(prefix: str) -> Iterator[None]:
    """Give errors raised by a constructor the key of the table they came from."""
    try:
        yield
    except ConfigError as err:
        if err.key.split(".")[0] == prefix.split(".")[0]:
            raise
        raise ConfigError(f"{prefix}.{err.key}", err.value, err.expected) from None


def _section(config: Mapping[str, Any], name: str, required: bool = True) -> dict[str, Any]:
    if name not in config:
        if required:
            raise ConfigError(name, "(missing)", f"a [{name}] table")
        return {}
    value = config[name]
    if not isinstance(value, dict):
        raise ConfigError(name, value, f"a [{name}] table")
    return value


def _typed(section: Mapping[str, Any], prefix: str, types: Mapping[str, Any]) -> str:
    kind = section.get("type")
    if kind not in types:
        raise ConfigError(f"{prefix}.type", kind, "one of " + ", ".join(repr(t) for t in types))
    return str(kind)


# ----------------------------------------------------------------------------- structure

_SDOF = {
    "type": Field("str"),
    "mass": Field("mass"),
    "frequency": Field("frequency"),
    "damping_ratio": Field("ratio"),
}
_SHEAR = {
    "type": Field("str"),
    "masses": Field("mass", many=True),
    "stiffnesses": Field("stiffness", many=True),
    "damping_ratios": Field("ratio", many=True),
    "damper_story": Field("int"),
}
_FROM_FREQ = {
    "type": Field("str"),
    "total_mass": Field("mass"),
    "frequencies": Field("frequency", many=True),
    "damping_ratios": Field("ratio", many=True),
    "damper_story": Field("int"),
}
_FRAME = {k: v for k, v in _FROM_FREQ.items() if k not in ("type", "damper_story")}
_JDS = {
    "type": Field("str"),
    "frame_a": Field("table"),
    "frame_b": Field("table"),
    "floor_a": Field("int"),
    "floor_b": Field("int"),
}


def _check_floor(key: str, floor: int, n: int) -> int:
    if not 1 <= floor <= n:
        raise ConfigError(key, floor, f"a floor number from 1 to {n}")
    return floor - 1


def _frame(
    values: Mapping[str, Any], key: str, device_floors: list[int] | None = None
) -> structures.LinearStructure:
    n = len(values["frequencies"])
    if len(values["damping_ratios"]) != n:
        raise ConfigError(
            f"{key}.damping_ratios", list(values["damping_ratios"]), f"{n} ratios (one per mode)"
        )
    return structures.shear_building_from_frequencies(
        values["total_mass"],
        values["frequencies"],
        values["damping_ratios"],
        device_floors=device_floors,
    )


def build_structure(
    table: Mapping[str, Any], base_dir: Path
) -> tuple[structures.LinearStructure, dict[str, Any], dict[str, str]]:
    """Build the hypothetical structure; returns it, its resolved values and index floors."""
    kind = _typed(table, "structure", {"sdof", "shear_building", "from_frequencies", "jds"})
    index_floors: dict[str, str] = {}
    if kind == "sdof":
        v = read_table(table, "structure", _SDOF, base_dir)
        s = structures.sdof(v["mass"], v["frequency"], v["damping_ratio"])
    elif kind == "shear_building":
        v = read_table(table, "structure", _SHEAR, base_dir)
        n = len(v["masses"])
        for name in ("stiffnesses", "damping_ratios"):
            if len(v[name]) != n:
                raise ConfigError(f"structure.{name}", list(v[name]), f"{n} values (one a floor)")
        story = _check_floor("structure.damper_story", v["damper_story"], n) + 1
        base = structures.shear_building(v["masses"], v["stiffnesses"])
        c = structures.modal_damping(base.mass, base.stiffness, v["damping_ratios"])
        s = structures.shear_building(
            v["masses"], v["stiffnesses"], damping=c, device_floors=[story]
        )
    elif kind == "from_frequencies":
        v = read_table(table, "structure", _FROM_FREQ, base_dir)
        n = len(v["frequencies"])
        story = _check_floor("structure.damper_story", v["damper_story"], n) + 1
        s = _frame(v, "structure", device_floors=[story])
    else:
        v = read_table(table, "structure", _JDS, base_dir)
        fa = read_table(v["frame_a"], "structure.frame_a", _FRAME, base_dir)
        fb = read_table(v["frame_b"], "structure.frame_b", _FRAME, base_dir)
        a = _frame(fa, "structure.frame_a")
        b = _frame(fb, "structure.frame_b")
        ia = _check_floor("structure.floor_a", v["floor_a"], a.n_dof)
        ib = _check_floor("structure.floor_b", v["floor_b"], b.n_dof)
        s = structures.couple(a, b, ia, ib)
        index_floors = {
            f"{a.n_dof}R": f"floor_velocity_{a.n_dof}",
            f"{b.n_dof}R": f"floor_velocity_{a.n_dof + b.n_dof}",
        }
        v = {**v, "frame_a": fa, "frame_b": fb}
    return s, v, index_floors


# ----------------------------------------------------------------------------- excitation

_EXCITATIONS: dict[str, dict[str, Field]] = {
    "sine": {
        "type": Field("str"),
        "amplitude": Field("acceleration", batch=True),
        "frequency": Field("frequency", batch=True),
        "duration": Field("time"),
        "ramp": Field("time", 0.0),
        "phase": Field("dimensionless", 0.0),
    },
    "sweep": {
        "type": Field("str"),
        "amplitude": Field("acceleration"),
        "f_start": Field("frequency"),
        "f_end": Field("frequency"),
        "duration": Field("time"),
        "method": Field("str", "linear", choices=("linear", "log")),
    },
    "white_noise": {
        "type": Field("str"),
        "rms": Field("acceleration"),
        "f_low": Field("frequency"),
        "f_high": Field("frequency"),
        "duration": Field("time"),
        "seed": Field("int", 0),
    },
    "synthetic": {
        "type": Field("str"),
        "peak": Field("acceleration", 0.30),
        "duration": Field("time", 20.0),
        "seed": Field("int", 2024),
    },
    "record": {
        "type": Field("str"),
        "path": Field("path"),
        "column": Field("int", 0),
        "dt": Field("time", None),
        "units": Field("str", None),
        "peak": Field("acceleration", None),
        "duration": Field("time", None),
    },
}


def build_excitation(
    table: Mapping[str, Any], dt: float, base_dir: Path
) -> tuple[np.ndarray, dict[str, Any]]:
    """The ground acceleration ``(B, N)`` of the test at the run's ``dt`` (m/s²).

    A sine may list several amplitudes and/or frequencies: one batch member each.
    """
    kind = _typed(table, "excitation", _EXCITATIONS)
    v = read_table(table, "excitation", _EXCITATIONS[kind], base_dir)
    if kind == "sine":
        batch = _batch_size(v, "excitation")
        amplitudes = np.broadcast_to(v["amplitude"], (batch,))
        frequencies = np.broadcast_to(v["frequency"], (batch,))
        waves = [
            signals.sine(a, f, v["duration"], dt, ramp=v["ramp"], phase=v["phase"]).acceleration
            for a, f in zip(amplitudes, frequencies, strict=True)
        ]
        return np.stack(waves), v
    elif kind == "sweep":
        motion = signals.sweep(
            v["amplitude"], v["f_start"], v["f_end"], v["duration"], dt, method=v["method"]
        )
    elif kind == "white_noise":
        motion = signals.band_limited_white_noise(
            v["rms"], v["f_low"], v["f_high"], v["duration"], dt, seed=v["seed"]
        )
    elif kind == "synthetic":
        motion = signals.kanai_tajimi(v["peak"], v["duration"], 0.005, seed=v["seed"])
        motion = motion.resampled(dt)
    else:
        try:
            motion = signals.load_record(
                v["path"], dt=v["dt"], column=v["column"], units=v["units"]
            )
        except DataFileError as err:
            raise ConfigError(
                "excitation.path", str(v["path"]), f"a readable record ({err})"
            ) from None
        motion = motion.resampled(dt)
        if v["duration"] is not None:
            motion = motion.truncated(v["duration"])
        if v["peak"] is not None:
            motion = motion.scaled_to_peak(v["peak"])
        v["path"] = str(v["path"])
    return motion.acceleration[None, :], v


# ----------------------------------------------------------------------------- specimen

_SPECIMENS: dict[str, dict[str, Field]] = {
    "gavin": {
        "type": Field("str"),
        "parameters": Field("str", "eq_4_6", choices=("eq_4_5", "eq_4_6", "custom")),
        "f0_a": Field("dimensionless", None, batch=True),
        "f0_b": Field("force", None, batch=True),
        "d0": Field("length", None, batch=True),
        "v0": Field("velocity", None, batch=True),
        "k0": Field("stiffness", None, batch=True),
        "c0": Field("damping", None, batch=True),
        "current": Field("current", 0.0, batch=True),
    },
    "viscous": {
        "type": Field("str"),
        "damping": Field("damping", batch=True),
        "current": Field("current", 0.0, batch=True),
    },
}


def build_specimen(table: Mapping[str, Any], base_dir: Path) -> tuple[Any, dict[str, Any]]:
    """The specimen model; its parameters may be batch lists."""
    kind = _typed(table, "specimen", _SPECIMENS)
    v = read_table(table, "specimen", _SPECIMENS[kind], base_dir)
    if kind == "viscous":
        return LinearViscousDamper(v["damping"]), v
    base = GavinMRDamper.eq_4_5() if v["parameters"] == "eq_4_5" else GavinMRDamper.eq_4_6()
    params = {}
    for name in ("f0_a", "f0_b", "d0", "v0", "k0", "c0"):
        given = v[name]
        if given is None:
            if v["parameters"] == "custom":
                raise ConfigError(f"specimen.{name}", "(missing)", "a value (parameters='custom')")
            given = getattr(base, name)
        params[name] = given
        v[name] = given
    for name in ("d0", "v0"):
        if np.any(np.asarray(params[name]) <= 0):
            raise ConfigError(f"specimen.{name}", params[name], "a positive value")
    return GavinMRDamper(**params), v


# ----------------------------------------------------------------------------- lab

_SLAB = {
    "mass": Field("mass", 24.853e3),
    "frequency": Field("frequency", 0.55),
    "damping_ratio": Field("ratio", 0.0386),
}
_LABS: dict[str, dict[str, Field]] = {
    "ideal": {
        "type": Field("str"),
        "slab": Field("table", {}),
        "shaker_mass": Field("mass", SHAKER_MASS_TABLE_2_7),
        "delay": Field("time", 0.0),
    },
    "ifdl": {
        "type": Field("str"),
        "slab": Field("table", {}),
        "shaker_mass": Field("mass", SHAKER_MASS_TABLE_2_7),
        "shaker": Field("str", "eq_4_7", choices=("eq_4_7",)),
        "motor_force": Field("force", TABLE_5_1_LIMITS["motor_force"]),
    },
}
_CONTROLLER = {
    "type": Field("str", "pid", choices=("pid",)),
    "gains": Field(
        "str", "table_5_2", choices=("table_5_2", "table_5_3_sdof", "table_5_3_jds", "custom")
    ),
    **{name: Field("dimensionless", None, batch=True) for name in PIDGains.__dataclass_fields__},
    "prefilter": Field("str", "chebyshev", choices=("chebyshev", "eq_4_10")),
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
_LIMITS = {
    "preset": Field("str", "none", choices=("none", "table_5_1")),
    "slab_stroke": Field("length", None),
    "shaker_stroke": Field("length", None),
    "shaker_velocity": Field("velocity", None),
    "motor_force": Field("force", None),
    "ramp_time": Field("time", 0.2),
}
_COMMAND = {
    "type": Field("str", "white_noise", choices=("white_noise",)),
    "quantity": Field("str", choices=("voltage", "velocity")),
    "f_low": Field("frequency"),
    "f_high": Field("frequency"),
    "duration": Field("time"),
    "seed": Field("int", 0),
}

_RUN = {
    "method": Field("str", "ifdl", choices=("ifdl", "shaker_characterisation")),
    "dt": Field("time", 1e-3),
    "duration": Field("time", None),
    "integrator": Field("str", "rk4", choices=("rk4", "newmark", "exact_zoh", "exact_foh")),
    "log_interval": Field("time", None),
}

_INTEGRATORS: dict[str, Callable[[structures.LinearStructure, float], Any]] = {
    "rk4": integrators.RK4,
    "newmark": integrators.Newmark,
    "exact_zoh": lambda s, dt: integrators.ExactDiscretization(s, dt, ground_hold="zoh"),
    "exact_foh": lambda s, dt: integrators.ExactDiscretization(s, dt, ground_hold="foh"),
}


@dataclass
class PreparedTest:
    """A test ready to run: the method, its step count and the resolved configuration."""

    method: Any
    n_steps: int
    resolved: dict[str, dict[str, Any]] = field(default_factory=dict)
    record_every: int = 1
    """Ticks between recorded samples (``run.log_interval / run.dt``)."""
    warnings: list[str] = field(default_factory=list)
    """Things the user should know before the run (sampling, aliasing)."""

    @property
    def config_text(self) -> str:
        """The resolved configuration as TOML (SI values)."""
        return dump_toml(self.resolved)


def _batch_size(values: Mapping[str, Any], prefix: str) -> int:
    sizes = {k: len(v) for k, v in values.items() if isinstance(v, np.ndarray) and v.ndim == 1}
    distinct = set(sizes.values())
    if len(distinct) > 1:
        raise ConfigError(prefix, sizes, "batch lists of one common length")
    return distinct.pop() if distinct else 1


def build_limits(table: Mapping[str, Any], base_dir: Path) -> tuple[dict[str, float], dict]:
    """Limit values from ``[limits]``: a preset and/or single limits (SI)."""
    if not table:
        return {}, {}
    v = read_table(table, "limits", _LIMITS, base_dir)
    base = TABLE_5_1_LIMITS if v["preset"] == "table_5_1" else {}
    chosen = {}
    for name in ("slab_stroke", "shaker_stroke", "shaker_velocity", "motor_force"):
        value = v[name] if v[name] is not None else base.get(name)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ConfigError(f"limits.{name}", value, "a positive limit")
        chosen[name] = value
    if not v["ramp_time"] >= 0:
        raise ConfigError("limits.ramp_time", v["ramp_time"], "a time of 0 s or more")
    return {k: x for k, x in chosen.items() if x is not None}, {**v, **chosen}


def build_controller(
    table: Mapping[str, Any], dt: float, base_dir: Path
) -> tuple[ShakerCompensator, dict[str, Any]]:
    """The PID + band-pass shaker compensator of 000 Fig. 4.20 from ``[controller]``."""
    v = read_table(table, "controller", _CONTROLLER, base_dir)
    names = list(PIDGains.__dataclass_fields__)
    if v["gains"] == "custom":
        missing = [n for n in names if v[n] is None]
        if missing:
            raise ConfigError(f"controller.{missing[0]}", "(missing)", "a gain (gains='custom')")
        base = {n: v[n] for n in names}
    else:
        preset = getattr(PIDGains, v["gains"])()
        base = {n: (v[n] if v[n] is not None else getattr(preset, n)) for n in names}
    gains = PIDGains(**base)
    v.update(base)
    prefilter = (EQ_4_10_SOS, EQ_4_10_GAIN) if v["prefilter"] == "eq_4_10" else None
    if prefilter is not None and abs(dt - 1e-3) > 1e-12:
        raise ConfigError("controller.prefilter", "eq_4_10", "'chebyshev' (Eq. 4.10 is for 1 ms)")
    return ShakerCompensator(gains, dt, prefilter=prefilter), v


def build_lab(
    config: Mapping[str, Any], specimen: Any, dt: float, base_dir: Path
) -> tuple[VirtualLab, IFDLSlab, float, dict[str, Any]]:
    """The physical side from ``[lab]`` (and ``[sensors]`` for a lab with a shaker)."""
    table = _section(config, "lab", required=False) or {"type": "ideal"}
    kind = _typed(table, "lab", _LABS)
    v = read_table(table, "lab", _LABS[kind], base_dir)
    slab_values = read_table(v["slab"], "lab.slab", _SLAB, base_dir)
    slab = IFDLSlab(**slab_values)
    v["slab"] = slab_values
    if kind == "ideal":
        if "sensors" in config:
            raise ConfigError("sensors", "(table)", "no [sensors] with the ideal lab")
        rig = IFDLRig(slab, v["shaker_mass"], dt, delay=v["delay"])
        return VirtualLab(rig, specimen), slab, v["shaker_mass"], v
    rig = IFDLRig(
        slab, v["shaker_mass"], dt, shaker=VelocityModeShaker(dt), motor_force=v["motor_force"]
    )
    sensors_table = _section(config, "sensors", required=False)
    if not sensors_table:
        return VirtualLab(rig, specimen), slab, v["shaker_mass"], v
    sv = read_table(sensors_table, "sensors", _SENSORS, base_dir)
    noise = {}
    for name, value in sv["noise"].items():
        if name not in _NOISE_KINDS:
            raise ConfigError(f"sensors.noise.{name}", value, "one of " + ", ".join(_NOISE_KINDS))
        noise[name] = parse_quantity(value, _NOISE_KINDS[name], f"sensors.noise.{name}")
    with _within("sensors"):
        sensors = {
            name: SensorChannel(sens, noise.get(name, 0.0), sv["full_scale"], sv["bits"])
            for name, sens in IFDL_SENSOR_SENSITIVITY.items()
        }
    v["sensors"] = {**sv, "noise": noise}
    # the DSP's D/A module: 16 bit over ±10 V (000 Table 2.9)
    dac = {"shaker_command_voltage": SensorChannel(1.0, 0.0, full_scale=10.0, bits=16)}
    return VirtualLab(rig, specimen, sensors, dac, seed=sv["seed"]), slab, v["shaker_mass"], v


def _n_samples(duration: float | None, dt: float, given: int) -> int:
    return given if duration is None else math.floor(duration / dt + 1e-9) + 1


def _prepare_ifdl(config: Mapping[str, Any], run: dict[str, Any], base_dir: Path) -> PreparedTest:
    known = {
        "run",
        "structure",
        "excitation",
        "specimen",
        "lab",
        "controller",
        "sensors",
        "limits",
    }
    _check_tables(config, known)
    dt = run["dt"]
    with _within("structure"):
        structure, s_values, index_floors = build_structure(
            _section(config, "structure"), base_dir
        )
    with _within("excitation"):
        ag, e_values = build_excitation(_section(config, "excitation"), dt, base_dir)
    with _within("specimen"):
        specimen, d_values = build_specimen(_section(config, "specimen"), base_dir)
    batch = _batch_size(d_values, "specimen")
    if ag.shape[0] > 1:
        if batch not in (1, ag.shape[0]):
            raise ConfigError("excitation", ag.shape[0], f"{batch} batch members as [specimen]")
        batch = ag.shape[0]
    with _within("lab"):
        lab, slab, shaker_mass, lab_values = build_lab(config, specimen, dt, base_dir)
    compensator, c_values = None, {}
    if lab.command_channels[0].unit == "V":  # a servo voltage: needs a tracking controller
        compensator, c_values = build_controller(
            _section(config, "controller", required=False), dt, base_dir
        )
        batch = max(batch, _batch_size(c_values, "controller"))
    elif "controller" in config:
        raise ConfigError("controller", "(table)", "no [controller] with the ideal lab")
    limit_values, l_values = build_limits(_section(config, "limits", required=False), base_dir)
    n = _n_samples(run["duration"], dt, ag.shape[1])
    ag = np.concatenate((ag, np.zeros((ag.shape[0], max(0, n - ag.shape[1])))), axis=1)[:, :n]
    integrator = _INTEGRATORS[run["integrator"]](structure, dt)
    check_time_step(integrator)
    warnings = [samples_per_period_warning(highest_frequency(structure), dt)]
    warnings.append(_excitation_warning(e_values, ag, dt))
    method = IFDLTest(
        [integrator],
        ag,
        lab,
        slab,
        shaker_mass,
        batch=batch,
        damper_current=d_values["current"],
        compensator=compensator,
        limits=lab.limits(limit_values),
        ramp_time=l_values.get("ramp_time", 0.2),
    )
    if index_floors:
        method.attributes["index_floors"] = index_floors
    resolved = {
        "run": run,
        "structure": s_values,
        "excitation": {**e_values, "n_samples": int(ag.shape[1])},
        "specimen": d_values,
        "lab": lab_values,
    }
    if "sensors" in lab_values:
        resolved["sensors"] = lab_values.pop("sensors")
    if c_values:
        resolved["controller"] = c_values
    if l_values:
        resolved["limits"] = l_values
    return PreparedTest(
        method=method,
        n_steps=int(ag.shape[1]),
        resolved=resolved,
        warnings=[w for w in warnings if w],
    )


def _excitation_warning(values: Mapping[str, Any], ag: np.ndarray, dt: float) -> str | None:
    """Aliasing: a declared frequency at or above Nyquist, or a record with content there."""
    declared = [values.get(k) for k in ("frequency", "f_end", "f_high")]
    highest = max((float(np.max(f)) for f in declared if f is not None), default=None)
    if highest is not None:
        return excitation_frequency_warning(highest, dt)
    return nyquist_warning(ag, dt)


_TYPICAL_VALUES = 16
"""Values per tick assumed by the memory check made before the test is built."""


def _estimated_samples(config: Mapping[str, Any], run: dict[str, Any], base_dir: Path) -> int:
    """Ticks of the run from ``run.duration`` or ``excitation.duration``, before building."""
    duration = run["duration"]
    table = config.get("excitation")
    if duration is None and isinstance(table, dict) and "duration" in table:
        duration = parse_quantity(table["duration"], "time", "excitation.duration")
    if duration is None or not duration > 0:
        return 0  # the part that reads it reports a bad duration
    return _n_samples(duration, run["dt"], 0)


def _prepare_shaker(
    config: Mapping[str, Any], run: dict[str, Any], base_dir: Path
) -> PreparedTest:
    _check_tables(config, {"run", "command", "specimen", "lab", "controller", "sensors"})
    dt = run["dt"]
    command_table = dict(_section(config, "command"))
    if "rms" not in command_table:
        raise ConfigError("command.rms", "(missing)", "an RMS value such as '1 V' or '20 kine'")
    rms_given = command_table.pop("rms")
    command_values = read_table(command_table, "command", _COMMAND, base_dir)
    with _within("specimen"):
        specimen, d_values = build_specimen(
            _section(config, "specimen", required=False) or {"type": "gavin"}, base_dir
        )
    with _within("lab"):
        lab, _, _, lab_values = build_lab(config, specimen, dt, base_dir)
    if lab.command_channels[0].unit != "V":
        raise ConfigError("lab.type", "ideal", "'ifdl' (a lab with a shaker to characterise)")
    unit_kind = "voltage" if command_values["quantity"] == "voltage" else "velocity"
    rms = parse_quantity(rms_given, unit_kind, "command.rms")
    with _within("command"):
        noise = signals.band_limited_white_noise(
            rms,
            command_values["f_low"],
            command_values["f_high"],
            command_values["duration"],
            dt,
            seed=command_values["seed"],
        )
    command_values["rms"] = rms
    compensator, c_values = None, {}
    if command_values["quantity"] == "velocity":
        compensator, c_values = build_controller(
            _section(config, "controller", required=False), dt, base_dir
        )
    elif "controller" in config:
        raise ConfigError("controller", "(table)", "no [controller] for an open-loop voltage test")
    batch = _batch_size(c_values, "controller") if c_values else 1
    method = ShakerCharacterisation(
        lab, noise.acceleration, dt, compensator=compensator, batch=batch
    )
    resolved = {"run": run, "command": command_values, "specimen": d_values, "lab": lab_values}
    if "sensors" in lab_values:
        resolved["sensors"] = lab_values.pop("sensors")
    if c_values:
        resolved["controller"] = c_values
    return PreparedTest(method=method, n_steps=noise.n, resolved=resolved)


def _check_tables(config: Mapping[str, Any], known: set[str]) -> None:
    unknown = sorted(set(config) - known)
    if unknown:
        tables = ", ".join(f"[{t}]" for t in sorted(known))
        raise ConfigError(unknown[0], "(table)", f"one of the tables {tables}")


def prepare(config: Mapping[str, Any], base_dir: Path) -> PreparedTest:
    """Build the test described by a parsed TOML document."""
    run = read_table(_section(config, "run", required=False), "run", _RUN, base_dir)
    if not run["dt"] > 0:
        raise ConfigError("run.dt", run["dt"], "a positive sample time such as '1 ms'")
    every = 1
    if run["log_interval"] is not None:
        ratio = run["log_interval"] / run["dt"]
        every = round(ratio)
        if every < 1 or abs(ratio - every) > 1e-9 * ratio:
            raise ConfigError(
                "run.log_interval",
                run["log_interval"],
                f"a whole multiple of run.dt = {run['dt']}",
            )
    # refuse a run that cannot fit before its excitation is even built (an estimate: the
    # excitation and its intermediates, and a dozen recorded signals)
    check_memory(
        _estimated_samples(config, run, base_dir),
        1,
        _TYPICAL_VALUES,
        run["dt"],
        log_interval=run["log_interval"],
    )
    if run["method"] == "shaker_characterisation":
        test = _prepare_shaker(config, run, base_dir)
    else:
        test = _prepare_ifdl(config, run, base_dir)
    test.record_every = every
    m = test.method
    n_values = len(m.output_channels) + len(m.side.truth_channels) + len(m.side.sensed)
    check_memory(test.n_steps, m.batch, n_values, run["dt"], log_interval=run["log_interval"])
    return test


def load_test(path: str | Path) -> PreparedTest:
    """Read a TOML test file and build it.

    Raises
    ------
    DataFileError
        When the file does not exist or is not valid TOML.
    ConfigError
        When a value is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: no such test file")
    try:
        config = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text file") from None
    return prepare(config, path.parent)


# ----------------------------------------------------------------------------- TOML out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, np.ndarray | list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{k} = {_toml_value(v)}" for k, v in value.items() if v is not None)
        return "{ " + ", ".join(items) + " }"
    return _toml_value(str(value))


def dump_toml(tables: Mapping[str, Mapping[str, Any]]) -> str:
    """Write tables of scalars, lists and inline tables as TOML text (values in SI)."""
    lines = ["# resolved configuration, SI units"]
    for name, table in tables.items():
        lines.append(f"\n[{name}]")
        lines.extend(
            f"{key} = {_toml_value(value)}" for key, value in table.items() if value is not None
        )
    return "\n".join(lines) + "\n"
