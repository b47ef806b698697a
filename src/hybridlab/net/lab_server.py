"""``hybridlab lab serve``: a physical side answering command frames over UDP.

The server holds one physical side — today a :class:`~hybridlab.plants.virtual_lab.VirtualLab`
built from a TOML ``[lab]`` table (with its ``[specimen]`` and ``[sensors]``), stepped by
its compiled kernel: a hardware-in-the-loop emulator of the lab. It answers the frames of
:mod:`hybridlab.net.frames`:

- ``HELLO`` with nonce 0 is answered by a ``CHALLENGE``: a fresh random nonce, kept
  (at most :data:`MAX_CHALLENGES`, the oldest forgotten first) until one HELLO uses it;
- ``HELLO`` (values: commands, channels, dt of the test) with a kept nonce opens a
  session: the side is brought to rest and ``READY`` carries its first reading
  (measurement, then truth). A HELLO whose counts or ``dt`` differ from the side's is
  answered ``REFUSED`` (``MISMATCH`` and the side's own three numbers); a HELLO while
  another session is live is answered ``REFUSED`` (``BUSY``) and logged, unless that
  session has been silent past the watchdog;
- ``COMMAND`` of tick ``k`` (one value per command channel) steps the side over one sample
  and is answered by the ``MEASUREMENT`` of tick ``k`` (measurement, then truth: one
  sample later, DESIGN "Time and the clock"). A command outside the side's range
  (:func:`command_ranges`) is not applied: it is answered ``REFUSED`` (``OUT_OF_RANGE``,
  the channel's index, the value, the bound) and counted ``out_of_range``;
- ``STOP`` of tick ``k`` (one value, the ramp ``r`` of the test's safe stop) steps the side
  over one sample with its own ramp ``rest + r (held − rest)`` of what it applied last, as
  the lab does in process (:mod:`hybridlab.engine.safe_stop`), and is answered by the
  ``MEASUREMENT`` of tick ``k``. A ramp outside ``[0, 1)`` or above the session's last one,
  and a ``COMMAND`` once the stop has begun, are dropped (*malformed*): nothing but the
  ramp moves the lab in a stop.

A frame reaches the side only when it parses (:func:`~hybridlab.net.frames.parse`: size,
layout, finite values, the HMAC tag when the server has a secret), carries the live
session's id and nonce, a sequence number above the last one and a step above the last
one stepped. Every other frame is dropped and counted by reason
(:data:`~hybridlab.net.frames.DROP_REASONS`; a frame of another session, an old nonce or
an old sequence number counts as *replayed*); nothing is answered to a dropped frame.
HELLOs beyond :data:`HELLO_RATE` per second from one address are dropped (``rate_limited``).
Nothing non-finite is sent: a reading that is not finite ends the session
(``non_finite_reply``) and the side is brought to rest.

The server's watchdog ends a session whose client has been silent for ``watchdog``
seconds (before its first command: :data:`OPENING` at least): the client was killed, its
link is dead, or its run ended without a BYE. A session's end — the watchdog, a BYE, a
reading that is not finite — brings the side to rest (:meth:`LabServer._rest`): the lab
ramps its commands from the last ones applied to their rest values on its own clock at
``dt``, on the line of the session's ramp — ``r_i = r − i/R`` from the last ramp ``r`` the
client sent (1 when no stop had begun), ``R`` the ticks of ``ramp_time``
(:func:`hybridlab.engine.safe_stop.rest_of_ramp`) — and holds them; only a new session
moves the lab again (a session whose ramp the client took to 0 is at rest already). Each
rest is kept in :attr:`LabServer.rests` and counted as ``rests``. A non-loopback address
is served only with a secret.
"""

from __future__ import annotations

