"""Test files: TOML in, a ready-to-run batched test out.

A test is one TOML file with one table per part: ``[run]`` (the method, ``dt``,
``duration``, ``integrator``, ``log_interval``), and the tables its method reads. Each
part registers its ``type`` beside its own code (:mod:`hybridlab.registry`); this layer
knows no part and no method by name. Quantities carry units (``"30 gal"``,
``"248.53 t"``); a bare number for a dimensional key is refused. A list where one number
goes makes a batch: one member per element, lists of one common length.

Every mistake — an unknown key, a wrong unit, a missing file, a non-numeric value —
raises :class:`~hybridlab.errors.ConfigError` naming the key, the value and what was
expected.
"""

from __future__ import annotations

import hashlib
import importlib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from hybridlab.engine.batch import Batch
from hybridlab.engine.clock import check_clock
from hybridlab.engine.guards import (
    check_memory,
    check_time_step,
    excitation_frequency_warning,
    highest_frequency,
    nyquist_warning,
    samples_per_period_warning,
)
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.memory import check_time_step_range
from hybridlab.registry import METHODS, Context, Field, channel_limits
from hybridlab.units import parse_quantity

FAMILIES = ("structures", "signals", "devices", "plants", "net", "control", "methods")
"""Packages whose import registers their TOML types and test methods."""

for _family in FAMILIES:
    importlib.import_module(f"hybridlab.{_family}")

RUN_FIELDS = {
    "method": Field("str", "ifdl", choices=tuple(METHODS)),
    "dt": Field("time", 1e-3),
    "duration": Field("time", None),
    "integrator": Field(
        "str",
        "rk4",
        choices=(
            *("rk4", "newmark", "exact_zoh", "exact_foh", "cr", "central_difference"),
            *("kr_alpha", "explicit_newmark", "hht"),
        ),
    ),
    "log_interval": Field("time", None),
    "energy": Field("bool", True),
}

_TYPICAL_VALUES = 16
"""Values per tick assumed by the memory check made before the test is built."""


@dataclass
class PreparedTest:
    """A test ready to run: the (batched) method and the resolved configuration."""

    method: Any
    n_steps: int
    resolved: dict[str, dict[str, Any]] = field(default_factory=dict)
    record_every: int = 1
    """Ticks between recorded samples (``run.log_interval / run.dt``)."""
    warnings: list[str] = field(default_factory=list)
    """Things the user should know before the run (sampling, aliasing)."""
    schemas: dict[str, dict[str, Field]] = field(default_factory=dict)
    """The fields each table was read with."""

    @property
    def config_text(self) -> str:
        """The resolved configuration as TOML (SI units written out)."""
        return dump_toml(self.resolved, self.schemas)


def _record_every(run: Mapping[str, Any]) -> int:
    if run["log_interval"] is None:
        return 1
    ratio = run["log_interval"] / run["dt"]
    every = round(ratio)
    if every < 1 or abs(ratio - every) > 1e-9 * ratio:
        raise ConfigError(
            "run.log_interval", run["log_interval"], f"a whole multiple of run.dt = {run['dt']}"
        )
    return every


def _estimated_samples(config: Mapping[str, Any], run: Mapping[str, Any]) -> int:
    """Ticks of the run from ``run.duration`` or ``excitation.duration``, before building."""
    duration = run["duration"]
    table = config.get("excitation")
    if duration is None and isinstance(table, dict) and isinstance(table.get("duration"), str):
        duration = parse_quantity(table["duration"], "time", "excitation.duration")
    if duration is None or not duration > 0:
        return 0  # the part that reads it reports a bad duration
    return math.floor(duration / run["dt"] + 1e-9) + 1


def _batch_size(lengths: Mapping[str, int]) -> int:
    distinct = set(lengths.values())
    if len(distinct) > 1:
        listed = ", ".join(f"{k} ({n})" for k, n in lengths.items())
        raise ConfigError("batch", listed, "batch lists of one common length")
    return distinct.pop() if distinct else 1


