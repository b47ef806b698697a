"""A controller speaking raw UDP frames: ``[lab] type = "udp_frames"``.

The physical side is the lab's own real-time controller; its frames are the plain byte
layout of :mod:`hybridlab.net.layout`, one command frame and one measurement frame per
tick. As with ``[lab] type = "remote"`` (:mod:`hybridlab.net.remote`) the method sees the
channels and limits of ``rig``, the description of the transfer system, and the loop of
:func:`~hybridlab.engine.realtime.run_realtime` exchanges the frames between its compiled
pieces: tick ``k`` sends the command with sequence ``k + 1`` and takes the measurement
frame that echoes it, arriving within ``deadline`` of the send (DESIGN "Time and the
clock": it is the sample of ``t_{k+1}``). The measured values fill both the measurement and
the truth (a real lab's truth is what it measures) unless the frame carries a channel's
true value (``truth = true``, an emulator of a virtual lab).

A tick without its measurement is *lost*: the last one is held and counted. The answer may
come later (*late*, told by its older sequence number), never, with the wrong size
(*wrong_size*: refused, counted) or with a frozen heartbeat (*stale*). ``on_lost = "hold"``
goes on until the ``watchdog`` (a time) has passed without a measurement;
``on_lost = "trip"`` stops after ``max_lost`` consecutive losses already. A command outside
its range in the layout is held at the bound and counted (*clipped*; the test's
``[limits]`` trip before that, where set). Either stop, a status word other than 0 from the
controller, and a first frame whose size differs from the layout's, stop the test with the
safe stop: the commands are ramped to rest on the wire (the status word says
:data:`~hybridlab.net.layout.STOPPING`), then the run ends with ``link_fault`` (exit 3).

Before the clock starts, :meth:`UdpFramesLab.open` sends the frame of sequence 0 (the rest
commands, status :data:`~hybridlab.net.layout.AT_REST`) and takes the answer as the reading
at rest. On the virtual clock (:func:`~hybridlab.engine.realtime.run_realtime` with
``paced=False``, ``hybridlab run --emulate``) each answer is awaited up to the watchdog
(:data:`OPEN_TIMEOUT` at least) instead of the deadline: a dry run against an emulator
then loses no frame.

A tick's exchange is one compiled call (:func:`~hybridlab.net.frame_kernels.exchange_frame`):
the command frame is packed, sent and its answer polled for, checked and read into the
measurement without the interpreter, in preallocated buffers.
"""

from __future__ import annotations

import math
import socket
from typing import Any

import numpy as np

from hybridlab.contracts import Channel, Event
from hybridlab.engine.safe_stop import SentRamp
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net.frame_kernels import (
    ANSWERED,
    COUNTER_NAMES,
    FAULT,
    REFUSED_SIZE,
    SEQ_OUT,
    SEQ_SENT,
    SIZE_SEEN,
    SOCKADDR_SIZE,
    STATUS_SEEN,
    exchange_frame,
    field_table,
    sockaddr,
)
from hybridlab.net.layout import (
    AT_REST,
    RUNNING,
    STOPPING,
    ControllerLayout,
    FrameCodec,
    sequence_modulus,
)
from hybridlab.net.remote import LinkedSide, resolve

OPEN_TIMEOUT = 2.0
"""Seconds the first frame's answer is awaited (per attempt, three attempts)."""
POLICIES = ("hold", "trip")
RECEIVE_SIZE = 65536
"""Bytes of the receive buffer: any datagram is seen whole, and its size told."""