import ipaddress
import secrets
import select
import socket
import struct
import sys
import threading
import time
import tomllib
from collections import Counter, OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.engine.clock import check_clock
from hybridlab.engine.safe_stop import ramp_ticks, rest_of_ramp
from hybridlab.errors import ConfigError, DataFileError, HybridlabError
from hybridlab.net.frames import (
    BUSY,
    BYE,
    CHALLENGE,
    COMMAND,
    HELLO,
    MALFORMED,
    MEASUREMENT,
    MISMATCH,
    OUT_OF_RANGE,
    READY,
    REFUSED,
    REPLAYED,
    STOP,
    Frame,
    FrameBuffer,
    FrameError,
    pack,
    unpack_from,
)
from hybridlab.plants.virtual_lab import VirtualLab, lab_exchange, lab_reset

RECEIVE_SIZE = 65536
"""Bytes read per datagram: larger than any UDP payload, so an oversized one is seen whole."""
MAX_CHALLENGES = 64
"""Challenges kept at once (the oldest unused one is forgotten first)."""
HELLO_RATE = 20.0
"""HELLOs per second one source address may send (and as many at once); more are dropped."""
MAX_SOURCES = 1024
"""Source addresses whose HELLO budget is kept (the least recent is forgotten first)."""
OPENING = 5.0
"""Seconds a session may stay silent between READY and its first command."""
BATCH = 64
"""Datagrams read at once; the live session's commands among them are served first."""
POLL = 0.05
"""Seconds the server sleeps waiting for a datagram before it looks at its watchdog."""
RATE_LIMITED = "rate_limited"
STALE = "stale"
"""Drop reason of a keyed HELLO whose wall-clock timestamp is outside the HELLO window."""
HELLO_WINDOW = 30.0
"""Seconds a keyed HELLO's timestamp may differ from the server's wall clock (default of
``--hello-window``): a HELLO recorded longer ago is not answered at all."""
REUSE_PORT = getattr(socket, "SO_REUSEPORT", None)
RECEIVE_TIMEOUT = struct.pack("ll", 0, round(POLL * 1e6))
"""``SO_RCVTIMEO`` of the live session's socket: :data:`POLL` (``struct timeval``)."""
WATCHDOG = 0.5
"""Seconds of silence after which the live session ends (default of ``--watchdog``)."""
RAMP_TIME = 0.2
"""Seconds of the lab's own ramp to rest (default of ``--ramp-time``, as ``limits.ramp_time``)."""


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """A TOML file as a dict; :class:`DataFileError` naming the file when it is not one."""
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: no such {what} file")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None


def build_side(config: dict[str, Any], base_dir: Path) -> tuple[Any, float]:
    """The physical side of ``[lab]`` (default the ideal lab) loading ``[specimen]`` (when
    given), and ``run.dt`` (s), from a parsed TOML document (a whole test file will do)."""
    from hybridlab.config import RUN_FIELDS
    from hybridlab.registry import Context

    ctx = Context(config, base_dir)
    ctx.dt = ctx.values("run", RUN_FIELDS)["dt"]
    if not ctx.dt > 0:
        raise ConfigError("run.dt", ctx.dt, "a positive sample time such as '1 ms'")
    side = ctx.build("lab", default={"type": "ideal"})
    if "specimen" in config:
        side = side.with_specimen(ctx.build("specimen"))
    check_clock(side, ctx.dt, "run.dt", "lab")
    return side, ctx.dt


def build_lab(config: dict[str, Any], base_dir: Path) -> tuple[VirtualLab, float]:
    """:func:`build_side` for a virtual lab (a lab server serves one in this process)."""
    lab, dt = build_side(config, base_dir)
    if not isinstance(lab, VirtualLab):
        raise ConfigError("lab.type", config["lab"].get("type"), "a virtual lab to serve")
    return lab, dt


def check_port(flag: str, port: int, any_free: bool = False) -> None:
    """Refuse a port outside 1–65535 (0 too, meaning any free port, with ``any_free``)."""
    low = 0 if any_free else 1
    if isinstance(port, bool) or not isinstance(port, int) or not low <= port <= 65535:
        expected = "a port from 1 to 65535" + (" (0: any free port)" if any_free else "")
        raise ConfigError(flag, port, expected)


