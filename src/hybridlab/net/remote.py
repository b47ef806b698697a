"""The remote physical side: ``[lab] type = "remote"``, a lab served by ``hybridlab lab serve``.

On the numerical side the remote lab stands where a virtual lab would: the method sees the
same channels and limits, taken from ``rig`` — the description of the physical side's
transfer system, the same table as the served lab's ``[lab]`` (a method needs the rig's
parameters, e.g. IFDL's slab and shaker masses, 000 Eq. 3.6). Its specimen and sensors
are the server's.

Each tick of the real-time loop (:func:`~hybridlab.engine.realtime.run_realtime`) sends
the command of tick ``k`` (:mod:`hybridlab.net.frames`) and waits for the measurement of
tick ``k`` until ``deadline`` after sending. In time, it is the sample of ``t_{k+1}``,
exactly what an in-process lab returns (DESIGN "Time and the clock"): a remote run adds
no latency in samples. Late or never, the frame is *lost*: the last measurement is held,
and ``max_lost`` consecutive losses trip the test (the communication watchdog). The round
trip of every answered frame and which frames were lost go into the result. The deadline
bounds the wait: a frame that arrived within it is used even when this process is
preempted before it reads the clock, so a recorded round trip may exceed the deadline.

An answer of the session that is not the measurement of the tick — the server's REFUSED
(a command outside its range), or a frame of the wrong kind, e.g. the test's own command
reflected back — is refused: the tick counts as lost and :attr:`RemoteLab.refused` says
why, which stops the run at once (``communication_loss``, with a ``frame_refused`` event
naming the cause).
"""

from __future__ import annotations

import os
import secrets
import socket
import stat
import time
from pathlib import Path
from typing import Any, Self

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net.frames import (
    BUSY,
    BYE,
    CHALLENGE,
    COMMAND,
    HEADER,
    HELLO,
    KINDS,
    MAX_FRAME,
    MEASUREMENT,
    OUT_OF_RANGE,
    READY,
    REFUSED,
    STOP,
    FrameBuffer,
    FrameError,
    pack,
    unpack_from,
)

KIND_NAMES = dict(
    zip(
        KINDS,
        ("HELLO", "READY", "REFUSED", "COMMAND", "MEASUREMENT", "CHALLENGE", "BYE", "STOP"),
        strict=True,
    )
)

CONNECT_TIMEOUT = 2.0
"""Seconds the numerical side waits for ``READY`` (per attempt, three attempts)."""


class LinkedSide:
    """What every physical side across a link shares (``remote``, ``udp_frames``,
    ``openfresco_target``): the rig is elsewhere, so the generated loop's compiled pieces
    hold no state here and the specimen is the far end's."""

    remote = True
    kernel = ("hybridlab.net.remote", "remote_exchange", "remote_reset")
    """Compiled pieces of the generated loop: the state of a linked side is not here."""
    ramps_on_loss = False
    """The far end ramps to rest on its own when the frames stop coming."""
    rig: Any

    def with_specimen(self, specimen: object) -> Self:
        """The same side: its specimen is the one at the far end."""
        return self

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """The trip limits the rig declares."""
        return list(self.rig.limits(given))

    def compiled(self, batch: int) -> tuple[np.ndarray, int]:
        """No parameters and no state in this process."""
        return np.zeros((batch, 1)), 0


