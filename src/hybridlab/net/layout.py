"""The byte layout of a controller's raw UDP frames (``[lab] type = "udp_frames"``).

A lab's real-time controller (a Simulink Real-Time or Speedgoat model, dSPACE, LabVIEW RT,
a microcontroller) exchanges one datagram per sample with the numerical side: the
*command frame* it receives and the *measurement frame* it sends back. Both are plain
concatenations of fixed-size fields, no header, no padding, in the order declared::

    [[command]]                       # one table per field, in frame order
    name = "sequence"
    type = "u32"                      # f64, f32, i32, u32, i16
    role = "sequence"                 # sequence, status or heartbeat (no unit)

    [[command]]
    name = "shaker_command_voltage"   # the rig's channel (or channel = "…")
    type = "i16"
    byte_order = "big"                # little (the default of the file's byte_order) or big
    scale = 0.0003051850947599719     # engineering value = raw · scale + offset
    offset = 0.0
    unit = "V"                        # of the engineering value (the channel's dimension)
    range = ["-10 V", "10 V"]         # commands only: what the controller accepts

A field's value in SI is ``(raw · scale + offset) · f`` with ``f`` the SI value of one
``unit`` (:func:`hybridlab.units.parse_in`); a command is packed as
``raw = (u / f − offset) / scale``, rounded to the nearest integer for the integer types
(ties to even). An integer field's engineering values therefore step by ``scale``; an f32
field carries 24 significant bits (IEEE 754 binary32).

Roles: each frame has exactly one ``sequence`` field — the command's is ``k + 1`` at tick
``k`` (0 in the first frame, which asks for the reading at rest), modulo the type's range,
and the measurement's must echo the command it answers (the one thing the controller model
does besides packing: it tells an answer from a late one). ``status`` in the command is
:data:`RUNNING` during the test, :data:`STOPPING` during the safe stop (the ramp to rest)
and :data:`AT_REST` in the first frame; in the measurement any value other than 0 is the
controller's fault (its interlock): the test stops. ``heartbeat`` in the command
alternates 0, 1 each frame (for the controller's own watchdog); in the measurement it must
change from one frame to the next (a frozen model is a lost frame).

The layout is checked when the test is assembled (:func:`read_layout`): known types and
byte orders, one field per command channel with its range within the type's raw range,
one measurement field per channel of the rig (a ``truth = true`` field may add a channel's
true value, for an emulator of a virtual lab), units of the channel's dimension, the roles
above, at most :data:`MAX_PAYLOAD` bytes a frame.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.contracts import Channel
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.net.frame_kernels import field_table, read_frame, write_frame
from hybridlab.units import parse_in

TYPES = {"f64": "d", "f32": "f", "i32": "i", "u32": "I", "i16": "h"}
"""Field types and their :mod:`struct` codes (IEEE 754 binary64/32, two's complement)."""
INTEGER_RANGE = {"i32": (-(2**31), 2**31 - 1), "u32": (0, 2**32 - 1), "i16": (-(2**15), 2**15 - 1)}
ORDERS = {"little": "<", "big": ">"}
ROLES = ("sequence", "status", "heartbeat")
AT_REST, RUNNING, STOPPING = 0, 1, 2
"""The command's status word: the first frame, the test, the safe stop."""
MAX_PAYLOAD = 65507
"""The largest UDP payload over IPv4 (bytes)."""
_FIELD_KEYS = ("name", "type", "byte_order", "scale", "offset", "unit", "role", "channel",
               "truth", "range")  # fmt: skip


@dataclass(frozen=True)
class FrameField:
    """One field of a frame (module docstring); ``factor`` is the SI value of one ``unit``,
    ``low``/``high`` a command's range (SI)."""

    name: str
    type: str
    byte_order: str
    scale: float = 1.0
    offset: float = 0.0
    unit: str = ""
    role: str = ""
    channel: str = ""
    truth: bool = False
    factor: float = 1.0
    low: float = -math.inf
    high: float = math.inf

    @property
    def size(self) -> int:
        """Bytes of the field."""
        return struct.calcsize(TYPES[self.type])

    def to_si(self, raw: float) -> float:
        """The SI value of raw value ``raw``: ``(raw · scale + offset) · factor`` (an offset
        of 0 is not added: −0.0 stays −0.0, so an f64 field in SI is carried bit for bit)."""
        engineering = raw * self.scale
        if self.offset:
            engineering += self.offset
        return engineering * self.factor

    def to_raw(self, value: float) -> float | int:
        """The raw value carrying SI value ``value``: ``(value / factor − offset) / scale``,
        rounded (ties to even) and held within the type's range for an integer type."""
        engineering = value / self.factor
        if self.offset:
            engineering -= self.offset
        raw = engineering / self.scale
        if self.type in INTEGER_RANGE:
            low, high = INTEGER_RANGE[self.type]
            return min(max(round(raw), low), high)
        return raw


class FrameCodec:
    """Packs and unpacks one frame in a preallocated buffer, with the compiled codec of
    :mod:`hybridlab.net.frame_kernels` (the one a ``udp_frames`` side sends with): no
    bytes object is made per frame."""

    def __init__(self, fields: Sequence[FrameField]) -> None:
        self.fields = tuple(fields)
        self.table, _ = field_table(self.fields)
        self.size = sum(f.size for f in self.fields)
        self.buffer = np.zeros(self.size, np.uint8)
        self._raw = np.zeros(len(self.fields))
        self._word = np.zeros(8, np.uint8)

    def pack(self, raw: Sequence[float | int]) -> np.ndarray:
        """Write ``raw`` (one value per field) into :attr:`buffer`; return it."""
        self._raw[:] = raw
        write_frame(self.table, self._raw, self.buffer, self._word)
        return self.buffer

    def unpack(self, data: bytes | bytearray | memoryview) -> np.ndarray:
        """The raw values of a frame of :attr:`size` bytes (a new array)."""
        out = np.empty(len(self.fields))
        read_frame(self.table, np.frombuffer(data, np.uint8, self.size), out, self._word)
        return out


@dataclass(frozen=True)
class ControllerLayout:
    """The two frames of a controller (module docstring) and where it was declared."""

    name: str
    command: tuple[FrameField, ...]
    measurement: tuple[FrameField, ...]
    source: str
    """The layout as declared (TOML text), kept with the result."""

    def role(self, frame: str, role: str) -> int:
        """Index of the field with ``role`` in ``frame`` (``-1`` when none)."""
        fields = self.command if frame == "command" else self.measurement
        return next((i for i, f in enumerate(fields) if f.role == role), -1)

    def table(self, frame: str) -> list[dict[str, str]]:
        """The rows of ``frame``'s table: offset, bytes, field, type, order, scale, offset,
        unit, role or range (the frame table of docs/connect_a_controller.md)."""
        rows, at = [], 0
        for f in self.command if frame == "command" else self.measurement:
            extra = f.role or ("truth" if f.truth else "")
            if frame == "command" and not f.role:
                extra = f"{f.low / f.factor:g} … {f.high / f.factor:g} {f.unit}".rstrip()
            rows.append(
                {
                    "byte": str(at),
                    "size": str(f.size),
                    "field": f.name,
                    "type": f.type,
                    "order": f.byte_order,
                    "scale": f"{f.scale:g}" if not f.role else "",
                    "offset": f"{f.offset:g}" if not f.role else "",
                    "unit": f.unit,
                    "role or range": extra,
                }
            )
            at += f.size
        return rows


def markdown_tables(layout: ControllerLayout) -> str:
    """The command and measurement frame tables of ``layout`` as Markdown (the tables of
    docs/connect_a_controller.md, generated by docs/figures/make_controller_tables.py)."""
    out = []
    for frame in ("command", "measurement"):
        rows = layout.table(frame)
        size = sum(int(r["size"]) for r in rows)
        out += [f"**{frame.capitalize()} frame** ({size} bytes)", ""]
        head = list(rows[0])
        out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(r[h] for h in head) + " |" for r in rows]
        out.append("")
    return "\n".join(out)