def command_ranges(config: dict[str, Any], base_dir: Path, side: Any) -> np.ndarray:
    """The range ``|c_i| ≤ r_i`` of each command channel of ``side`` (SI, ``(n_commands,)``).

    A channel's range is the smallest of: its bound in ``[limits] channels`` (e.g.
    ``channels = { damper_current = "2 A" }``), a limit of the side on the channel itself
    or on the quantity it commands (``actuator_stroke`` bounds
    ``actuator_displacement_command``), and the output range of its D/A converter
    (``full_scale / sensitivity``).

    Raises
    ------
    ConfigError
        When a command channel has none of them.
    """
    from hybridlab.registry import Context, channel_limits, read_limits

    ctx = Context(config, base_dir)
    plant = side.plant
    given = read_limits(
        ctx, getattr(plant, "limit_kinds", {}), getattr(plant, "limit_presets", {})
    )
    limits = [*side.limits(given), *channel_limits(ctx, side)]
    ranges = []
    missing = []
    for channel in side.command_channels:
        commanded = (channel.name, channel.name.removesuffix("_command"))
        bounds = [lim.value for lim in limits if not lim.rate and lim.channel in commanded]
        dac = getattr(side, "dac", {}).get(channel.name)
        if dac is not None:
            bounds.append(dac.full_scale / dac.sensitivity)
        if not bounds:
            missing.append(channel)
        ranges.append(min(bounds, default=np.inf))
    if missing:
        c = missing[0]
        raise ConfigError(
            f"limits.channels.{c.name}",
            "(missing)",
            f"the range of each command channel of the served lab, e.g. [limits] channels = "
            f'{{ {c.name} = "… {c.unit}" }}',
        )
    return np.array(ranges, dtype=float)


def check_bind(bind: str, secret: bytes | None) -> None:
    """Refuse a non-loopback address without a secret (every frame is then authenticated)."""
    try:
        address = ipaddress.ip_address(socket.gethostbyname(bind))
    except (OSError, ValueError):
        raise HybridlabError(f"--bind {bind}: not an address of this machine") from None
    if not address.is_loopback and not secret:
        raise HybridlabError(
            f"--bind {bind}: a non-loopback address needs a secret (--secret-file or "
            "--secret-env: every frame is then authenticated with HMAC-SHA256)"
        )


