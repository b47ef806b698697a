"""OpenFresco's predictor–corrector target protocol, both ways.

OpenFresco's ``ECSpeedgoat`` and ``ECxPCtarget`` controls (OpenFresco
``SRC/experimentalControl/ECSpeedgoat.cpp``, ``ECxPCtarget.cpp``) drive a real-time target
that runs the actuator loop and a predictor–corrector at its own rate, while the
finite-element (FE) side steps at a slower one. Both sides exchange vectors of
:data:`DATA_SIZE` ``float64`` (``OF_Network_dataSize``) in the host's byte order
(little-endian here), over TCP (a plain stream of such vectors) or UDP (one vector per
datagram, after the client's one-byte datagram ``a`` and the target's one-byte answer, as
OpenSees' ``UDP_Socket::setUpConnection`` does):

- FE → target: ``[newTarget, ctrlSignal_1 … ctrlSignal_m, 0 …]``;
- target → FE: ``[switchPC, atTarget, daqSignal_1 … daqSignal_n, 0 …]``, one every
  sample of the target.

The FE side (:class:`OpenFrescoTarget`, ``[lab] type = "openfresco_target"``) does what
the C++ control does:

- *set-up*: ``acquire()``; the control offsets (the initial reading of the output channel
  of the same name, for the channels of ``relative_control``) are sent with
  ``newTarget = 0``, twice; the daq offsets (minus the initial reading, for
  ``relative_daq``) are kept; then ``control()`` starts the predictor–corrector;
- *each step*: ``ctrlSignal = command + ctrl offset`` and ``control()`` — send
  ``newTarget = 1`` twice, read until ``switchPC = 1``, send ``newTarget = 0`` twice, read
  until ``switchPC = 0`` — then ``acquire()``, read until ``atTarget = 1``; the
  measurement is ``daqSignal + daq offset``;
- *at the end*: ``newTarget = −1``, sent twice.

The target (:class:`TargetEmulator`, ``hybridlab lab serve FILE --protocol openfresco``)
wraps a virtual lab and steps it at the lab's ``dt`` on the wall clock, ``N`` samples per
FE step (``--substeps``). Its command comes from a polynomial predictor–corrector
(Mosqueda, Stojadinovic & Mahin 2007; Schellenberg, Mahin & Fenves 2009), with ``x = i/N``
the fraction of the FE step elapsed at its ``i``-th sample and ``d_1, d_2, …`` the targets
received, newest first:

- *predict* (waiting for the next target): the Lagrange polynomial of order ``p`` through
  the last ``p + 1`` targets at ``x = 0, −1, …, −p``, evaluated at ``x``, e.g. for
  ``p = 2``: ``d(x) = d_1 (1+x)(2+x)/2 − d_2 x(2+x) + d_3 x(1+x)/2``. It goes on up to
  ``x = (N−1)/N`` and holds there (a late target is waited for, not run past);
- *correct* (a new target ``d_new`` received at ``x = ξ``, the command then ``d_ξ``): the
  polynomial through ``d_new`` at ``x = 1``, ``d_ξ`` at ``ξ`` and the older targets
  ``d_3 … d_{p+1}`` at ``x = −1 … −(p−1)`` (``d_ξ`` replaces ``d_2`` at 0), so the path
  is continuous at ``ξ`` and ends on the target; at ``x = 1`` the command is ``d_new``
  exactly.

``switchPC`` echoes the handshake: it becomes 1 in the sample that takes a new target
(``newTarget`` going to 1) and 0 in the one that sees ``newTarget`` back at 0.
``atTarget`` becomes 0 when a target is taken and 1 in the sample whose command is the
target: the daq of that frame is the lab's reading one sample after the command (DESIGN
"Time and the clock"), and every later frame repeats ``atTarget = 1`` and that reading (a
sample-and-hold of the daq at the target) until the next target, so that whichever of them
``acquire()`` reads, it reads the specimen at the target. A new target thus reaches
``atTarget`` ``N`` samples after the previous one when it comes in time. Before the first
target (and during set-up) the lab holds its rest and ``atTarget = 1``.
``newTarget = −1``, a closed connection, or ``--watchdog`` of silence ends the session:
the lab ramps its commands to rest (:mod:`hybridlab.contracts`, "The safe stop").
"""

