"""The configuration registry: every part registers its TOML ``type`` beside its own code.

A test file has one table per part. A part family (``structure``, ``excitation``,
``specimen``, ``lab``, ``controller``) maps each ``type`` to a :class:`PartType`: its fields
(the schema of its table) and a builder. A test method registers itself by name with the
tables it reads. The configuration layer (:mod:`hybridlab.config`) knows no part by name:
it reads ``[run]``, finds the method in :data:`METHODS` and lets the method build its parts
through a :class:`Context`.

**Batches.** A TOML list wherever one number goes (a list of lists where a key takes a list,
such as story stiffnesses) makes a batch: one member per element, all lists of one common
length. The builders never see a list: the context builds one member at a time, picking
element ``b`` of every batch list, and remembers identical parts so that members share
them. :func:`hybridlab.config.prepare` then joins the members into one batched run.

**Errors.** Domain code raises :class:`~hybridlab.errors.ConfigError` naming its
parameter; the context adds the key of the table it came from.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.contracts import Limit
from hybridlab.errors import ConfigError
from hybridlab.units import SI_UNIT, parse_in, parse_quantity

REQUIRED: Any = object()
"""Default of a field that must be given."""

_PLAIN = ("str", "int", "int_or_str", "bool", "path", "table")


@dataclass(frozen=True)
class Field:
    """One key of a configuration table.

    ``kind`` is a quantity kind of :func:`hybridlab.units.parse_quantity`, or one of
    ``"str"``, ``"int"``, ``"int_or_str"`` (a whole number or a name), ``"bool"``,
    ``"path"``, ``"table"``. ``many`` means the key takes
    a list (e.g. story stiffnesses); a batch of such keys is a list of lists.
    """

    kind: str
    default: Any = REQUIRED
    choices: tuple[str, ...] = ()
    many: bool = False

    @property
    def unit(self) -> str:
        """The SI unit a resolved value of this field is written in ('' for none)."""
        return "" if self.kind in _PLAIN else SI_UNIT[self.kind]


Builder = Callable[[dict[str, Any], "Context"], Any]


@dataclass(frozen=True)
class PartType:
    """A registered part type: its table's fields and the function that builds it."""

    family: str
    name: str
    fields: Mapping[str, Field]
    build: Builder
    pure: bool = True
    """The part depends on its own table only, so identical tables share one part."""


@dataclass(frozen=True)
class MethodType:
    """A registered test method: the tables it reads and the function that builds it."""

    name: str
    tables: tuple[str, ...]
    build: Callable[[Context], Any]


PARTS: dict[str, dict[str, PartType]] = {}
"""Family → type name → part type."""
METHODS: dict[str, MethodType] = {}
"""Method name → method type."""


def part(
    family: str, name: str, fields: Mapping[str, Field], *, pure: bool = True
) -> Callable[[Builder], Builder]:
    """Register ``build(values, context)`` as the builder of ``[family] type = name``.

    ``pure=False`` for a builder that reads other tables too (it is then built anew for
    every batch member).
    """

    def register(build: Builder) -> Builder:
        PARTS.setdefault(family, {})[name] = PartType(
            family, name, {"type": Field("str"), **fields}, build, pure
        )
        return build

    return register


def method(
    name: str, tables: tuple[str, ...]
) -> Callable[[Callable[[Context], Any]], Callable[[Context], Any]]:
    """Register ``build(context)`` as test method ``name`` reading ``tables``."""

    def register(build: Callable[[Context], Any]) -> Callable[[Context], Any]:
        METHODS[name] = MethodType(name, ("run", *tables), build)
        return build

    return register


@contextmanager
def within(prefix: str, tables: Iterable[str] = ()) -> Iterator[None]:
    """Give a :class:`ConfigError` raised inside the key of the table it came from.

    A key that already starts with ``prefix``'s table or with one of ``tables`` is kept.
    """
    try:
        yield
    except ConfigError as err:
        head = err.key.split(".")[0].split("[")[0]
        if head == prefix.split(".")[0] or head in set(tables):
            raise
        raise ConfigError(f"{prefix}.{err.key}", err.value, err.expected) from None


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
    if kind == "int_or_str":
        if isinstance(value, bool) or not isinstance(value, int | str):
            raise ConfigError(key, value, "a whole number or a name")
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