class UdpFramesLab(LinkedSide):
    """A physical side behind a controller's raw UDP frames (module docstring).

    Parameters
    ----------
    rig
        The description of the controlled rig (its channels, parameters, limits).
    layout
        The frames (:func:`hybridlab.net.layout.read_layout`).
    host, port
        The controller's address.
    local_port
        The port this side receives on (0: any; the controller answers to the sender).
    dt
        The test's sample time (s).
    deadline
        How long after sending a command its measurement may arrive (s).
    on_lost
        ``"hold"`` or ``"trip"`` (module docstring).
    max_lost
        With ``"trip"``: consecutive lost frames that stop the test.
    watchdog
        Time without a measurement that stops the test, either policy (s).
    """

    ramps_on_loss = True
    """A stop of the link is the safe stop: a controller has no ramp of its own."""

    def __init__(
        self,
        rig: Any,
        layout: ControllerLayout,
        host: str,
        port: int,
        local_port: int,
        dt: float,
        deadline: float,
        on_lost: str,
        max_lost: int,
        watchdog: float,
    ) -> None:
        for key, value in (("lab.port", port), ("lab.local_port", local_port)):
            low = 1 if key == "lab.port" else 0
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value < 65536:
                raise ConfigError(key, value, f"a UDP port from {low} to 65535")
        if not deadline > 0:
            raise ConfigError("lab.deadline", deadline, "a positive time such as '0.8 ms'")
        if on_lost not in POLICIES:
            raise ConfigError("lab.on_lost", on_lost, "'hold' or 'trip'")
        if max_lost < 1:
            raise ConfigError("lab.max_lost", max_lost, "a count of 1 or more")
        if not watchdog >= dt:
            raise ConfigError("lab.watchdog", watchdog, f"a time of one tick ({dt:g} s) or more")
        self.rig = rig
        self.plant = rig.plant
        self.layout = layout
        self.address = (host, port)
        self.peer = (resolve(host, "lab.host"), port)
        self.local_port = local_port
        self.dt = dt
        self.deadline = deadline
        self.on_lost = on_lost
        self.watchdog = watchdog
        watchdog_ticks = max(1, math.floor(watchdog / dt + 1e-9))
        self.max_lost = min(max_lost, watchdog_ticks) if on_lost == "trip" else watchdog_ticks
        self.command_channels: tuple[Channel, ...] = rig.command_channels
        self.truth_channels: tuple[Channel, ...] = rig.truth_channels
        self.measurement_channels: tuple[Channel, ...] = rig.measurement_channels
        self.sensed: tuple[Channel, ...] = rig.sensed
        self.tx = FrameCodec(layout.command)
        self.rx = FrameCodec(layout.measurement)
        self.receive_buffer = np.zeros(RECEIVE_SIZE, np.uint8)
        cmd_names = [c.name for c in self.command_channels]
        ch_names = [c.name for c in self.truth_channels]
        self.tx_table, self.tx_coef = field_table(layout.command, cmd_names)
        self.rx_table, self.rx_coef = field_table(layout.measurement, ch_names)
        roles = [layout.role(frame, role) for frame in ("command", "measurement")
                 for role in ("sequence", "status", "heartbeat")]  # fmt: skip
        modulus = sequence_modulus(layout.command[roles[SEQ_OUT]])
        self.roles = np.array([*roles, modulus, self.rx.size], np.int64)
        self.raw = np.zeros(max(len(layout.command), len(layout.measurement)))
        self.word = np.zeros(8, np.uint8)
        self.sender = np.zeros(SOCKADDR_SIZE, np.uint8)
        self.peer_address = sockaddr(*self.peer)
        self.times = np.zeros(5, np.int64)
        self.sock: socket.socket | None = None
        self.fd = -1
        self.wait_ns = round(deadline * 1e9)
        self._reset_counters(0)

    def pace(self, paced: bool) -> None:
        """Wait for each answer up to the deadline (``True``: paced by the wall clock) or
        up to the watchdog (``False``: the virtual clock, module docstring)."""
        wait = self.deadline if paced else max(self.watchdog, OPEN_TIMEOUT)
        self.wait_ns = round(wait * 1e9)

    def _reset_counters(self, n_ticks: int) -> None:
        self.round_trip = np.full(n_ticks, np.nan)
        self.lost = np.zeros(n_ticks)
        self.counts = np.zeros(len(COUNTER_NAMES), np.int64)
        self.beat = np.zeros(2)
        self.refused: str | None = None
        self.refused_at = 0

    @property
    def counters(self) -> dict[str, int]:
        """The raw counters of the link (:data:`~hybridlab.net.frame_kernels.COUNTER_NAMES`)."""
        return {name: int(n) for name, n in zip(COUNTER_NAMES, self.counts, strict=True)}

    @property
    def title(self) -> str:
        """What the lab is, in a few words."""
        return f"{self.rig.title} behind controller {self.layout.name!r} at " + (
            f"{self.address[0]}:{self.address[1]}"
        )

    def record(self) -> dict[str, object]:
        """What the result keeps of the link: the layout as declared and the address."""
        return {
            "controller_layout": self.layout.source,
            "controller_address": f"{self.address[0]}:{self.address[1]}",
            "controller_frame_bytes": [self.tx.size, self.rx.size],
        }

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """``frame_refused`` naming what stopped the link, ``frames_lost`` when frames were
        lost, ``commands_clipped`` when a command was held at its range."""
        out = []
        if self.refused is not None:
            out.append(Event(self.refused_at * self.dt, "frame_refused", self.refused))
        lost = int(self.lost[:n_ticks].sum())
        if lost:
            first = int(np.flatnonzero(self.lost)[0])
            c = self.counters
            out.append(
                Event(
                    first * self.dt,
                    "frames_lost",
                    f"{lost} of {n_ticks} measurement frames from {self.title} were lost "
                    f"({c['frames_late']} came late, {c['frames_wrong_size']} had the wrong "
                    f"size, {c['frames_stale']} a frozen heartbeat); the last measurement "
                    "was held",
                )
            )
        if self.counters["commands_clipped"]:
            out.append(
                Event(
                    0.0,
                    "commands_clipped",
                    f"{self.counters['commands_clipped']} commands were held at the range "
                    "of the layout",
                )
            )
        return out

    def open(self, n_ticks: int, measured: np.ndarray, truth: np.ndarray) -> None:
        """Bind, send the frame of sequence 0 (the rest commands) and take its answer as
        the reading at rest; a first answer of the wrong size is refused (the test then
        stops at its first tick, module docstring)."""
        self._reset_counters(n_ticks)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        try:
            self.sock.bind(("0.0.0.0" if self.peer[0] != "127.0.0.1" else "127.0.0.1",
                            self.local_port))  # fmt: skip
        except OSError as err:
            self.close()
            raise HybridlabError(
                f"lab.local_port {self.local_port}: cannot bind ({err})"
            ) from None
        self.sock.setblocking(False)  # a full send buffer loses the frame, never blocks
        self.fd = self.sock.fileno()
        self.rest = np.array([c.rest for c in self.command_channels])
        self.ramp = SentRamp(self.rest)
        self._link = (
            self.rest, self.ramp.sent, self.tx.buffer, self.tx_table, self.tx_coef,
            self.receive_buffer, self.rx_table, self.rx_coef, self.raw, self.roles,
            self.peer_address, self.sender, self.beat, self.word, self.counts, self.times,
            self.round_trip, self.lost,
        )  # fmt: skip
        for _ in range(3):
            if self._exchange(-1, AT_REST, round(OPEN_TIMEOUT * 1e9), self.rest, measured, truth):
                return
            if self.refused is not None:
                return
        where = f"{self.address[0]}:{self.address[1]}"
        self.close()
        raise HybridlabError(
            f"the controller at {where} did not answer the first frame within "
            f"{OPEN_TIMEOUT:g} s (three tries): is its model running, sending to this "
            f"machine's port {self.local_port or '(the sender’s)'}?"
        )

    def exchange(
        self,
        k: int,
        command: np.ndarray,
        measured: np.ndarray,
        truth: np.ndarray,
        ramp: float = 1.0,
    ) -> bool:
        """Send the command of tick ``k``; its measurement into ``measured`` and ``truth``
        when it comes within the deadline (``True``), else hold them.

        With ``ramp < 1`` (the safe stop) the command sent is ``rest + ramp (held − rest)``
        of the commands sent last before the stop (:class:`~hybridlab.engine.safe_stop.SentRamp`):
        the executor's own ramp, from what the layout let through.
        """
        command = self.ramp.command(command, ramp)
        if self.refused is not None:  # refused at the first frame: only the ramp is sent
            return self._exchange(k, STOPPING, 0, command, measured, truth)
        status = RUNNING if ramp >= 1.0 else STOPPING
        return self._exchange(k, status, self.wait_ns, command, measured, truth)

    def _exchange(
        self, k: int, status: int, wait_ns: int, command: np.ndarray, measured: np.ndarray,
        truth: np.ndarray,
    ) -> bool:  # fmt: skip
        """Send the command frame of tick ``k`` (−1: the first frame) and await its
        measurement for ``wait_ns`` with one compiled call
        (:func:`~hybridlab.net.frame_kernels.exchange_frame`); whether it came."""
        got = exchange_frame(self.fd, k, status, wait_ns, command, measured, truth, *self._link)
        return got == ANSWERED or self._refuse(got, k)

    def _refuse(self, got: int, k: int) -> bool:
        """``False``, after setting :attr:`refused` when the exchange's result ``got`` was
        a first answer of the wrong size or a fault reported by the controller."""
        where = f"{self.address[0]}:{self.address[1]}"
        if got == REFUSED_SIZE:
            self.refused = (
                f"the controller at {where} sent a {self.times[SIZE_SEEN]}-byte measurement "
                f"frame where layout {self.layout.name!r} has {self.rx.size} bytes: its "
                "Byte Pack and the layout disagree"
            )
        elif got == FAULT:
            self.refused = (
                f"the controller at {where} reported status {self.times[STATUS_SEEN]} (its "
                f"fault or interlock) for frame {self.times[SEQ_SENT]}"
            )
            self.refused_at = max(k, 0)
        return False

    def close(self) -> None:
        """Close the socket (the controller's own watchdog sees the frames stop)."""
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def link(self) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """The raw counters of the last run and its per-tick series (``round_trip``, s,
        NaN when lost; ``lost``, 0 or 1)."""
        counts = {k: float(v) for k, v in self.counters.items()}
        counts["frames_lost"] = float(self.lost.sum())
        counts["frames_dropped"] = float(
            self.counters["frames_wrong_size"] + self.counters["frames_stale"]
            + self.counters["frames_foreign"]
        )  # fmt: skip
        return counts, {"round_trip": self.round_trip, "lost": self.lost}