from __future__ import annotations

import select
import socket
import sys
import threading
import time
from collections import Counter
from typing import Any

import numpy as np

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.engine.safe_stop import SentRamp, ramp_ticks, rest_of_ramp
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net.lab_server import check_bind, check_port
from hybridlab.net.remote import LinkedSide, resolve
from hybridlab.plants.virtual_lab import VirtualLab, lab_exchange, lab_reset

DATA_SIZE = 256
"""``OF_Network_dataSize``: float64 per vector, either way."""
MESSAGE = 8 * DATA_SIZE
"""Bytes per vector."""
NEW_TARGET, END = 1.0, -1.0
"""The ``newTarget`` flag of a new target and of the end of the test (0 otherwise)."""
HELLO, HELLO_BACK = b"a", b"b"
"""The one-byte datagrams of ``UDP_Socket::setUpConnection`` (client, then server)."""
TRANSPORTS = ("tcp", "udp")
CONNECT_TIMEOUT = 5.0
"""Seconds the FE side waits for the target to accept it and for its first reading."""


def lagrange(nodes: np.ndarray, values: np.ndarray, x: float) -> np.ndarray:
    """The Lagrange polynomial through ``(nodes[j], values[j])`` at ``x``.

    ``Σ_j values[j] Π_{m≠j} (x − nodes[m]) / (nodes[j] − nodes[m])``; ``values`` is
    ``(p + 1, n)``, one row per node; the result is ``(n,)``.
    """
    out = np.zeros(values.shape[1])
    for j in range(nodes.size):
        w = 1.0
        for m in range(nodes.size):
            if m != j:
                w *= (x - nodes[m]) / (nodes[j] - nodes[m])
        out += w * values[j]
    return out


class PredictorCorrector:
    """The target's polynomial predictor–corrector of order ``p`` (module docstring).

    Parameters
    ----------
    substeps
        ``N``: samples of the target per FE step.
    order
        ``p`` (1, 2 or 3).
    start
        The command at rest (every past target starts there), ``(n,)``.
    """

    def __init__(self, substeps: int, order: int, start: np.ndarray) -> None:
        self.n = substeps
        self.order = order
        self.targets = np.tile(np.asarray(start, dtype=float), (order + 1, 1))
        self.command = self.targets[0].copy()
        self.i = 0
        self.correcting = False
        self.xi = 0.0
        self.at_xi = self.command.copy()

    def take(self, target: np.ndarray) -> None:
        """A new target: it is ``d_1`` now; correct from the command at ``ξ = i/N``."""
        self.targets[1:] = self.targets[:-1].copy()
        self.targets[0] = target
        self.xi = self.i / self.n
        self.at_xi = self.command.copy()
        self.correcting = True

    def step(self) -> bool:
        """Advance one sample; the new :attr:`command`; ``True`` when it is the target."""
        self.i = min(self.i + 1, self.n if self.correcting else self.n - 1)
        x = self.i / self.n
        p = self.order
        if not self.correcting:
            nodes = -np.arange(p + 1, dtype=float)
            self.command = lagrange(nodes, self.targets, x)
            return False
        if self.i == self.n:
            self.command = self.targets[0].copy()
            self.correcting = False
            self.i = 0
            return True
        nodes = np.array([1.0, self.xi, *(-np.arange(1, p, dtype=float))])
        values = np.vstack([self.targets[0], self.at_xi, self.targets[2 : p + 1]])
        self.command = lagrange(nodes, values, x)
        return False