@dataclass
class Context:
    """Builds the parts of one batch member from the TOML tables.

    Parameters
    ----------
    config
        The parsed TOML document.
    base_dir
        Folder of the test file (relative paths start there).
    member
        Which batch member is built: element ``member`` of every batch list.
    shared
        Parts already built, by family, type and values (shared between members).
    """

    config: Mapping[str, Any]
    base_dir: Path
    member: int = 0
    shared: dict[tuple[Any, ...], tuple[Any, dict[str, Any]]] = field(default_factory=dict)
    batch_lists: dict[str, int] = field(default_factory=dict)
    """Key → length of every batch list met so far."""
    resolved: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Table → resolved values (SI) of this member."""
    dt: float = 0.0
    warnings: list[str] = field(default_factory=list)
    excitation_frequency: float | None = None
    """The highest frequency an excitation declares (Hz), for the aliasing check."""
    attributes: dict[str, object] = field(default_factory=dict)
    """Metadata builders pass on to the result (e.g. which floors the indices read)."""
    schemas: dict[str, dict[str, Field]] = field(default_factory=dict)
    """Dotted table name → the fields it was read with (to write it back with units)."""

    def _pick(self, key: str, value: Any, spec: Field | None) -> Any:
        """Element ``member`` of a batch list (the value itself when it is none)."""
        many = spec is not None and spec.many
        is_batch = isinstance(value, list) and (
            not many or (bool(value) and all(isinstance(v, list) for v in value))
        )
        if spec is not None and spec.kind == "table":
            is_batch = False
        if not is_batch:
            return value
        if not value:
            raise ConfigError(key, value, "a non-empty list (one value per batch member)")
        self.batch_lists[key] = len(value)
        return value[min(self.member, len(value) - 1)]

    def quantity(self, value: Any, kind: str, key: str) -> float:
        """One quantity of this member (batch-aware), in SI."""
        table, _, leaf = key.rpartition(".")
        self.schemas.setdefault(table, {})[leaf] = Field(kind)
        return parse_quantity(self._pick(key, value, Field(kind)), kind, key)

    def read(
        self, table: Mapping[str, Any], prefix: str, fields: Mapping[str, Field]
    ) -> dict[str, Any]:
        """Check and parse one table of this member against its fields.

        Returns SI floats (``many`` keys as arrays) with defaults filled in; raises
        :class:`ConfigError` for unknown keys, missing required keys and bad values.
        """
        if not isinstance(table, Mapping):
            raise ConfigError(prefix, table, f"a [{prefix}] table")
        self.schemas[prefix] = dict(fields)
        unknown = sorted(set(table) - set(fields))
        if unknown:
            raise ConfigError(
                f"{prefix}.{unknown[0]}", table[unknown[0]], "one of the keys " + ", ".join(fields)
            )
        out: dict[str, Any] = {}
        for name, spec in fields.items():
            key = f"{prefix}.{name}"
            if name not in table:
                if spec.default is REQUIRED:
                    raise ConfigError(key, "(missing)", f"a value for the required key {name!r}")
                out[name] = spec.default
                continue
            value = self._pick(key, table[name], spec)
            if spec.many:
                if not isinstance(value, list) or not value:
                    raise ConfigError(key, value, "a non-empty list")
                items = [
                    _parse_one(f"{key}[{i}]", v, spec, self.base_dir) for i, v in enumerate(value)
                ]
                out[name] = np.array(items) if spec.kind not in _PLAIN else items
            else:
                out[name] = _parse_one(key, value, spec, self.base_dir)
        return out

    def table(self, name: str, required: bool = True) -> dict[str, Any]:
        """The raw table ``[name]`` (empty when absent and not required)."""
        if name not in self.config:
            if required:
                raise ConfigError(name, "(missing)", f"a [{name}] table")
            return {}
        value = self.config[name]
        if not isinstance(value, dict):
            raise ConfigError(name, value, f"a [{name}] table")
        return value

    def values(
        self, name: str, fields: Mapping[str, Field], required: bool = False
    ) -> dict[str, Any]:
        """Parse the untyped table ``[name]`` against ``fields``; records it as resolved."""
        v = self.read(self.table(name, required), name, fields)
        self.resolved[name] = v
        return v

    def build(self, family: str, default: Mapping[str, Any] | None = None) -> Any:
        """Build the part of ``[family]`` by its ``type`` (``default`` when absent)."""
        raw = self.table(family, required=default is None) or dict(default or {})
        types = PARTS.get(family, {})
        kind = raw.get("type")
        if isinstance(kind, list):
            raise ConfigError(f"{family}.type", kind, "one type for the whole batch")
        if not isinstance(kind, str) or kind not in types:
            raise ConfigError(
                f"{family}.type", kind, "one of " + ", ".join(repr(t) for t in types)
            )
        spec = types[kind]
        values = self.read(raw, family, spec.fields)
        if not spec.pure:
            with within(family, self.config):
                built = spec.build(values, self)
            self.resolved[family] = values
            return built
        nested = any(isinstance(v, dict) and _has_list(v) for v in raw.values())
        member = self.member if nested else 0  # a sub-table may hold batch lists
        key = (family, kind, self.dt, member, _frozen(values))
        if key not in self.shared:
            with within(family, self.config):
                built = spec.build(values, self)
            self.shared[key] = (built, values)
        built, values = self.shared[key]
        self.resolved[family] = values
        return built

    def warn(self, message: str | None) -> None:
        """Note something the user should know before the run (member 0 only)."""
        if message and self.member == 0 and message not in self.warnings:
            self.warnings.append(message)


def _frozen(value: Any) -> Any:
    """A hashable, exact image of parsed values (for sharing identical parts)."""
    if isinstance(value, dict):
        return tuple((k, _frozen(v)) for k, v in value.items())
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.tobytes())
    if isinstance(value, float):
        return ("f", value.hex())
    return value if isinstance(value, str | int | bool | type(None)) else repr(value)


def _has_list(value: Any) -> bool:
    """Whether a sub-table (at any depth) holds a list."""
    if isinstance(value, dict):
        return any(
            isinstance(v, list) or (isinstance(v, dict) and _has_list(v)) for v in value.values()
        )
    return False


RAMP_TIME = 0.2
"""Seconds of the safe stop's ramp when ``[limits]`` gives no ``ramp_time``."""