def sequence_modulus(field: FrameField) -> int:
    """The sequence wraps to 0 at this count (the type's non-negative range)."""
    return INTEGER_RANGE[field.type][1] + 1


def read_layout(
    source: str | Path | Mapping[str, Any],
    commands: Sequence[Channel],
    channels: Sequence[Channel],
    base_dir: Path,
    key: str = "lab.layout",
) -> ControllerLayout:
    """The layout in file ``source`` (relative to ``base_dir``) or the table ``source``,
    checked against the rig's command channels and measured channels (module docstring).

    Raises
    ------
    ConfigError
        Naming the field and what was expected.
    DataFileError
        For a layout file that is missing or not TOML.
    """
    import tomllib

    if isinstance(source, Mapping):
        table, text = dict(source), _as_toml(source)
    else:
        path = Path(source).expanduser()
        path = path if path.is_absolute() else base_dir / path
        if not path.is_file():
            raise DataFileError(f"{key}: no layout file {path}")
        text = path.read_text(encoding="utf-8")
        try:
            table = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise DataFileError(f"{path}: not valid TOML ({err})") from None
        key = str(path)
    unknown = sorted(set(table) - {"name", "byte_order", "command", "measurement"})
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}", table[unknown[0]],
                          "one of the keys name, byte_order, command, measurement")  # fmt: skip
    order = table.get("byte_order", "little")
    if order not in ORDERS:
        raise ConfigError(f"{key}.byte_order", order, "'little' or 'big'")
    cmd = _frame(table, "command", order, {c.name: c for c in commands}, key)
    meas = _frame(table, "measurement", order, {c.name: c for c in channels}, key)
    _cover(cmd, commands, "command", key)
    _cover(meas, channels, "measurement", key)
    return ControllerLayout(str(table.get("name", "controller")), cmd, meas, text)