class OpenFrescoTarget(LinkedSide):
    """The FE side of an ``ECSpeedgoat``/``ECxPCtarget``-style target (module docstring).

    Parameters
    ----------
    rig
        The description of the target's physical side: its command channels are the
        trial control points (``ctrlSignal`` in their order), its limits are the test's.
    output
        The output control points: names of the rig's channels in ``daqSignal`` order;
        they are this side's measurement channels, with the rig's units.
    host, port, transport
        The target's address and ``"tcp"`` or ``"udp"``.
    deadline
        How long after ``newTarget = 1`` the target may take to reach it (s).
    max_lost
        Consecutive steps not reached in time that trip the test.
    dt
        The test's sample time, the FE step (s).
    relative_control, relative_daq
        Channels whose offsets are measured at set-up (module docstring).
    """

    """Compiled pieces of the generated loop: the state of the target is not here."""

    def __init__(
        self,
        rig: Any,
        output: list[str],
        host: str,
        port: int,
        transport: str,
        deadline: float,
        max_lost: int,
        dt: float,
        relative_control: tuple[str, ...] = (),
        relative_daq: tuple[str, ...] = (),
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
            raise ConfigError("lab.port", port, "a port from 1 to 65535")
        if transport not in TRANSPORTS:
            raise ConfigError("lab.transport", transport, "'tcp' or 'udp'")
        if not deadline > 0:
            raise ConfigError("lab.deadline", deadline, "a positive time such as '50 ms'")
        if max_lost < 1:
            raise ConfigError("lab.max_lost", max_lost, "a count of 1 or more")
        known = {c.name: c for c in rig.truth_channels}
        if not output:
            raise ConfigError("lab.output", output, f"names of the rig's channels: {list(known)}")
        for name in output:
            if name not in known:
                raise ConfigError("lab.output", name, f"one of the rig's channels {list(known)}")
        self.rig = rig
        self.plant = rig.plant
        self.command_channels: tuple[Channel, ...] = rig.command_channels
        self.measurement_channels: tuple[Channel, ...] = tuple(known[n] for n in output)
        self.truth_channels = self.measurement_channels
        self.sensed: tuple[Channel, ...] = ()
        n_ctrl, n_daq = len(self.command_channels), len(output)
        if max(1 + n_ctrl, 2 + n_daq) > DATA_SIZE:
            raise ConfigError("lab.output", len(output), f"at most {DATA_SIZE - 2} channels")
        commanded = [c.name.removesuffix("_command") for c in self.command_channels]
        for name in relative_control:
            if name not in commanded or name not in output:
                raise ConfigError(
                    "lab.relative_control", name, f"a commanded output channel of {commanded}"
                )
        for name in relative_daq:
            if name not in output:
                raise ConfigError("lab.relative_daq", name, f"one of the outputs {output}")
        self.control_from = np.array(
            [output.index(n) if n in relative_control else -1 for n in commanded]
        )
        self.daq_relative = np.array([n in relative_daq for n in output])
        self.address = (host, port)
        self.peer = (resolve(host, "lab.host"), port)
        self.transport = transport
        self.deadline = deadline
        self.max_lost = max_lost
        self.dt = dt
        self.refused: str | None = None  # the protocol has no refusal
        self.sock: socket.socket | None = None
        self.send_buf = np.zeros(DATA_SIZE, dtype="<f8")
        self.recv_buf = bytearray(MESSAGE)
        self.recv_view = np.frombuffer(self.recv_buf, dtype="<f8")
        self.ctrl_offset = np.zeros(n_ctrl)
        self.daq_offset = np.zeros(n_daq)
        self.sent_flags: list[float] = []
        self.read_flags: list[tuple[float, float]] = []
        self.record_wire = False
        self.round_trip = np.zeros(0)
        self.lost = np.zeros(0)
        self.dropped = 0

    @property
    def title(self) -> str:
        """What the lab is, in a few words."""
        return (
            f"{self.rig.title} behind an OpenFresco target at "
            f"{self.address[0]}:{self.address[1]} ({self.transport.upper()})"
        )

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """The rig's trip limits; each must bound a command or an output channel."""
        limits = super().limits(given)
        names = {c.name for c in (*self.command_channels, *self.measurement_channels)}
        for lim in limits:
            if lim.channel not in names:
                raise ConfigError(
                    f"limits.{lim.name}",
                    lim.channel,
                    f"a limit on a command or output channel; add {lim.channel!r} to lab.output",
                )
        return limits

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """A ``frames_lost`` event when steps did not reach their target in time."""
        lost = int(self.lost[:n_ticks].sum())
        if not lost:
            return []
        first = int(np.flatnonzero(self.lost)[0])
        return [
            Event(
                first * self.dt,
                "frames_lost",
                f"{lost} of {n_ticks} steps did not reach their target at {self.title} within "
                f"{self.deadline * 1e3:g} ms; the last measurement was held",
            )
        ]

    # the wire ----------------------------------------------------------------------------
    def _send(self, flag: float) -> None:
        assert self.sock is not None
        self.send_buf[0] = flag
        if self.record_wire:
            self.sent_flags.append(flag)
        self.sock.sendall(self.send_buf.tobytes())

    def _read(self, until: int) -> bool:
        """The next vector from the target into :attr:`recv_view`; ``False`` at ``until``
        (ns). A UDP datagram of another size is dropped and counted."""
        assert self.sock is not None
        view = memoryview(self.recv_buf)
        got = 0
        while got < MESSAGE:
            left = until - time.perf_counter_ns()
            if left <= 0:
                return False
            if not select.select([self.sock], [], [], left * 1e-9)[0]:
                return False
            if self.transport == "udp":
                data = self.sock.recv(MESSAGE + 1)
                if len(data) != MESSAGE:
                    self.dropped += 1
                    continue
                view[:] = data
                got = MESSAGE
            else:
                n = self.sock.recv_into(view[got:], MESSAGE - got)
                if n == 0:
                    raise HybridlabError(f"{self.title}: the target closed the connection")
                got += n
        if self.record_wire:
            self.read_flags.append((float(self.recv_view[0]), float(self.recv_view[1])))
        return True

    def _wait(self, slot: int, value: float, until: int) -> bool:
        """Read until ``slot`` (0 ``switchPC``, 1 ``atTarget``) is ``value``."""
        while self._read(until):
            if self.recv_view[slot] == value:
                return True
        return False

    def control(self, until: int) -> bool:
        """``ECSpeedgoat::control()``: the handshake on ``newTarget`` and ``switchPC``."""
        self._send(NEW_TARGET)
        self._send(NEW_TARGET)
        if not self._wait(0, 1.0, until):
            return False
        self._send(0.0)
        self._send(0.0)
        return self._wait(0, 0.0, until)

    def acquire(self, until: int) -> bool:
        """``ECSpeedgoat::acquire()``: read until ``atTarget = 1``."""
        return self._wait(1, 1.0, until)

    # the session -------------------------------------------------------------------------
    def open(self, n_ticks: int, measured: np.ndarray, truth: np.ndarray) -> None:
        """Connect, measure the offsets and start the predictor–corrector (module
        docstring); the first reading into ``measured`` and ``truth``."""
        where = f"the OpenFresco target at {self.address[0]}:{self.address[1]}"
        kind = socket.SOCK_STREAM if self.transport == "tcp" else socket.SOCK_DGRAM
        self.sock = socket.socket(socket.AF_INET, kind)
        self.round_trip = np.full(n_ticks, np.nan)
        self.lost = np.zeros(n_ticks)
        self.dropped = 0
        self.sent_flags, self.read_flags = [], []
        self.ramp = SentRamp(np.array([c.rest for c in self.command_channels]))
        until = time.perf_counter_ns() + round(CONNECT_TIMEOUT * 1e9)
        try:
            self.sock.settimeout(CONNECT_TIMEOUT)
            self.sock.connect(self.peer)
            if self.transport == "tcp":
                self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            else:
                self.sock.send(HELLO)
                if self.sock.recv(16) != HELLO_BACK:
                    raise OSError("no one-byte answer to the connection datagram")
            self.sock.setblocking(False)
            if not self.acquire(until):
                raise OSError(f"no reading with atTarget = 1 within {CONNECT_TIMEOUT:g} s")
        except OSError as err:
            self.close(ended=False)
            raise HybridlabError(f"{where}: {err} (is the target running there?)") from None
        n_ctrl = len(self.command_channels)
        daq = self.recv_view[2 : 2 + len(self.measurement_channels)]
        self.ctrl_offset = np.where(self.control_from >= 0, daq[self.control_from], 0.0)
        self.daq_offset = np.where(self.daq_relative, -daq, 0.0)
        self.send_buf[1 : 1 + n_ctrl] = self.ctrl_offset
        self._send(0.0)
        self._send(0.0)
        if not self.control(until):
            self.close()
            raise HybridlabError(f"{where}: the target did not answer the start's handshake")
        measured[:] = daq + self.daq_offset
        truth[:] = measured

    def exchange(
        self,
        k: int,
        command: np.ndarray,
        measured: np.ndarray,
        truth: np.ndarray,
        ramp: float = 1.0,
    ) -> bool:
        """Send the target of tick ``k`` and read the measurement at it (``True``), or
        hold the last one when the target is not reached within the deadline.

        With ``ramp < 1`` (the safe stop) the target sent is ``rest + ramp (held − rest)``
        of the last one sent before the stop (:class:`~hybridlab.engine.safe_stop.SentRamp`),
        the executor's own ramp: the target's predictor–corrector has no ramp of its own.
        """
        command = self.ramp.command(command, ramp)
        self.ramp.sent[:] = command
        n_ctrl = self.ctrl_offset.size
        self.send_buf[1 : 1 + n_ctrl] = command + self.ctrl_offset
        sent = time.perf_counter_ns()
        until = sent + round(self.deadline * 1e9)
        if not (self.control(until) and self.acquire(until)):
            self.lost[k] = 1.0
            return False
        n = measured.size
        measured[:] = self.recv_view[2 : 2 + n] + self.daq_offset
        truth[:] = measured
        self.round_trip[k] = (time.perf_counter_ns() - sent) * 1e-9
        return True

    def close(self, ended: bool = True) -> None:
        """End the test: ``newTarget = −1``, twice (as ``~ECSpeedgoat`` does)."""
        if self.sock is not None:
            if ended:
                try:
                    self._send(END)
                    self._send(END)
                except OSError:  # the target has gone
                    pass
            self.sock.close()
            self.sock = None

    def link(self) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """The counts of the last session (``frames_lost``: steps not reached in time,
        ``frames_dropped``: datagrams of another size) and the per-tick series
        (``round_trip``: from ``newTarget = 1`` to ``atTarget = 1``, s; ``lost``)."""
        counts = {"frames_lost": float(self.lost.sum()), "frames_dropped": float(self.dropped)}
        return counts, {"round_trip": self.round_trip, "lost": self.lost}


class TargetEmulator:
    """An OpenFresco predictor–corrector target around a virtual lab (module docstring).

    Parameters
    ----------
    lab
        The lab; its command channels are the control signals.
    dt
        The lab's sample time, the target's (s).
    daq
        The lab's channels sent as the daq signals, in order (default all of them): the
        FE side's output control points must name the same ones.
    substeps, order
        ``N`` and ``p`` of the predictor–corrector.
    transport, bind, port
        ``"tcp"`` or ``"udp"``; the address served (loopback only: the protocol has no
        authentication; port 0: any free port, see :attr:`port`).
    watchdog, ramp_time
        Seconds of silence that end a session; of the lab's ramp to rest after it.

    Attributes
    ----------
    counters
        ``sessions``; ``frames_in`` and ``frames_out``; ``targets`` taken; ``ends``
        (``newTarget = −1`` received); ``held`` samples the predictor held; ``silent``
        sessions ended by the watchdog; ``stopped`` sessions ended by :meth:`stop` (the lab
        ramped to rest); ``dropped`` datagrams of another size.
    flags_in
        The ``newTarget`` flag of every vector received in the last session.
    """

    def __init__(
        self,
        lab: VirtualLab,
        dt: float,
        daq: tuple[str, ...] = (),
        substeps: int = 10,
        order: int = 2,
        transport: str = "tcp",
        bind: str = "127.0.0.1",
        port: int = 0,
        watchdog: float = 5.0,
        ramp_time: float = 0.2,
    ) -> None:
        check_port("--port", port, any_free=True)
        check_bind(bind, None)
        if transport not in TRANSPORTS:
            raise ConfigError("--transport", transport, "'tcp' or 'udp'")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 2:
            raise ConfigError("--substeps", substeps, "a whole number of samples, 2 or more")
        if order not in (1, 2, 3):
            raise ConfigError("--order", order, "1, 2 or 3")
        if not watchdog > 0:
            raise ConfigError("--watchdog", watchdog, "a positive time such as '5 s'")
        self.lab, self.dt = lab, dt
        self.substeps, self.order = substeps, order
        self.transport = transport
        self.watchdog = watchdog
        self.ramp_ticks = ramp_ticks(ramp_time, dt)
        self.n_ctrl = len(lab.command_channels)
        names = [c.name for c in lab.measurement_channels]
        for name in daq:
            if name not in names:
                raise ConfigError("--daq", name, f"one of the lab's channels {names}")
        self.daq = np.array([names.index(n) for n in daq] if daq else range(len(names)))
        self.n_daq = self.daq.size
        if max(1 + self.n_ctrl, 2 + self.n_daq) > DATA_SIZE:
            raise ConfigError("lab", self.n_daq, f"at most {DATA_SIZE - 2} channels")
        self.p, size = lab.compiled(1)
        self.s = np.zeros(size)
        self.measured = np.zeros(len(lab.truth_channels))
        self.truth = np.zeros_like(self.measured)
        self.counters: Counter[str] = Counter()
        self.flags_in: list[float] = []
        kind = socket.SOCK_STREAM if transport == "tcp" else socket.SOCK_DGRAM
        self.sock = socket.socket(socket.AF_INET, kind)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((bind, port))
        except OSError as err:
            self.sock.close()
            raise HybridlabError(f"--port {port}: cannot serve {bind}:{port} ({err})") from None
        if transport == "tcp":
            self.sock.listen(1)
        self.port: int = self.sock.getsockname()[1]
        self.stopped = threading.Event()
        lab_reset(self.p[0], self.s, self.measured, self.truth)  # compile before a session
        lab_exchange(0, self.p[0], self.s.copy(), np.zeros(self.n_ctrl), *self._scratch())

    def _scratch(self) -> tuple[np.ndarray, np.ndarray]:
        return self.measured.copy(), self.truth.copy()

    def serve(self, once: bool = False) -> None:
        """Serve sessions until :meth:`stop` (``once``: after the first one)."""
        while not self.stopped.is_set():
            link, peer = self._accept()
            if link is None:
                continue
            try:
                self.session(link, peer)
            finally:
                if self.transport == "tcp":
                    link.close()
            if once:
                break

    def _accept(self) -> tuple[socket.socket | None, Any]:
        """A client: a TCP connection, or the UDP client's one-byte datagram answered."""
        if not select.select([self.sock], [], [], 0.1)[0]:
            return None, None
        if self.transport == "tcp":
            conn, peer = self.sock.accept()
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.setblocking(False)
            return conn, peer
        data, peer = self.sock.recvfrom(MESSAGE + 1)
        if data != HELLO:
            self.counters["dropped"] += 1
            return None, None
        self.sock.sendto(HELLO_BACK, peer)
        return self.sock, peer

    def stop(self) -> None:
        """End :meth:`serve` and close the socket."""
        self.stopped.set()
        self.sock.close()

    def session(self, link: socket.socket, peer: Any) -> None:
        """One client, sample by sample on the wall clock, until it ends (module docstring)."""
        self.counters["sessions"] += 1
        self.flags_in = []
        lab_reset(self.p[0], self.s, self.measured, self.truth)
        rest = np.array([c.rest for c in self.lab.command_channels])
        pc = PredictorCorrector(self.substeps, self.order, rest)
        out = np.zeros(DATA_SIZE, dtype="<f8")
        out[1] = 1.0  # at rest, "at target" until the first one
        buffer = bytearray()
        flag, switch = 0.0, 0.0
        started = False
        dt_ns = round(self.dt * 1e9)
        heard = time.perf_counter_ns()
        k = 0
        start = time.perf_counter_ns()
        while True:
            stopping = self.stopped.is_set()  # still reads what has arrived: a −1 ends it
            messages, closed = self._receive(link, buffer, peer)
            now = time.perf_counter_ns()
            if messages:
                heard = now
            for message in messages:
                self.counters["frames_in"] += 1
                new = float(message[0])
                self.flags_in.append(new)
                if new == END:
                    self.counters["ends"] += 1
                    self._rest(k)
                    return
                if new == NEW_TARGET and flag != NEW_TARGET:
                    pc.take(message[1 : 1 + self.n_ctrl])
                    started = True
                    switch, out[1] = 1.0, 0.0
                    self.counters["targets"] += 1
                elif new != NEW_TARGET and flag == NEW_TARGET:
                    switch = 0.0
                flag = new
            if closed or stopping or now - heard > self.watchdog * 1e9:
                why = "closed" if closed else "stopped" if stopping else "silent"
                self.counters[why] += 1
                self._rest(k)
                return
            reached = not started
            if started:
                reached = pc.step()
                if not (reached or pc.correcting) and pc.i == self.substeps - 1:
                    self.counters["held"] += 1
            lab_exchange(k, self.p[0], self.s, pc.command, self.measured, self.truth)
            out[0] = switch
            if reached:  # the reading at the target, held while atTarget = 1
                out[1] = 1.0
            if reached or out[1] == 0.0:
                out[2 : 2 + self.n_daq] = self.measured[self.daq]
            try:
                if self.transport == "tcp":
                    link.sendall(out.tobytes())
                else:
                    link.sendto(out.tobytes(), peer)
            except OSError:
                self.counters["closed"] += 1
                self._rest(k)
                return
            self.counters["frames_out"] += 1
            k += 1
            wait = start + k * dt_ns - time.perf_counter_ns()
            if wait > 0:
                time.sleep(wait * 1e-9)

    def _receive(
        self, link: socket.socket, buffer: bytearray, peer: Any
    ) -> tuple[list[np.ndarray], bool]:
        """The whole vectors waiting (without blocking) and whether the client has gone; a
        datagram of another size, or from another address than the client's, is dropped."""
        messages: list[np.ndarray] = []
        while select.select([link], [], [], 0.0)[0]:
            try:
                data, source = link.recvfrom(1 << 16)
            except OSError:
                return messages, True
            if self.transport == "udp":
                if len(data) == MESSAGE and source == peer:
                    messages.append(np.frombuffer(data, dtype="<f8"))
                else:
                    self.counters["dropped"] += 1
                continue
            if not data:
                return messages, True
            buffer += data
            while len(buffer) >= MESSAGE:
                messages.append(np.frombuffer(bytes(buffer[:MESSAGE]), dtype="<f8"))
                del buffer[:MESSAGE]
        return messages, False

    def _rest(self, k: int) -> None:
        """Ramp the lab's commands from what it applied last to rest over the ramp time,
        ``r_i = 1 − i/R`` (:func:`~hybridlab.engine.safe_stop.rest_of_ramp`; the target
        learns no ramp from the FE side, whose own ramp arrives as targets)."""
        hold = np.zeros(self.n_ctrl)
        for j, ramp in enumerate(rest_of_ramp(1.0, self.ramp_ticks), start=1):
            lab_exchange(k + j, self.p[0], self.s, hold, self.measured, self.truth, ramp)
            time.sleep(self.dt)
        print(
            f"hybridlab lab: the session ended; the lab rested after {k} samples", file=sys.stderr
        )