def _merged(members: list[dict[str, dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Resolved tables of all members: a value common to all, or one per member."""
    out: dict[str, dict[str, Any]] = {}
    for name, table in members[0].items():
        merged = {}
        for key, value in table.items():
            values = [m.get(name, {}).get(key) for m in members]
            same = all(_equal(v, value) for v in values)
            merged[key] = value if same else values
        out[name] = merged
    return out


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    return a == b


def _guards(test: Any, ctx: Context, run: Mapping[str, Any]) -> list[str]:
    """Refuse an unstable time step; warn of poor sampling and aliasing."""
    dt = run["dt"]
    warnings = []
    for integrator in {id(i): i for i in test.integrators}.values():
        check_time_step(integrator)
        warnings.append(samples_per_period_warning(highest_frequency(integrator.structure), dt))
    if ctx.excitation_frequency is not None:
        warnings.append(excitation_frequency_warning(ctx.excitation_frequency, dt))
    elif test.excitation.size:
        warnings.append(nyquist_warning(test.excitation, dt))
    return [w for w in dict.fromkeys(warnings) if w]


def prepare(config: Mapping[str, Any], base_dir: Path) -> PreparedTest:
    """Build the test described by a parsed TOML document, one batch member at a time.

    ``run.dt`` is put on the building context before the first part is built, so that
    every part is built at it; the assembled test is then checked to hold no other time
    step (:func:`hybridlab.engine.clock.check_clock`).
    """
    ctx = Context(config, base_dir)
    run = ctx.values("run", RUN_FIELDS)
    if any(key.startswith("run.") for key in ctx.batch_lists):
        key = next(k for k in ctx.batch_lists if k.startswith("run."))
        raise ConfigError(key, "(a list)", "one value for the whole batch")
    check_time_step_range(run["dt"], "run.dt")
    if run["duration"] is not None and not run["duration"] > 0:
        raise ConfigError("run.duration", run["duration"], "a positive length such as '10 s'")
    every = _record_every(run)
    kind = METHODS[run["method"]]
    unknown = sorted(set(config) - set(kind.tables))
    if "sweep" in unknown:
        raise ConfigError(
            "sweep", "(table)", "a test without [sweep]; run a sweep with `hybridlab sweep`"
        )
    if unknown:
        tables = ", ".join(f"[{t}]" for t in kind.tables)
        raise ConfigError(unknown[0], "(table)", f"one of the tables {tables}")
    # refuse a run that cannot fit before its excitation is even built (an estimate: the
    # excitation and its intermediates, and a dozen recorded signals)
    check_memory(
        _estimated_samples(config, run),
        1,
        _TYPICAL_VALUES,
        run["dt"],
        log_interval=run["log_interval"],
    )
    ctx.dt = run["dt"]
    first = kind.build(ctx)
    first.limits = [*first.limits, *channel_limits(ctx, first.side)]
    batch = _batch_size(ctx.batch_lists)
    members, resolved = [first], [ctx.resolved]
    for b in range(1, batch):
        member = Context(config, base_dir, member=b, shared=ctx.shared, dt=ctx.dt)
        member.values("run", RUN_FIELDS)
        built = kind.build(member)
        built.limits = [*built.limits, *channel_limits(member, built.side)]
        members.append(built)
        resolved.append(member.resolved)
    test = Batch(members)
    check_clock(test, run["dt"])
    warnings = _guards(first, ctx, run) + ctx.warnings
    side = test.side
    n_values = len(test.output_channels) + len(side.truth_channels) + len(side.sensed)
    check_memory(test.n_steps, batch, n_values, run["dt"], log_interval=run["log_interval"])
    return PreparedTest(test, test.n_steps, _merged(resolved), every, warnings, ctx.schemas)


def read_test_file(path: Path) -> tuple[dict[str, Any], str, bytes]:
    """The parsed TOML document of a test file, its text and its bytes.

    Raises
    ------
    DataFileError
        When the file does not exist, is not UTF-8 text or is not valid TOML.
    """
    if not path.is_file():
        raise DataFileError(f"{path}: no such test file")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
        return tomllib.loads(text), text, raw
    except tomllib.TOMLDecodeError as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text file") from None


def load_test(
    path: str | Path, overrides: Mapping[str, Mapping[str, Any]] | None = None
) -> PreparedTest:
    """Read a TOML test file and build it; ``overrides`` replace keys of its tables
    (``{"run": {"dt": "0.25 ms"}}``) as if the file said so.

    Raises
    ------
    DataFileError
        When the file does not exist or is not valid TOML.
    ConfigError
        When a value is wrong.
    """
    path = Path(path)
    config, text, raw = read_test_file(path)
    for table, values in (overrides or {}).items():
        config.setdefault(table, {}).update(values)
    test = prepare(config, path.parent)
    # the configuration as the user wrote it, for the report (the file's name only: a
    # report may be mailed; the hash is that of the file's bytes, as sha256sum gives it)
    test.method.attributes["source_file"] = path.name
    test.method.attributes["source_text"] = text
    test.method.attributes["source_sha256"] = hashlib.sha256(raw).hexdigest()
    return test


# ----------------------------------------------------------------------------- TOML out


def _with_unit(value: Any, spec: Field | None) -> Any:
    """A resolved value as TOML: quantities as strings in SI units, so it runs again."""
    if isinstance(value, list | tuple | np.ndarray):
        return [_with_unit(v, spec) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and spec is not None and spec.unit:
        return f"{value!r} {spec.unit}"
    return value


def _table_out(
    name: str, table: Mapping[str, Any], schemas: Mapping[str, Mapping[str, Field]]
) -> dict[str, Any]:
    fields = schemas.get(name, {})
    out = {}
    for key, value in table.items():
        if value is None:
            continue
        if isinstance(value, dict):
            out[key] = _table_out(f"{name}.{key}", value, schemas)
        else:
            out[key] = _with_unit(value, fields.get(key))
    return out


def dump_toml(
    tables: Mapping[str, Mapping[str, Any]], schemas: Mapping[str, Mapping[str, Field]]
) -> str:
    """The resolved tables as TOML (with tomli-w); quantities in SI with their unit, so
    that the text runs again as a test file."""
    out = {name: _table_out(name, table, schemas) for name, table in tables.items()}
    return "# resolved configuration, SI units\n" + tomli_w.dumps(out)