def _frame(
    table: Mapping[str, Any], frame: str, order: str, channels: dict[str, Channel], key: str
) -> tuple[FrameField, ...]:
    rows = table.get(frame)
    if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
        raise ConfigError(f"{key}.{frame}", rows, f"a list of fields ([[{frame}]] tables)")
    fields: list[FrameField] = []
    for i, row in enumerate(rows):
        fields.append(_field(row, f"{key}.{frame}[{i}]", frame, order, channels))
    names = [f.name for f in fields]
    for f in fields:
        if names.count(f.name) > 1:
            raise ConfigError(f"{key}.{frame}", f.name, "field names that differ")
    for role in ROLES:
        n = sum(f.role == role for f in fields)
        if n > 1 or (role == "sequence" and n == 0):
            raise ConfigError(f"{key}.{frame}", f"{n} {role} fields",
                              f"{'exactly' if role == 'sequence' else 'at most'} one field "
                              f"with role = {role!r}")  # fmt: skip
    size = sum(f.size for f in fields)
    if size > MAX_PAYLOAD:
        raise ConfigError(f"{key}.{frame}", f"{size} bytes", f"at most {MAX_PAYLOAD} bytes")
    return tuple(fields)


def _field(
    row: Mapping[str, Any], key: str, frame: str, order: str, channels: dict[str, Channel]
) -> FrameField:
    unknown = sorted(set(row) - set(_FIELD_KEYS))
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}", row[unknown[0]],
                          "one of the keys " + ", ".join(_FIELD_KEYS))  # fmt: skip
    name = row.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{key}.name", name, "the field's name")
    kind = row.get("type")
    if kind not in TYPES:
        raise ConfigError(f"{key}.type", kind, "one of " + ", ".join(TYPES))
    field_order = row.get("byte_order", order)
    if field_order not in ORDERS:
        raise ConfigError(f"{key}.byte_order", field_order, "'little' or 'big'")
    role = row.get("role", "")
    if role:
        if role not in ROLES:
            raise ConfigError(f"{key}.role", role, "one of " + ", ".join(ROLES))
        if kind not in INTEGER_RANGE:
            raise ConfigError(f"{key}.type", kind, f"an integer type for the {role} field")
        extra = sorted(set(row) & {"scale", "offset", "unit", "channel", "truth", "range"})
        if extra:
            raise ConfigError(
                f"{key}.{extra[0]}", row[extra[0]], f"no {extra[0]} on a {role} field"
            )
        return FrameField(name, kind, field_order, role=role)
    channel_name = row.get("channel", name)
    if channel_name not in channels:
        raise ConfigError(f"{key}.channel", channel_name,
                          f"a {frame} channel of the rig: " + ", ".join(channels))  # fmt: skip
    channel = channels[channel_name]
    scale, offset = (_number(row, k, d, key) for k, d in (("scale", 1.0), ("offset", 0.0)))
    if scale == 0.0:
        raise ConfigError(f"{key}.scale", row.get("scale"), "a scale other than 0")
    unit = row.get("unit", "")
    if not isinstance(unit, str):
        raise ConfigError(f"{key}.unit", unit, "a unit such as 'mm'")
    what = f"a unit of {channel_name}'s dimension ({channel.unit or 'a plain number'})"
    try:
        factor = parse_in(f"1 {unit}".strip() if unit else 1.0, channel.unit, f"{key}.unit")
    except ConfigError:
        raise ConfigError(f"{key}.unit", unit, what) from None
    truth = row.get("truth", False)
    if not isinstance(truth, bool) or (truth and frame == "command"):
        raise ConfigError(f"{key}.truth", truth, "true or false, on a measurement field")
    field = FrameField(
        name, kind, field_order, scale, offset, unit, "", channel_name, truth, factor
    )
    if frame == "measurement":
        if "range" in row:
            raise ConfigError(f"{key}.range", row["range"], "a range on command fields only")
        return field
    low, high = _range(row.get("range"), channel, key)
    if not low <= channel.rest <= high:
        raise ConfigError(f"{key}.range", row["range"], f"a range holding the rest value "
                          f"{channel.rest:g} {channel.unit}")  # fmt: skip
    if kind in INTEGER_RANGE:
        raw_low, raw_high = INTEGER_RANGE[kind]
        ends = sorted(field.to_si(r) for r in (raw_low, raw_high))
        if low < ends[0] - 1e-9 * abs(ends[0]) or high > ends[1] + 1e-9 * abs(ends[1]):
            raise ConfigError(f"{key}.range", row["range"],
                              f"a range the {kind} field can carry with scale {scale:g} and "
                              f"offset {offset:g}: {ends[0] / factor:g} … "
                              f"{ends[1] / factor:g} {unit}")  # fmt: skip
    return FrameField(name, kind, field_order, scale, offset, unit, "", channel_name, False,
                      factor, low, high)  # fmt: skip