class LabServer:
    """One physical side behind a UDP socket (module docstring).

    Parameters
    ----------
    lab
        The physical side.
    dt
        Its sample time (s); a session of another ``dt`` is refused.
    ranges
        ``|command_i| ≤ ranges[i]`` (SI, :func:`command_ranges`); a command outside is
        refused.
    bind, port
        Address to serve (port 0: any free port, see :attr:`port`).
    secret
        Shared secret: every frame must carry its HMAC-SHA256 tag.
    watchdog
        Seconds of silence of the live session's client that end the session (s).
    ramp_time
        Seconds of the lab's ramp of its commands to rest when a session ends.
    hello_window
        With a secret: seconds a HELLO's timestamp (``time.time_ns`` of the client, under
        the tag) may differ from this server's wall clock; an older or newer HELLO is
        dropped (``stale``) unanswered. The two machines' clocks must agree to within it
        (NTP).

    Attributes
    ----------
    counters
        ``frames`` received, ``steps`` applied to the side, ``sessions`` opened,
        ``refused`` HELLOs (``busy`` among them), ``out_of_range`` commands,
        ``rate_limited`` HELLOs, ``watchdog`` sessions ended by the watchdog,
        ``non_finite_reply`` readings withheld, ``rests`` of the lab, and one count per
        drop reason.
    on_rest
        Called with each rest's record as it ends (``hybridlab lab serve`` prints it).
    rests
        One record per rest: ``silent_for`` (s since the session's last frame),
        ``took`` (s of the ramp, wall clock) and ``applied``, the commands applied at each
        tick of the ramp, ``(R, n_cmd)``.
    """

    def __init__(
        self,
        lab: VirtualLab,
        dt: float,
        ranges: np.ndarray,
        bind: str = "127.0.0.1",
        port: int = 0,
        secret: bytes | None = None,
        watchdog: float = WATCHDOG,
        ramp_time: float = RAMP_TIME,
        hello_window: float = HELLO_WINDOW,
    ) -> None:
        check_port("--port", port, any_free=True)
        check_bind(bind, secret)
        if not watchdog > 0:
            raise ConfigError("--watchdog", watchdog, "a positive time such as '0.5 s'")
        if not ramp_time >= 0:
            raise ConfigError("--ramp-time", ramp_time, "a time of 0 s or more such as '0.2 s'")
        if not hello_window > 0:
            raise ConfigError("--hello-window", hello_window, "a positive time such as '30 s'")
        self.hello_window_ns = round(hello_window * 1e9)
        self.lab = lab
        self.dt = dt
        self.secret = secret or None
        self.watchdog = watchdog
        self.ramp_ticks = ramp_ticks(ramp_time, dt)
        self.rests: list[dict[str, Any]] = []
        self.on_rest: Callable[[dict[str, Any]], None] | None = None
        self.p, state_size = lab.compiled(1)
        self.s = np.zeros((1, state_size))
        n_ch = len(lab.truth_channels)
        self.n_commands = len(lab.command_channels)
        self.ranges = np.asarray(ranges, dtype=float)
        if self.ranges.shape != (self.n_commands,) or not np.all(self.ranges > 0):
            raise ConfigError("limits.channels", ranges, "a positive range per command channel")
        self._reading = np.zeros((1, 2 * n_ch))  # what a MEASUREMENT carries, in place
        self._finite = np.zeros((1, 2 * n_ch), dtype=bool)
        self._measurement = FrameBuffer(2 * n_ch)  # the reply, built in place
        self._received = bytearray(RECEIVE_SIZE)  # every datagram is read into it
        self.measured = self._reading[:, :n_ch]
        self.truth = self._reading[:, n_ch:]
        self._ranges = self.ranges.tolist()
        self.command = np.zeros((1, self.n_commands))
        self.counters: Counter[str] = Counter()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
        try:
            if REUSE_PORT is not None:  # for the live session's socket (serve)
                self.sock.setsockopt(socket.SOL_SOCKET, REUSE_PORT, 1)
            self.sock.bind((bind, port))
        except OSError as err:
            self.sock.close()
            raise HybridlabError(f"--port {port}: cannot serve {bind}:{port} ({err})") from None
        self.port: int = self.sock.getsockname()[1]
        self._session: int | None = None
        self._nonce = 0
        self._peer: Any = None
        self._link: socket.socket | None = None
        self._challenges: OrderedDict[int, int] = OrderedDict()  # nonce -> session
        self._budgets: OrderedDict[str, tuple[float, float]] = OrderedDict()  # tokens, when
        self._heard = 0.0
        self._seq_in = 0
        self._seq_out = 0
        self._step = -1
        self._ramp = 1.0  # the session's ramp: 1 until its safe stop begins
        self.stopped = threading.Event()
        lab_reset(self.p[0], self.s[0], self.measured[0], self.truth[0])  # compile now
        lab_exchange(0, self.p[0], self.s[0].copy(), self.command[0], *self._scratch(), 0.5)

    def _scratch(self) -> tuple[np.ndarray, np.ndarray]:
        return self.measured[0].copy(), self.truth[0].copy()

    def serve(self, spin: bool = False) -> None:
        """Answer frames until :meth:`stop` (or until the socket is closed); with ``spin``,
        poll the socket instead of sleeping in ``recvfrom`` — a round trip shorter by the
        wake-up of a sleeping process (about 80 µs here), for a core kept busy.

        The live session has a socket of its own on the same port, connected to its
        client (``SO_REUSEPORT``: the kernel gives it that client's datagrams, and queues
        the others apart), and it is read first: a flood of other datagrams fills the
        other socket's queue, not the session's."""
        self.sock.setblocking(False)
        while not self.stopped.is_set():
            self.watch()
            if self._link is not None and not spin:  # sleep in the session's own receive
                self._drain(self._link, wait=True)
                self._drain(self.sock)
                continue
            sockets = [self.sock] if self._link is None else [self._link, self.sock]
            try:
                ready = sockets if spin else select.select(sockets, [], [], POLL)[0]
            except (OSError, ValueError):  # the socket is closed
                break
            for sock in sockets:
                if sock in ready:
                    self._drain(sock)

    def _drain(self, sock: socket.socket, wait: bool = False) -> None:
        """Answer up to :data:`BATCH` datagrams waiting at ``sock`` (``wait``: the first
        one awaited up to :data:`POLL`, in the receive itself: the session's socket blocks
        with that timeout, so no ``select`` stands between a command and its answer)."""
        received = self._received
        flags = 0 if wait else socket.MSG_DONTWAIT
        for _ in range(BATCH):
            try:
                size, peer = sock.recvfrom_into(received, RECEIVE_SIZE, flags)
            except OSError:  # nothing waiting, or the session's socket closed meanwhile
                return
            flags = socket.MSG_DONTWAIT
            reply = self.handle(received, peer, size)
            if reply is not None:
                try:
                    sock.sendto(reply, peer)
                except OSError:  # e.g. a full send buffer: the client counts it lost
                    self.counters["unsent"] += 1

    def _connect(self, peer: Any) -> socket.socket | None:
        """A socket of the live session, on the server's port, connected to ``peer``
        (``None`` where the system cannot share the port: the session is served on the
        server's socket)."""
        if REUSE_PORT is None:
            return None
        link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            link.setsockopt(socket.SOL_SOCKET, REUSE_PORT, 1)
            link.bind(self.sock.getsockname())
            link.connect(peer)
        except OSError:
            link.close()
            return None
        # blocking, with the kernel's timeout: a receive sleeps at most POLL, and nothing
        # polls before it (as Python's own timeouts would); the others pass MSG_DONTWAIT
        link.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, RECEIVE_TIMEOUT)
        return link

    def stop(self) -> None:
        """End :meth:`serve` (within its :data:`POLL`) and close the sockets."""
        self.stopped.set()
        self.sock.close()
        if self._link is not None:
            self._link.close()

    def watch(self) -> None:
        """The server's watchdog: end the live session if its client has been silent past
        ``watchdog`` (before its first command, :data:`OPENING` at least), and bring the
        side to rest."""
        if self._session is None:
            return
        allowed = self.watchdog if self._step >= 0 else max(self.watchdog, OPENING)
        silent = time.monotonic() - self._heard
        if silent <= allowed:
            return
        self.counters["watchdog"] += 1
        self._end(f"its client silent for {silent:.2f} s (watchdog {allowed:g} s)")

    def _end(self, why: str) -> None:
        """End the live session and bring the side to rest."""
        assert self._session is not None
        who = f"session {self._session:016x} of {_address(self._peer)}"
        log(f"{who} {why}: the lab is brought to rest")
        self._session = None
        if self._link is not None:
            self._link.close()
            self._link = None
        self._rest()

    def _rest(self) -> None:
        """Ramp the lab's commands to rest on the line of the session's ramp and hold them
        there (module docstring); a side whose state is not finite is reset to rest at
        once."""
        silent_for = time.monotonic() - self._heard
        n_cmd = self.n_commands
        ramps = rest_of_ramp(self._ramp, self.ramp_ticks)
        applied = np.zeros((ramps.size, n_cmd))
        begun = time.perf_counter()
        finite = np.all(np.isfinite(self.s)) and np.all(np.isfinite(self.measured))
        if not (finite and np.all(np.isfinite(self.truth))):
            lab_reset(self.p[0], self.s[0], self.measured[0], self.truth[0])
        else:
            for j, ramp in enumerate(ramps):
                deadline = begun + j * self.dt
                while time.perf_counter() < deadline:
                    time.sleep(min(self.dt, max(0.0, deadline - time.perf_counter())))
                self._step += 1
                lab_exchange(self._step, self.p[0], self.s[0], self.command[0],
                             self.measured[0], self.truth[0], ramp)  # fmt: skip
                applied[j] = self.s[0, self.s.shape[1] - n_cmd :]
        self._ramp = 0.0
        rest = {"silent_for": silent_for, "took": time.perf_counter() - begun, "applied": applied}
        self.rests.append(rest)
        self.counters["rests"] += 1
        if self.on_rest is not None:
            self.on_rest(rest)

    def handle(
        self, data: bytes | bytearray, peer: Any = ("127.0.0.1", 0), size: int | None = None
    ) -> bytes | memoryview | None:
        """The reply to one datagram from ``peer`` (its first ``size`` bytes of ``data``,
        all by default), or ``None`` when it is dropped (and counted). A MEASUREMENT is a
        view of the server's reply buffer, valid until the next call."""
        self.counters["frames"] += 1
        try:
            kind, session, seq, step, nonce, stamp, values = unpack_from(
                data, len(data) if size is None else size, self.secret
            )
            if kind == HELLO:
                frame = Frame(kind, session, seq, step, nonce, stamp, np.array(values))
                return self._hello(frame, peer)
            if kind not in (COMMAND, STOP, BYE):
                raise FrameError(MALFORMED, "only HELLO, COMMAND, STOP and BYE frames are served")
            if session != self._session or nonce != self._nonce or seq <= self._seq_in:
                raise FrameError(REPLAYED, "not the live session, or an old sequence number")
            if kind == BYE:
                self._end("ended by its client")
                return None
            if step <= self._step:
                raise FrameError(REPLAYED, f"step {step} is already done")
            if kind == STOP:
                if len(values) != 1 or not 0.0 <= values[0] < 1.0 or values[0] > self._ramp:
                    raise FrameError(MALFORMED, f"a ramp {values} after {self._ramp:g}")
            elif self._ramp < 1.0:
                raise FrameError(MALFORMED, "a command after the safe stop began")
            elif len(values) != self.n_commands:
                raise FrameError(MALFORMED, f"{len(values)} commands")
        except FrameError as err:
            self.counters[err.reason] += 1
            return None
        self._seq_in, self._heard = seq, time.monotonic()
        if kind == STOP:
            self._ramp = values[0]
            return self._step_lab(step, session, nonce)
        for i, (c, r) in enumerate(zip(values, self._ranges, strict=True)):
            if abs(c) > r:
                self.counters["out_of_range"] += 1
                refusal = (OUT_OF_RANGE, i, c, self.ranges[i])
                return self._reply(REFUSED, step, np.array(refusal))
        command = self.command[0]
        for i, c in enumerate(values):
            command[i] = c
        return self._step_lab(step, session, nonce)

    def _step_lab(self, step: int, session: int, nonce: int) -> memoryview | None:
        """Step the side over tick ``step`` with the session's ramp; its MEASUREMENT, or
        ``None`` when a reading is not finite (the session then ends)."""
        self._step = step
        lab_exchange(step, self.p[0], self.s[0], self.command[0], self.measured[0],
                     self.truth[0], self._ramp)  # fmt: skip
        self.counters["steps"] += 1
        if not np.isfinite(self._reading, out=self._finite).all():
            self.counters["non_finite_reply"] += 1
            self._end("ended: a reading that is not finite is not sent")
            return None
        self._seq_out += 1
        reply = self._measurement
        reply.values[:] = self._reading[0]
        return reply.seal(MEASUREMENT, session, self._seq_out, step, nonce,
                          time.perf_counter_ns(), self.secret)  # fmt: skip

    def _hello(self, frame: Any, peer: Any) -> bytes | None:
        if not self._within_budget(str(peer[0])):
            raise FrameError(RATE_LIMITED, f"more than {HELLO_RATE:g} HELLOs a second")
        if self.secret and abs(time.time_ns() - frame.timestamp) > self.hello_window_ns:
            raise FrameError(STALE, "a HELLO from outside the HELLO window")
        if frame.values.size != 3:
            raise FrameError(MALFORMED, "a HELLO carries commands, channels and dt")
        if frame.nonce == 0:
            nonce = secrets.randbits(64) or 1
            self._challenges[nonce] = frame.session
            while len(self._challenges) > MAX_CHALLENGES:
                self._challenges.popitem(last=False)
            return self._reply(CHALLENGE, -1, np.zeros(0), frame.session, nonce)
        if self._challenges.get(frame.nonce) != frame.session:
            raise FrameError(
                REPLAYED, "a challenge this server did not give, or gave and saw used"
            )
        del self._challenges[frame.nonce]
        n_cmd, n_ch, dt = frame.values
        mine = (self.n_commands, self.measured.shape[1], self.dt)
        if (n_cmd, n_ch) != mine[:2] or abs(dt - self.dt) > 1e-12 * self.dt:
            self.counters["refused"] += 1
            values = np.array((MISMATCH, *mine), dtype=float)
            return self._reply(REFUSED, -1, values, frame.session, frame.nonce)
        self.watch()
        if self._session is not None:
            self.counters["refused"] += 1
            self.counters["busy"] += 1
            log(
                f"HELLO from {_address(peer)} refused: session {self._session:016x} of "
                f"{_address(self._peer)} is live"
            )
            values = np.array((BUSY, *mine), dtype=float)
            return self._reply(REFUSED, -1, values, frame.session, frame.nonce)
        self._session, self._nonce, self._peer = frame.session, frame.nonce, peer
        self._link = self._connect(peer)
        self._seq_in, self._step, self._heard = frame.seq, -1, time.monotonic()
        self._ramp = 1.0
        lab_reset(self.p[0], self.s[0], self.measured[0], self.truth[0])
        self.counters["sessions"] += 1
        log(f"session {frame.session:016x} opened by {_address(peer)}")
        return self._reply(READY, -1)

    def _within_budget(self, source: str) -> bool:
        """Spend one HELLO of ``source``'s budget (a token bucket of :data:`HELLO_RATE`
        per second, as many at once); ``False`` when it is spent."""
        now = time.monotonic()
        tokens, then = self._budgets.pop(source, (HELLO_RATE, now))
        tokens = min(HELLO_RATE, tokens + (now - then) * HELLO_RATE)
        self._budgets[source] = (tokens - 1.0, now) if tokens >= 1.0 else (tokens, now)
        while len(self._budgets) > MAX_SOURCES:
            self._budgets.popitem(last=False)
        return tokens >= 1.0

    def _reply(
        self,
        kind: int,
        step: int,
        values: np.ndarray | None = None,
        session: int | None = None,
        nonce: int | None = None,
    ) -> bytes:
        self._seq_out += 1
        if values is None:
            values = self._reading[0]
        sid = self._session if session is None else session
        assert sid is not None
        return pack(kind, sid, self._seq_out, step, self._nonce if nonce is None else nonce,
                    time.perf_counter_ns(), values, self.secret)  # fmt: skip


def log(message: str) -> None:
    """One line on the server's standard error."""
    print(f"hybridlab lab: {message}", file=sys.stderr, flush=True)


def _address(peer: Any) -> str:
    return f"{peer[0]}:{peer[1]}" if peer else "(none)"
