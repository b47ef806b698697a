"""The fixed binary frames between a numerical side and a remote physical side (UDP).

Every frame is one UDP datagram: a 48-byte header, ``n`` float64 values and, when the
link has a shared secret, a 32-byte HMAC-SHA256 tag of everything before it (RFC 2104).
All fields are in network byte order (big-endian)::

    offset  size  field
         0     4  magic      b"HLab"
         4     1  version    2
         5     1  kind       HELLO, READY, REFUSED, COMMAND, MEASUREMENT, CHALLENGE, BYE,
                             STOP
         6     2  n          number of float64 values (≤ MAX_VALUES)
         8     8  session    random 64-bit id the numerical side picks for one test
        16     8  seq        sequence number, strictly increasing in a session
        24     8  step       tick k of the test (int64; −1 for HELLO, READY, CHALLENGE, BYE)
        32     8  nonce      the server's challenge of the session (0 in the first HELLO)
        40     8  timestamp  sender's clock (ns): ``time.perf_counter_ns``; in a HELLO the
                             wall clock, ``time.time_ns``
        48   8·n  values     float64
    48+8·n    32  tag        HMAC-SHA256(secret, bytes 0 … 48+8·n−1), only with a secret

A session opens in two round trips: a HELLO with nonce 0 is answered by a CHALLENGE
carrying a fresh random nonce (the server keeps it until it is used, one use only); the
HELLO that repeats it opens the session, and every later frame of the session, both
ways, carries it under its tag; a BYE of the client ends it. A frame recorded in an
earlier life of the server, or of an earlier session, is therefore refused: its nonce
is not the live one. A server with a secret also answers a HELLO only while its
timestamp, covered by the tag, lies within the HELLO window of its own wall clock
(``lab serve --hello-window``, 30 s): a HELLO recorded earlier than that gets no answer
at all, not even a CHALLENGE.

A tick of the safe stop is a STOP frame instead of a COMMAND: one value, the ramp ``r`` of
the tick (:mod:`hybridlab.engine.safe_stop`, ``0 ≤ r < 1``, never rising in a session),
answered by the MEASUREMENT of the tick like a COMMAND. The served lab then applies its
own ramp of what it applied last, ``rest + r (held − rest)``, exactly as a lab in process
does, and takes no COMMAND any more in that session.

A frame is accepted only when its length is exactly the one its header announces and its
tag (with a secret) verifies; :func:`parse` raises :class:`FrameError` naming the reason
otherwise (the servers count each reason and drop the frame).
"""

from __future__ import annotations

import hashlib
import hmac
import math
import struct
from dataclasses import dataclass

import numpy as np

MAGIC = b"HLab"
VERSION = 2
HELLO, READY, REFUSED, COMMAND, MEASUREMENT, CHALLENGE, BYE, STOP = 1, 2, 3, 4, 5, 6, 7, 8
KINDS = (HELLO, READY, REFUSED, COMMAND, MEASUREMENT, CHALLENGE, BYE, STOP)
HEADER = struct.Struct("!4sBBHQQqQq")
TAG_SIZE = 32
MAX_VALUES = 64
MAX_FRAME = HEADER.size + 8 * MAX_VALUES + TAG_SIZE
"""The largest frame either side accepts (bytes); anything longer is *oversized*."""
_VALUES = tuple(struct.Struct(f"!{n}d") for n in range(MAX_VALUES + 1))
"""The values of a frame of ``n`` values, one :class:`struct.Struct` per ``n``."""

MALFORMED, OVERSIZED, UNAUTHENTICATED, REPLAYED = (
    "malformed",
    "oversized",
    "unauthenticated",
    "replayed",
)
DROP_REASONS = (MALFORMED, OVERSIZED, UNAUTHENTICATED, REPLAYED)
"""Why a server drops a frame; each one has its own counter."""

MISMATCH, BUSY, OUT_OF_RANGE = 1, 2, 3
"""Why a server answers REFUSED (its first value): a HELLO whose counts or ``dt`` differ
from the side's (then the side's own three), a HELLO while another session is live, a
command outside the side's range (then the channel's index, the value and its bound)."""


