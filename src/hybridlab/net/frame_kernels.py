"""A controller's raw frames packed, sent, awaited and read in compiled code.

The layout's equations are those of :mod:`hybridlab.net.layout`: a field's SI value is
``(raw · scale + offset) · f`` and a command is sent as ``raw = (u / f − offset) / scale``,
rounded to the nearest integer (ties to even) and held within the type's range for the
integer types. Each frame is described by two arrays built once from its fields
(:func:`field_table`): ``table[i] = (byte, type, big, channel, into)`` and
``coef[i] = (scale, offset, factor, low, high)``.

:func:`exchange_frame` is one tick of ``[lab] type = "udp_frames"``
(:mod:`hybridlab.net.udp_frames`): it packs the command frame, sends it with the C
library's ``sendto``, polls ``recvfrom`` until the measurement frame echoing its sequence
comes or the deadline passes (``CLOCK_MONOTONIC``, the clock of
:func:`time.perf_counter_ns` on Linux), and reads it into the measurement and the truth —
the interpreter does none of it, and nothing is allocated. Polling rather than sleeping:
waking a sleeping thread costs more than the round trip.
"""

from __future__ import annotations

import socket
import struct
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

F64, F32, I32, U32, I16 = range(5)
"""Type codes of the table (:data:`hybridlab.net.layout.TYPES`, in that order)."""
TYPE_CODES = {"f64": F64, "f32": F32, "i32": I32, "u32": U32, "i16": I16}
SIZES = np.array([8, 4, 4, 4, 2], np.int64)
LIMITS = np.array(
    [[-np.inf, np.inf], [-np.inf, np.inf], [-(2.0**31), 2.0**31 - 1], [0.0, 2.0**32 - 1],
     [-(2.0**15), 2.0**15 - 1]]
)  # fmt: skip
"""Raw range of each type (the integer types' values are held within it)."""
BYTE, TYPE, BIG, CHANNEL, INTO = range(5)
"""Columns of ``table``: byte offset, type code, 1 for big-endian, the channel (−1 for a
role field), where a measurement goes (0 measurement, 1 truth, 2 both)."""
SCALE, OFFSET, FACTOR, LOW, HIGH = range(5)
"""Columns of ``coef``: the layout's scale and offset, the SI value of one unit, a
command's range (SI)."""
SENT, RECEIVED, LATE, WRONG_SIZE, STALE, FOREIGN, CLIPPED = range(7)
"""``counts``: frames sent, received, late (an older sequence), of the wrong size, with a
frozen heartbeat, from another host; commands held at their range."""
COUNTER_NAMES = ("frames_sent", "frames_received", "frames_late", "frames_wrong_size",
                 "frames_stale", "frames_foreign", "commands_clipped")  # fmt: skip
SEQ_OUT, STATUS_OUT, BEAT_OUT, SEQ_IN, STATUS_IN, BEAT_IN, MODULUS, RX_SIZE = range(8)
"""``roles``: the field of each role in the command and the measurement (−1: none), the
count at which the sequence wraps to 0, the measurement frame's bytes."""
HAS_BEAT, LAST_BEAT = range(2)
"""``beat``: 1 once a heartbeat was read, and its value."""
SENT_NS, RECEIVED_NS, SIZE_SEEN, STATUS_SEEN, SEQ_SENT = range(5)
"""``times``: when the command was sent and its answer read (ns); the size of a refused
first frame; the status word a controller reported; the sequence sent last."""
ANSWERED, TIMED_OUT, REFUSED_SIZE, FAULT = range(4)
"""Returns of :func:`exchange_frame`."""
SOCKADDR_SIZE = 16
"""Bytes of an IPv4 ``sockaddr_in``; its address is bytes 4–7."""

Codegen = Callable[[Any, ir.IRBuilder, Any, Any], ir.Value]
_I32 = ir.IntType(32)
_I64 = ir.IntType(64)
_BYTES = ir.IntType(8).as_pointer()
_MSG_DONTWAIT = 0x40
_CLOCK_MONOTONIC = 1