def _number(row: Mapping[str, Any], name: str, default: float, key: str) -> float:
    value = row.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{key}.{name}", value, "a finite number")
    return float(value)


def _range(value: Any, channel: Channel, key: str) -> tuple[float, float]:
    example = f"['-10 {channel.unit}', '10 {channel.unit}']" if channel.unit else "[-1, 1]"
    if not isinstance(value, list) or len(value) != 2:
        raise ConfigError(f"{key}.range", value if value is not None else "(missing)",
                          f"the range the controller accepts, e.g. range = {example}")  # fmt: skip
    low, high = (parse_in(v, channel.unit, f"{key}.range") for v in value)
    if not low < high:
        raise ConfigError(f"{key}.range", value, "a lower bound below the upper one")
    return low, high


def _cover(
    fields: Sequence[FrameField], channels: Sequence[Channel], frame: str, key: str
) -> None:
    """Every channel has exactly one (measured) field in the frame."""
    for c in channels:
        n = sum(f.channel == c.name and not f.truth for f in fields)
        t = sum(f.channel == c.name and f.truth for f in fields)
        if n != 1 or t > 1:
            raise ConfigError(f"{key}.{frame}", f"{n} fields for {c.name}",
                              f"one field per {frame} channel of the rig "
                              f"({', '.join(ch.name for ch in channels)})")  # fmt: skip


def _as_toml(table: Mapping[str, Any]) -> str:
    """An inline layout as TOML text (for the result)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, list)]
    for frame in ("command", "measurement"):
        for row in table.get(frame) or []:
            lines += ["", f"[[{frame}]]", *(f"{k} = {_toml_value(v)}" for k, v in row.items())]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)