def read_ramp_time(ctx: Context) -> float:
    """``[limits] ramp_time`` alone (s, default :data:`RAMP_TIME`), for a part that must
    know the test's ramp before the method reads its limits (:func:`read_limits`)."""
    raw = ctx.table("limits", required=False).get("ramp_time")
    value = RAMP_TIME if raw is None else ctx.quantity(raw, "time", "limits.ramp_time")
    if not value >= 0:
        raise ConfigError("limits.ramp_time", value, "a time of 0 s or more")
    return value


def read_limits(
    ctx: Context, kinds: Mapping[str, str], presets: Mapping[str, dict[str, float]]
) -> dict[str, Any]:
    """``[limits]``: a preset of the transfer system and/or single limits (SI).

    Returns ``{name: value}`` of the limits given and ``"ramp_time"`` (s, default 0.2 s):
    after a trip the executor ramps the command to zero over it. The tables ``channels``
    (``|x| ≤ value``) and ``rates`` (``|dx/dt| ≤ value``) bound any true or command channel
    of the physical side by name; :func:`channel_limits` builds them once the side exists.
    """
    fields = {
        "preset": Field("str", "none", choices=("none", *presets)),
        **{name: Field(kind, None) for name, kind in kinds.items()},
        "ramp_time": Field("time", RAMP_TIME),
        "channels": Field("table", {}),
        "rates": Field("table", {}),
    }
    v = ctx.values("limits", fields)
    chosen = dict(presets.get(v["preset"], {}))
    for name in kinds:
        if v[name] is not None:
            chosen[name] = v[name]
    for name, value in chosen.items():
        if not (np.isfinite(value) and value > 0):
            raise ConfigError(f"limits.{name}", value, "a positive limit")
    if not v["ramp_time"] >= 0:
        raise ConfigError("limits.ramp_time", v["ramp_time"], "a time of 0 s or more")
    v.update(chosen)
    return {**chosen, "ramp_time": v["ramp_time"]}


def channel_limits(ctx: Context, side: Any) -> list[Limit]:
    """The limits of ``[limits] channels`` and ``[limits] rates`` on the channels of
    ``side`` (its true and command channels), each value in any unit of the channel's
    dimension (per second for a rate): ``channels = { actuator_command = "25 mm" }``,
    ``rates = { actuator_command = "300 mm/s" }``.

    Raises
    ------
    ConfigError
        For a channel the side does not have, or a value that is not a positive quantity
        of the channel's dimension.
    """
    given = ctx.resolved.get("limits", {})
    known = {c.name: c.unit for c in (*side.truth_channels, *side.command_channels)}
    out = []
    for table, rate in (("channels", False), ("rates", True)):
        for name, value in (given.get(table) or {}).items():
            key = f"limits.{table}.{name}"
            if name not in known:
                raise ConfigError(
                    key, value, "a channel of the physical side: " + ", ".join(known)
                )
            unit = known[name]
            si = (f"{unit}/s" if unit else "1/s") if rate else unit
            bound = parse_in(value, si, key)
            if not bound > 0:
                raise ConfigError(key, value, "a positive limit")
            out.append(Limit(f"{name}_rate" if rate else name, name, bound, si, 1.0, rate))
    return out


def excitation_samples(ctx: Context, ag: np.ndarray) -> np.ndarray:
    """The excitation cut or padded with zeros to ``run.duration`` (when given)."""
    duration = ctx.resolved["run"]["duration"]
    if duration is None:
        return ag
    n = int(np.floor(duration / ctx.dt + 1e-9)) + 1
    return np.concatenate((ag, np.zeros(max(0, n - ag.size))))[:n]