class RemoteLab(LinkedSide):
    """A physical side behind ``hybridlab lab serve`` (module docstring).

    Parameters
    ----------
    rig
        The description of the served physical side (its channels, parameters, limits).
    host, port
        The server's address.
    dt
        The test's sample time (s); the server refuses another.
    deadline
        How long after sending a command its measurement may arrive (s).
    max_lost
        Consecutive lost frames that trip the test.
    secret
        Shared secret of the HMAC-SHA256 tag on every frame (the server's ``--secret``).
    """

    def __init__(
        self,
        rig: Any,
        host: str,
        port: int,
        dt: float,
        deadline: float,
        max_lost: int,
        secret: bytes | None = None,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
            raise ConfigError("lab.port", port, "a UDP port from 1 to 65535")
        if not deadline > 0:
            raise ConfigError("lab.deadline", deadline, "a positive time such as '0.5 ms'")
        if max_lost < 1:
            raise ConfigError("lab.max_lost", max_lost, "a count of 1 or more")
        self.rig = rig
        self.plant = rig.plant
        self.address = (host, port)
        self.peer = (resolve(host, "lab.host"), port)
        self.dt = dt
        self.deadline = deadline
        self.max_lost = max_lost
        self.secret = secret
        self.command_channels: tuple[Channel, ...] = rig.command_channels
        self.truth_channels: tuple[Channel, ...] = rig.truth_channels
        self.measurement_channels: tuple[Channel, ...] = rig.measurement_channels
        self.sensed: tuple[Channel, ...] = rig.sensed
        self.sock: socket.socket | None = None
        self.live = False
        self.round_trip = np.zeros(0)
        self.lost = np.zeros(0)
        self.dropped = 0
        self.refused: str | None = None
        self.n_refused = 0

    @property
    def title(self) -> str:
        """What the lab is, in a few words."""
        return f"{self.rig.title} at {self.address[0]}:{self.address[1]}"

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """A ``frame_refused`` event naming the first answer refused (module docstring),
        and a ``frames_lost`` event when frames were lost."""
        out = []
        if self.refused is not None:
            out.append(
                Event(
                    self.refused_at * self.dt,
                    "frame_refused",
                    f"{self.refused} ({self.n_refused} refused in all)",
                )
            )
        lost = int(self.lost[:n_ticks].sum())
        if lost:
            first = int(np.flatnonzero(self.lost)[0])
            out.append(
                Event(
                    first * self.dt,
                    "frames_lost",
                    f"{lost} of {n_ticks} measurement frames from {self.title} came later "
                    f"than {self.deadline * 1e3:g} ms, never, or were refused; the last "
                    "measurement was held",
                )
            )
        return out

    def open(self, n_ticks: int, measured: np.ndarray, truth: np.ndarray) -> None:
        """Open a session: ask for the server's challenge, repeat it in the HELLO; the
        server brings its side to rest and sends the first reading into ``measured`` and
        ``truth``."""
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(self.peer)
        self.sock.setblocking(False)
        self.session = secrets.randbits(64)
        self.nonce = 0
        self.seq = 0
        self.seq_in = 0
        self.round_trip = np.full(n_ticks, np.nan)
        self.lost = np.zeros(n_ticks)
        self.dropped = 0
        self.refused, self.refused_at, self.n_refused = None, 0, 0
        n_ch = len(self.truth_channels)
        self._command = FrameBuffer(len(self.command_channels))  # built in place each tick
        self._stop = FrameBuffer(1)  # a tick of the safe stop: its ramp
        self._received = bytearray(MAX_FRAME + 1)  # every datagram is read into it
        values = np.frombuffer(self._received, dtype=">f8", count=2 * n_ch, offset=HEADER.size)
        self._measured, self._truth = values[:n_ch], values[n_ch:]  # of a MEASUREMENT
        hello = (len(self.command_channels), n_ch, self.dt)
        where = f"lab at {self.address[0]}:{self.address[1]}"
        for _ in range(3):
            self.nonce = 0
            self.seq += 1
            self._send(HELLO, -1, hello)
            answer = self._receive(-1, time.perf_counter_ns() + round(CONNECT_TIMEOUT * 1e9))
            if answer is None or answer[0] != CHALLENGE or answer[1] == 0:
                continue
            self.nonce = answer[1]
            self.seq += 1
            self._send(HELLO, -1, hello)
            answer = self._receive(-1, time.perf_counter_ns() + round(CONNECT_TIMEOUT * 1e9))
            if answer is None:
                continue
            kind, _, answered = answer
            if kind == REFUSED and len(answered) == 4:
                self.close()
                why, *theirs = answered
                if why == BUSY:
                    raise HybridlabError(
                        f"{where}: it is serving another test (a live session); try again "
                        "when that test has ended"
                    )
                raise HybridlabError(
                    f"{where}: it serves {theirs[0]:g} commands, {theirs[1]:g} channels at "
                    f"dt = {theirs[2] * 1e3:g} ms; this test has {hello[0]} commands, "
                    f"{hello[1]} channels at dt = {self.dt * 1e3:g} ms"
                )
            if kind == READY and len(answered) == 2 * n_ch:
                measured[:] = answered[:n_ch]
                truth[:] = answered[n_ch:]
                self.live = True
                return
        self.close()
        clocks = " and a clock within its --hello-window of this one" if self.secret else ""
        raise HybridlabError(
            f"{where}: no answer (is `hybridlab lab serve` running there, with the same "
            f"secret{clocks}?)"
        )

    def exchange(
        self,
        k: int,
        command: np.ndarray,
        measured: np.ndarray,
        truth: np.ndarray,
        ramp: float = 1.0,
    ) -> bool:
        """Send the command of tick ``k``; the measurement of tick ``k`` into ``measured``
        and ``truth`` if it arrives within the deadline (``True``), else hold them.

        With ``ramp < 1`` (a stop, :mod:`hybridlab.engine.safe_stop`) a STOP frame carries
        the ramp instead of the command: the served lab ramps what it applied last to rest
        with it, as a lab in process does (:mod:`hybridlab.net.frames`); were the frames to
        stop coming, its own rest would go on down the same line.
        """
        self.seq += 1
        sent = self._send(COMMAND, k, command) if ramp >= 1.0 else self._send(STOP, k, ramp)
        answer = self._receive(k, sent + round(self.deadline * 1e9))
        if answer is None or answer[0] != MEASUREMENT:
            self.lost[k] = 1.0
            if answer is not None:
                self._refuse(k, answer[0], answer[2])
            return False
        np.copyto(measured, self._measured)  # from the frame received, in place
        np.copyto(truth, self._truth)
        self.round_trip[k] = (time.perf_counter_ns() - sent) * 1e-9
        return True

    def _refuse(self, k: int, kind: int, values: tuple[float, ...]) -> None:
        """Note an answer to tick ``k`` that is not its measurement (module docstring)."""
        self.n_refused += 1
        if self.refused is not None:
            return
        self.refused_at = k
        where = f"{self.address[0]}:{self.address[1]}"
        if kind == REFUSED and len(values) == 4 and values[0] == OUT_OF_RANGE:
            i, value, bound = int(values[1]), values[2], values[3]
            name = self.command_channels[i].name if 0 <= i < len(self.command_channels) else i
            self.refused = (
                f"the lab at {where} refused the command of tick {k}: {name} = {value:g} is "
                f"outside its range ±{bound:g}"
            )
        else:
            name = KIND_NAMES.get(kind, str(kind))
            self.refused = (
                f"a {name} frame came from {where} for tick {k}, where only its MEASUREMENT "
                "is accepted (a reflected or misdirected frame); the run was stopped"
            )

    def _send(self, kind: int, step: int, values: Any) -> int:
        assert self.sock is not None
        now = time.perf_counter_ns()
        data: bytes | memoryview
        if kind in (COMMAND, STOP):  # every tick: the frame built in place
            frame = self._command if kind == COMMAND else self._stop
            frame.values[:] = values
            data = frame.seal(kind, self.session, self.seq, step, self.nonce, now, self.secret)
        else:
            stamp = time.time_ns() if kind == HELLO else now  # a keyed server checks it
            data = pack(kind, self.session, self.seq, step, self.nonce, stamp, values,
                        self.secret)  # fmt: skip
        self.sock.send(data)
        return now

    def _receive(self, step: int, until: int) -> tuple[int, int, tuple[float, ...]] | None:
        """The server's answer to ``step`` — its kind, nonce and values — or ``None`` at
        ``until`` (ns); stale, forged or malformed datagrams are skipped and counted in
        :attr:`dropped`. The datagram stays in the receive buffer until the next one."""
        assert self.sock is not None
        sock, received = self.sock, self._received
        n_values = 2 * len(self.truth_channels)
        while True:  # poll: waking a sleeping thread costs more than the round trip
            if time.perf_counter_ns() >= until:
                return None
            try:
                size = sock.recv_into(received)
            except BlockingIOError:
                continue
            except ConnectionRefusedError:  # nobody at the port (ICMP): wait out the deadline
                continue
            try:
                kind, session, seq, of_step, nonce, _, values = unpack_from(
                    received, size, self.secret
                )
            except FrameError:
                self.dropped += 1
                continue
            fresh = (
                session == self.session
                and seq > self.seq_in
                and (nonce == self.nonce or (self.nonce == 0 and kind == CHALLENGE))
            )
            if not fresh or of_step != step:
                self.dropped += int(not fresh)
                continue
            if kind == MEASUREMENT and len(values) != n_values:
                self.dropped += 1
                continue
            self.seq_in = seq
            return kind, nonce, values

    def close(self) -> None:
        """End the session with a BYE (the server brings its side to rest; were it lost,
        the server's watchdog would) and close the socket."""
        if self.sock is not None:
            if self.live:
                self.live = False
                self.seq += 1
                try:
                    self._send(BYE, -1, ())
                except OSError:  # nobody at the port any more
                    pass
            self.sock.close()
            self.sock = None

    def link(self) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """The counts of the last session (``frames_lost``, ``frames_dropped``: answers
        skipped as stale, forged or malformed) and its per-tick series (``round_trip``, s,
        NaN when lost; ``lost``, 0 or 1)."""
        counts = {"frames_lost": float(self.lost.sum()), "frames_dropped": float(self.dropped)}
        return counts, {"round_trip": self.round_trip, "lost": self.lost}


def secret_from_env(name: str, key: str = "lab.secret_env") -> bytes | None:
    """The shared secret in environment variable ``name`` (``""``: no secret); ``key``
    names the setting in the error."""
    if not name:
        return None
    value = os.environ.get(name, "")
    if not value:
        raise ConfigError(key, name, "the name of a set environment variable")
    return value.encode()


def secret_from_file(path: str | Path, key: str = "lab.secret_file") -> bytes:
    """The shared secret in file ``path`` (surrounding white space stripped); the file
    must be readable by its owner only (``chmod 600``).

    Raises
    ------
    ConfigError
        For a missing, empty, unreadable file, or one its group or others may read.
    """
    path = Path(path)
    try:
        mode = path.stat().st_mode
        if mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise ConfigError(
                key,
                str(path),
                f"a key file only its owner may read (it is "
                f"{stat.filemode(mode)}: chmod 600 {path})",
            )
        value = path.read_bytes().strip()
    except OSError as err:
        raise ConfigError(key, str(path), f"a readable key file ({err.strerror})") from None
    if not value:
        raise ConfigError(key, str(path), "a key file that is not empty")
    return value


def resolve(host: str, key: str) -> str:
    """The IPv4 address of ``host``; :class:`ConfigError` naming ``key`` when it has none."""
    try:
        return str(socket.getaddrinfo(host, None, socket.AF_INET, socket.SOCK_DGRAM)[0][4][0])
    except (OSError, UnicodeError) as err:
        reason = getattr(err, "strerror", None) or str(err)
        raise ConfigError(key, host, f"a host name or address that resolves ({reason})") from None


@njit(cache=True)
def remote_reset(p: np.ndarray, s: np.ndarray, measurement: np.ndarray, truth: np.ndarray) -> None:
    """At rest until the server's first reading arrives."""
    measurement[:] = 0.0
    truth[:] = 0.0


@njit(cache=True)
def remote_exchange(
    k: int, p: np.ndarray, s: np.ndarray,
    command: np.ndarray, measurement: np.ndarray, truth: np.ndarray, ramp: float = 1.0,
) -> None:  # fmt: skip
    """Nothing in process: the real-time loop exchanges frames between the compiled pieces."""
    return None