def field_table(
    fields: Sequence[Any], channels: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """``table`` and ``coef`` (module docstring) of the fields of one frame, with the
    channel of each non-role field looked up in ``channels`` (none: −1 for every field)."""
    with_truth = {f.channel for f in fields if f.truth}
    table = np.zeros((len(fields), 5), np.int64)
    coef = np.zeros((len(fields), 5))
    at = 0
    for i, f in enumerate(fields):
        into = 1 if f.truth else (2 if f.channel not in with_truth else 0)
        channel = channels.index(f.channel) if channels and not f.role else -1
        table[i] = (at, TYPE_CODES[f.type], f.byte_order == "big", channel, into)
        coef[i] = (f.scale, f.offset, f.factor, f.low, f.high)
        at += SIZES[TYPE_CODES[f.type]]
    return table, coef


def sockaddr(host: str, port: int) -> np.ndarray:
    """The ``sockaddr_in`` of ``host:port`` (a numeric IPv4 address), as bytes."""
    raw = struct.pack("=H", socket.AF_INET) + struct.pack("!H", port) + socket.inet_aton(host)
    return np.frombuffer(raw.ljust(SOCKADDR_SIZE, b"\0"), np.uint8).copy()


@intrinsic
def _sendto(typingctx: Any, fd: Any, data: Any, length: Any, address: Any) -> tuple[Any, Codegen]:
    """``sendto(fd, data, length, 0, address, 16)``: the C library's, to an IPv4 address."""
    sig = types.int64(types.int64, types.uintp, types.int64, types.uintp)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fnty = ir.FunctionType(_I64, [_I32, _BYTES, _I64, _I32, _BYTES, _I32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "sendto")
        sock, where, n, to = args
        return builder.call(
            fn,
            [builder.trunc(sock, _I32), builder.inttoptr(where, _BYTES), n, _I32(0),
             builder.inttoptr(to, _BYTES), _I32(SOCKADDR_SIZE)],
        )  # fmt: skip

    return sig, codegen


@intrinsic
def _recvfrom(
    typingctx: Any, fd: Any, data: Any, length: Any, address: Any
) -> tuple[Any, Codegen]:
    """``recvfrom(fd, data, length, MSG_DONTWAIT, address, &16)``: the C library's; the
    sender's ``sockaddr_in`` into ``address``."""
    sig = types.int64(types.int64, types.uintp, types.int64, types.uintp)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fnty = ir.FunctionType(_I64, [_I32, _BYTES, _I64, _I32, _BYTES, _I32.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "recvfrom")
        sock, where, n, sender = args
        length = cgutils.alloca_once_value(builder, _I32(SOCKADDR_SIZE))
        return builder.call(
            fn,
            [builder.trunc(sock, _I32), builder.inttoptr(where, _BYTES), n,
             _I32(_MSG_DONTWAIT), builder.inttoptr(sender, _BYTES), length],
        )  # fmt: skip

    return sig, codegen


@intrinsic
def monotonic_ns(typingctx: Any) -> tuple[Any, Codegen]:
    """``clock_gettime(CLOCK_MONOTONIC)`` in ns: :func:`time.perf_counter_ns` on Linux."""
    sig = types.int64()

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        timespec = ir.LiteralStructType([_I64, _I64])
        fnty = ir.FunctionType(_I32, [_I32, timespec.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        now = cgutils.alloca_once(builder, timespec)
        builder.call(fn, [_I32(_CLOCK_MONOTONIC), now])
        seconds = builder.load(cgutils.gep_inbounds(builder, now, 0, 0))
        nanoseconds = builder.load(cgutils.gep_inbounds(builder, now, 0, 1))
        return builder.add(builder.mul(seconds, _I64(1_000_000_000)), nanoseconds)

    return sig, codegen


@njit(cache=True)
def _put(buf: np.ndarray, at: int, kind: int, big: int, raw: float, word: np.ndarray) -> None:
    """Raw value ``raw`` as type ``kind`` into ``buf[at:]`` (big-endian when ``big``);
    ``word`` is 8 bytes of scratch. An f32 is the binary32 nearest ``raw``."""
    if kind == F64:
        word.view(np.float64)[0] = raw
    elif kind == F32:
        word.view(np.float32)[0] = raw
    elif kind == I32:
        word.view(np.int32)[0] = int(raw)
    elif kind == U32:
        word.view(np.uint32)[0] = int(raw)
    else:
        word.view(np.int16)[0] = int(raw)
    size = SIZES[kind]
    for j in range(size):
        buf[at + j] = word[size - 1 - j] if big else word[j]


@njit(cache=True)
def _get(buf: np.ndarray, at: int, kind: int, big: int, word: np.ndarray) -> float:
    """The raw value of type ``kind`` in ``buf[at:]``."""
    size = SIZES[kind]
    for j in range(size):
        word[size - 1 - j if big else j] = buf[at + j]
    if kind == F64:
        return word.view(np.float64)[0]
    if kind == F32:
        return float(word.view(np.float32)[0])
    if kind == I32:
        return float(word.view(np.int32)[0])
    if kind == U32:
        return float(word.view(np.uint32)[0])
    return float(word.view(np.int16)[0])


@njit(cache=True)
def to_raw(kind: int, coef: np.ndarray, value: float) -> float:
    """The raw value carrying SI value ``value``: ``(value / f − offset) / scale``, the
    nearest integer (ties to even) within the type's range for an integer type."""
    engineering = value / coef[FACTOR]
    if coef[OFFSET] != 0.0:
        engineering -= coef[OFFSET]
    raw = engineering / coef[SCALE]
    if kind >= I32:
        raw = min(max(np.rint(raw), LIMITS[kind, 0]), LIMITS[kind, 1])
    return raw


@njit(cache=True)
def to_si(coef: np.ndarray, raw: float) -> float:
    """The SI value of raw value ``raw``: ``(raw · scale + offset) · f`` (an offset of 0 is
    not added: −0.0 stays −0.0)."""
    engineering = raw * coef[SCALE]
    if coef[OFFSET] != 0.0:
        engineering += coef[OFFSET]
    return engineering * coef[FACTOR]


@njit(cache=True)
def write_frame(table: np.ndarray, raw: np.ndarray, buf: np.ndarray, word: np.ndarray) -> None:
    """The raw values ``raw`` (one per field) into the frame ``buf``."""
    for i in range(table.shape[0]):
        _put(buf, table[i, BYTE], table[i, TYPE], table[i, BIG], raw[i], word)


@njit(cache=True)
def read_frame(table: np.ndarray, buf: np.ndarray, raw: np.ndarray, word: np.ndarray) -> None:
    """The raw values of the frame ``buf`` into ``raw`` (one per field)."""
    for i in range(table.shape[0]):
        raw[i] = _get(buf, table[i, BYTE], table[i, TYPE], table[i, BIG], word)


@njit(cache=True)
def _pack_command(
    command: np.ndarray, rest: np.ndarray, sent: np.ndarray, table: np.ndarray,
    coef: np.ndarray, raw: np.ndarray, roles: np.ndarray, seq: int, status: int, beat: int,
    counts: np.ndarray,
) -> None:  # fmt: skip
    """The raw command frame of ``command`` (SI) with sequence ``seq``, status word
    ``status`` and heartbeat ``beat`` into ``raw``: a command outside its range is held at
    the bound (NaN: the channel's rest value) and counted; what is sent per channel into
    ``sent``."""
    for i in range(table.shape[0]):
        c = table[i, CHANNEL]
        if c < 0:
            continue
        value = command[c]
        if not coef[i, LOW] <= value <= coef[i, HIGH]:
            value = min(max(value, coef[i, LOW]), coef[i, HIGH]) if value == value else rest[c]
            counts[CLIPPED] += 1
        sent[c] = value
        raw[i] = to_raw(table[i, TYPE], coef[i], value)
    raw[roles[SEQ_OUT]] = seq
    if roles[STATUS_OUT] >= 0:
        raw[roles[STATUS_OUT]] = status
    if roles[BEAT_OUT] >= 0:
        raw[roles[BEAT_OUT]] = beat


@njit(cache=True)
def _same_host(sender: np.ndarray, peer: np.ndarray) -> bool:
    """Whether two ``sockaddr_in`` hold the same IPv4 address (bytes 4–7)."""
    for j in range(4, 8):
        if sender[j] != peer[j]:
            return False
    return True


@njit(cache=True, nogil=True)
def exchange_frame(
    fd: int, k: int, status: int, wait_ns: int, command: np.ndarray, measured: np.ndarray,
    truth: np.ndarray, rest: np.ndarray, sent: np.ndarray, tx: np.ndarray,
    tx_table: np.ndarray, tx_coef: np.ndarray, rx: np.ndarray, rx_table: np.ndarray,
    rx_coef: np.ndarray, raw: np.ndarray, roles: np.ndarray, peer: np.ndarray,
    sender: np.ndarray, beat: np.ndarray, word: np.ndarray, counts: np.ndarray,
    times: np.ndarray, round_trip: np.ndarray, lost: np.ndarray,
) -> int:  # fmt: skip
    """Send ``command`` (status word ``status``) to ``peer`` and read the measurement
    echoing its sequence into ``measured`` and ``truth`` if it comes within ``wait_ns`` of
    the send; :data:`ANSWERED`, :data:`TIMED_OUT`, :data:`REFUSED_SIZE` (a first frame of
    the wrong size, ``times[SIZE_SEEN]``) or :data:`FAULT` (a status word other than 0,
    ``times[STATUS_SEEN]``).

    Tick ``k ≥ 0`` sends sequence ``k + 1`` (modulo ``roles[MODULUS]``) and heartbeat
    ``k mod 2``, and notes its round trip (s) in ``round_trip[k]`` or its loss in
    ``lost[k]``; ``k = −1`` is the first frame (sequence 0, heartbeat 0). Frames from
    another host, of another size than ``roles[RX_SIZE]``, with an older sequence or a
    frozen heartbeat are skipped and counted (``counts``). A failed send is a lost frame
    (nobody at the port, a full buffer). It runs without the interpreter's lock, as a
    socket call does: the run's other threads (its recorder, an emulator in process) go on
    while it waits.
    """
    first = k < 0
    seq = 0 if first else (k + 1) % roles[MODULUS]
    beat_out = 0 if first else k & 1
    _pack_command(command, rest, sent, tx_table, tx_coef, raw, roles, seq, status, beat_out,
                  counts)  # fmt: skip
    write_frame(tx_table, raw, tx, word)
    now = monotonic_ns()
    times[SENT_NS] = now
    times[SEQ_SENT] = seq
    _sendto(fd, tx.ctypes.data, tx.size, peer.ctypes.data)
    counts[SENT] += 1
    until = now + wait_ns
    got = TIMED_OUT
    while monotonic_ns() < until:
        n = _recvfrom(fd, rx.ctypes.data, rx.size, sender.ctypes.data)
        if n < 0:  # nothing yet (or an ICMP refusal of an earlier frame): poll on
            continue
        if not _same_host(sender, peer):
            counts[FOREIGN] += 1
            continue
        counts[RECEIVED] += 1
        if n != roles[RX_SIZE]:
            counts[WRONG_SIZE] += 1
            if first:
                times[SIZE_SEEN] = n
                got = REFUSED_SIZE
                break
            continue
        read_frame(rx_table, rx, raw, word)
        if raw[roles[SEQ_IN]] != seq:
            counts[LATE] += 1
            continue
        if roles[BEAT_IN] >= 0:
            b = raw[roles[BEAT_IN]]
            if beat[HAS_BEAT] and b == beat[LAST_BEAT]:
                counts[STALE] += 1
                continue
            beat[HAS_BEAT], beat[LAST_BEAT] = 1.0, b
        if roles[STATUS_IN] >= 0 and raw[roles[STATUS_IN]] != 0:
            times[STATUS_SEEN] = int(raw[roles[STATUS_IN]])
            got = FAULT
            break
        for i in range(rx_table.shape[0]):
            c = rx_table[i, CHANNEL]
            if c < 0:
                continue
            value = to_si(rx_coef[i], raw[i])
            if rx_table[i, INTO] != 1:
                measured[c] = value
            if rx_table[i, INTO] != 0:
                truth[c] = value
        times[RECEIVED_NS] = monotonic_ns()
        got = ANSWERED
        break
    if not first:
        if got == ANSWERED:
            round_trip[k] = (times[RECEIVED_NS] - times[SENT_NS]) * 1e-9
        else:
            lost[k] = 1.0
    return got