class FrameError(ValueError):
    """A frame that is dropped; ``reason`` is one of :data:`DROP_REASONS`."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


@dataclass(frozen=True)
class Frame:
    """One decoded frame."""

    kind: int
    session: int
    seq: int
    step: int
    nonce: int
    timestamp: int
    values: np.ndarray
    """``(n,)`` float64 (native byte order)."""


class FrameBuffer:
    """One frame of ``n`` values built in place, for a link that sends one per tick.

    :attr:`values` is a big-endian view of the values in :attr:`buffer`: write them there
    (``values[:] = x`` converts the byte order without a temporary), then :meth:`seal`
    writes the header (and the tag) and returns the frame — a view of the buffer, valid
    until the next :meth:`seal`. Nothing is allocated per frame without a secret.
    """

    def __init__(self, n: int) -> None:
        if not 0 <= n <= MAX_VALUES:
            raise ValueError(f"{n} values; a frame holds 0 to {MAX_VALUES}")
        self.n = n
        self.buffer = bytearray(MAX_FRAME)
        self.values = np.frombuffer(self.buffer, dtype=">f8", count=n, offset=HEADER.size)
        self.size = HEADER.size + 8 * n
        view = memoryview(self.buffer)
        self._body, self._tagged = view[: self.size], view[: self.size + TAG_SIZE]

    def seal(
        self, kind: int, session: int, seq: int, step: int, nonce: int, timestamp: int,
        secret: bytes | None = None,
    ) -> memoryview:  # fmt: skip
        """Write the header (and with ``secret`` the tag); the frame's bytes."""
        HEADER.pack_into(
            self.buffer, 0, MAGIC, VERSION, kind, self.n, session, seq, step, nonce, timestamp
        )
        if not secret:
            return self._body
        self.buffer[self.size : self.size + TAG_SIZE] = hmac.digest(
            secret, self._body, hashlib.sha256
        )
        return self._tagged


def pack(
    kind: int,
    session: int,
    seq: int,
    step: int,
    nonce: int,
    timestamp: int,
    values: np.ndarray | tuple[float, ...],
    secret: bytes | None = None,
) -> bytes:
    """The bytes of one frame (module docstring)."""
    data = np.asarray(values, dtype=np.float64).ravel()
    frame = FrameBuffer(data.size)
    frame.values[:] = data
    return bytes(frame.seal(kind, session, seq, step, nonce, timestamp, secret))


def parse(data: bytes, secret: bytes | None = None) -> Frame:
    """Decode and check one frame; :class:`FrameError` when it must be dropped
    (:func:`unpack_from`)."""
    kind, session, seq, step, nonce, timestamp, raw = unpack_from(data, len(data), secret)
    return Frame(kind, session, seq, step, nonce, timestamp, np.array(raw, dtype=np.float64))


Head = tuple[int, int, int, int, int, int, tuple[float, ...]]
"""kind, session, seq, step, nonce, timestamp and the values of one frame."""


def unpack_from(
    data: bytes | bytearray | memoryview, size: int, secret: bytes | None = None
) -> Head:
    """Decode and check the frame in the first ``size`` bytes of ``data``, in place: its
    header fields and values as Python numbers; :class:`FrameError` when it must be
    dropped.

    The checks, in order: length within :data:`MAX_FRAME` (else *oversized*); a whole
    header with the magic, version and a known kind, ``n ≤ MAX_VALUES`` and a length
    of exactly header + 8·n (+ tag) bytes (else *malformed*); the tag (else
    *unauthenticated*); finite values (else *malformed*).
    """
    if size > MAX_FRAME:
        raise FrameError(OVERSIZED, f"{size} bytes, at most {MAX_FRAME}")
    if size < HEADER.size:
        raise FrameError(MALFORMED, f"{size} bytes, shorter than the header")
    magic, version, kind, n, session, seq, step, nonce, timestamp = HEADER.unpack_from(data)
    if magic != MAGIC or version != VERSION or kind not in KINDS or n > MAX_VALUES:
        raise FrameError(MALFORMED, "magic, version, kind or value count")
    body = HEADER.size + 8 * n
    if size != body + (TAG_SIZE if secret else 0):
        raise FrameError(MALFORMED, f"{size} bytes for {n} values")
    if secret:
        view = memoryview(data)
        expected = hmac.digest(secret, view[:body], hashlib.sha256)
        if not hmac.compare_digest(expected, view[body:size]):
            raise FrameError(UNAUTHENTICATED, "the HMAC tag does not verify")
    raw = _VALUES[n].unpack_from(data, HEADER.size)
    if not all(map(math.isfinite, raw)):
        raise FrameError(MALFORMED, "a value is not finite")
    return kind, session, seq, step, nonce, timestamp, raw
