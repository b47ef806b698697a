"""``hybridlab site serve``: a physical side as an experimental element of OpenSees.

OpenSees' ``genericClient`` element (OpenSees ``SRC/element/generic/GenericClient.cpp``)
sends its trial response to an experimental site over TCP and reads back the measured
resisting force, as OpenFresco's sites do. The protocol, as the element speaks it:

1. after connecting, the element sends 11 ``int32``: the sizes of its control vectors
   (displacement, velocity, acceleration, force, time), the sizes of the data it wants
   back (the same five) and ``dataSize``, the length of every later message;
2. then every message either way is ``dataSize`` ``float64``; a message to the site has
   the action code first (OpenFresco ``SRC/FrescoGlobals.h``): 1 open, 2 setup,
   3 setTrialResponse (then the trial displacement, velocity, acceleration and time),
   4 execute, 5 commitState, 6 getDaqResponse, 7–11 getDisp/Vel/Accel/Force/Time,
   12–15 getInitialStiff/TangentStiff/Damp/Mass, 98 shutdown, 99 DIE (the element is
   gone). Actions 6–15 are answered with one message (values first, zeros after; a
   matrix column by column); the others are not answered.

Both sides send their numbers in the host's byte order; this server reads and writes
little-endian ones (every x86 and ARM machine OpenSees runs on).

The setup is OpenFresco's ``OneActuator``: the element's ``n`` basic DOFs (1: the DOF of
one node; 2: the same DOF of its two end nodes) drive one actuator along the element's
axis, ``d = aᵀ u`` with ``a = [1]`` or ``[−1, 1]``, and the measured force comes back as
``q = a f``; the stiffness is ``k_t a aᵀ``. Each trial is applied to the lab from the state
of the last committed step (a virtual lab can be put back; Newton's iterations within a
step see the same specimen), and ``commitState`` keeps it. ``k_t`` is the central
difference of the measured force over ±``h`` of the command around the trial (the
initial one around the lab at rest), ``h = 1e-6 · max(|d|, 1 mm)``.

A SITE.toml whose ``[lab]`` is ``type = "remote"`` serves a lab of ``hybridlab lab serve``
instead (:class:`RemoteSite`): every trial is then one command frame — a remote side
cannot be put back — and the tangent is ``[setup] stiffness``.

Unknown actions, impossible sizes, a short read, a trial that is not a number or whose
actuator displacement ``d = aᵀu`` is not finite or outside the lab's command range
(:func:`~hybridlab.net.lab_server.command_ranges`), an element silent past its timeout, or
one that stops reading its answers end the connection, never the server. One element is
served at a time, in its own thread: another one that connects meanwhile is told so in
one line of text and disconnected, and the server stops within a second of SIGTERM.

Once an element's size header is read, its messages are read, acted on and answered by one
compiled loop (:mod:`hybridlab.net.site_messages`), which comes back here only for a
timeout, a remote lab's trial, an answer the socket did not take whole and the end.
"""

from __future__ import annotations

import os
import socket
import struct
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.contracts import channel_index
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net import site_messages
from hybridlab.net.lab_server import build_side, check_bind, check_port, command_ranges
from hybridlab.net.remote import RemoteLab
from hybridlab.net.site_messages import STEP, TIME, D, StopFlag, Wire
from hybridlab.plants.virtual_lab import VirtualLab, lab_reset
from hybridlab.registry import Context, Field

SIZES = struct.Struct("<11i")
MAX_DATA_SIZE = 1 << 16
"""The largest ``dataSize`` accepted (float64 per message)."""

SETUP_FIELDS = {
    "type": Field("str", "one_actuator", choices=("one_actuator",)),
    "displacement": Field("str", "actuator_displacement"),
    "velocity": Field("str", "actuator_velocity"),
    "force": Field("str", "specimen_force"),
    "stiffness": Field("stiffness", None),
}
"""``[setup]``: the lab channels read back as the element's displacement, velocity and
force (the lab measures no acceleration: it is read back as zero); the tangent stiffness
of a remote lab (N/m; a virtual lab's is computed)."""
MAX_TRIALS = 1 << 20
"""Trials one element may send to a remote lab (the link's per-frame record is this long)."""
HEADER_TIMEOUT = 5.0
"""Seconds an element may take to send its size header after connecting."""
SEND_TIMEOUT = 5.0
"""Seconds an answer may wait for the element to read it."""
TICK = 0.1
"""Seconds between two looks at the stop flag while waiting on a connection."""
BACKLOG = 8
"""Connections the listening socket queues."""
BUSY_GRACE = 0.5
"""Seconds a new connection waits for the element being served to finish."""
BUSY_LINE = b"hybridlab site: busy serving another element; try again when it has gone\n"


class SiteError(Exception):
    """A message that ends the connection (``reason`` is counted)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class Site:
    """One virtual lab behind OpenFresco's ``OneActuator`` setup (module docstring).

    Its trials, commits and tangents are made by the compiled message loop
    (:func:`~hybridlab.net.site_messages.serve_messages`) on the arrays kept here.

    Parameters
    ----------
    lab
        The physical side; its first command channel drives the actuator.
    displacement, velocity, force
        Its channels read back as the actuator's displacement, velocity and force.
    stroke
        The range of the actuator's command ``|d| ≤ stroke`` (m); a trial beyond it ends
        the connection.
    """

    remote = False

    def __init__(
        self, lab: VirtualLab, displacement: str, velocity: str, force: str, stroke: float
    ) -> None:
        self.lab = lab
        self.stroke = stroke
        names = lab.measurement_channels
        self.i_disp = channel_index(names, displacement)
        self.i_vel = channel_index(names, velocity)
        self.i_force = channel_index(names, force)
        self.p, size = lab.compiled(1)
        n_ch = len(lab.truth_channels)
        self.measured, self.truth = np.zeros(n_ch), np.zeros(n_ch)
        self.sample = np.zeros(n_ch)
        self.state = np.array([0.0, 0.0, 0.0, stroke, np.nan])  # site_messages.D … STIFFNESS
        self.committed = np.zeros(size)
        self.at_rest = np.zeros(size)
        self.trial = np.zeros(size)
        self.scratch = np.zeros(size)
        self.command = np.zeros(len(lab.command_channels))
        self.reset()

    @property
    def step(self) -> int:
        """Steps committed in this session."""
        return int(self.state[STEP])

    @property
    def lab_arrays(self) -> tuple[np.ndarray, ...]:
        """The lab's parameters, its committed state, at rest, trial and scratch states and
        the command, for :func:`~hybridlab.net.site_messages.serve_messages`."""
        return self.p[0], self.committed, self.at_rest, self.trial, self.scratch, self.command

    def reset(self) -> None:
        """The lab at rest, nothing committed."""
        self.committed[:] = 0.0
        lab_reset(self.p[0], self.committed, self.measured, self.truth)
        self.at_rest[:] = self.committed
        self.trial[:] = self.committed
        self.state[[D, TIME, STEP]] = 0.0
        self.sample[:] = self.measured


class RemoteSite:
    """A lab served by ``hybridlab lab serve`` behind the same setup.

    A remote side cannot be put back: every trial is one command frame (the actuator goes
    to each trial, as in a laboratory), ``commitState`` only counts the step, and the
    tangent is ``[setup] stiffness``. A frame lost beyond the lab's deadline ends the
    connection, and so does a trial the lab refuses (``lab_refused``: beyond its range).
    """

    remote = True

    def __init__(
        self, lab: RemoteLab, displacement: str, velocity: str, force: str, stiffness: float
    ) -> None:
        self.lab = lab
        self.stroke = np.inf  # the served lab refuses a command beyond its own range
        names = lab.measurement_channels
        self.i_disp = channel_index(names, displacement)
        self.i_vel = channel_index(names, velocity)
        self.i_force = channel_index(names, force)
        self.stiffness = stiffness
        n_ch = len(lab.truth_channels)
        self.measured, self.truth = np.zeros(n_ch), np.zeros(n_ch)
        self.sample = np.zeros(n_ch)
        self.state = np.array([0.0, 0.0, 0.0, np.inf, stiffness])
        self.lab_arrays = (np.zeros(1),) * 6  # the loop leaves a remote lab's trials here
        self.frames = 0

    @property
    def step(self) -> int:
        """Steps committed in this session."""
        return int(self.state[STEP])

    def reset(self) -> None:
        """A new session: the served lab at rest."""
        self.lab.close()
        try:
            self.lab.open(MAX_TRIALS, self.measured, self.truth)
        except HybridlabError as err:
            print(f"hybridlab site: {err}", file=sys.stderr)
            raise SiteError("lab_unreachable") from None
        self.frames = 0
        self.state[[D, TIME, STEP]] = 0.0
        self.sample[:] = self.measured

    def set_trial(self) -> None:
        """Send the trial displacement ``state[D]`` (m); its measurement becomes the
        sample."""
        if self.frames >= MAX_TRIALS:
            raise SiteError("trial_limit")
        command = self.state[D : D + 1]
        answered = self.lab.exchange(self.frames, command, self.measured, self.truth)
        self.frames += 1
        if self.lab.refused is not None:
            print(f"hybridlab site: {self.lab.refused}", file=sys.stderr)
            raise SiteError("lab_refused")
        if not answered:
            raise SiteError("lab_lost")
        self.sample[:] = self.measured


def build_site(config: dict[str, Any], base_dir: Path) -> Site | RemoteSite:
    """The site of a parsed SITE.toml: ``[lab]``, ``[specimen]``, ``run.dt``, ``[setup]``."""
    lab, _ = build_side(config, base_dir)
    if len(lab.command_channels) != 1:
        raise ConfigError("lab.type", config.get("lab", {}).get("type"), "a one-actuator lab")
    v = Context(config, base_dir).values("setup", SETUP_FIELDS)
    remote = isinstance(lab, RemoteLab)
    if remote and v["stiffness"] is None:
        raise ConfigError("setup.stiffness", "(missing)", "the tangent stiffness of a remote lab")
    if not remote and v["stiffness"] is not None:
        raise ConfigError("setup.stiffness", v["stiffness"], "none: a virtual lab's is computed")
    channels = v["displacement"], v["velocity"], v["force"]
    try:
        if remote:
            return RemoteSite(lab, *channels, v["stiffness"])
        return Site(lab, *channels, float(command_ranges(config, base_dir, lab)[0]))
    except KeyError as err:
        raise ConfigError("setup", v, str(err.args[0])) from None


class SiteServer:
    """Serve a :class:`Site` to ``genericClient`` elements, one at a time (module docstring).

    Parameters
    ----------
    site
        The site.
    bind, port
        Address to serve (loopback only; port 0: any free port, see :attr:`port`).
    timeout
        Seconds an element may stay silent between two messages before it is disconnected.

    Attributes
    ----------
    counters
        ``connections``, ``messages`` and ``commits`` served; ``busy`` connections told
        another element is being served; the connections ended early, by reason:
        ``refused`` (a size header this setup cannot serve), ``unknown_action``,
        ``non_finite`` (a trial or its ``d = aᵀu`` that is not a number),
        ``out_of_range`` (``|d|`` beyond the stroke), ``non_finite_reply`` (an answer not
        sent), ``timeout`` (silent, or not reading its answers), ``truncated`` (the
        stream ended inside a message).
    """

    def __init__(
        self,
        site: Site | RemoteSite,
        bind: str = "127.0.0.1",
        port: int = 8090,
        timeout: float = 60.0,
    ) -> None:
        check_port("--port", port, any_free=True)
        check_bind(bind, None)
        if not timeout > 0:
            raise ConfigError("--timeout", timeout, "a positive time in seconds such as 60")
        self.site = site
        self.timeout = timeout
        self.counters: Counter[str] = Counter()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((bind, port))
        except OSError as err:
            self.sock.close()
            raise HybridlabError(f"--port {port}: cannot serve {bind}:{port} ({err})") from None
        self.sock.listen(BACKLOG)
        self.sock.settimeout(TICK)
        self.port: int = self.sock.getsockname()[1]
        self.stopped = StopFlag()
        # compile (or load) the message loop before an element comes: no socket, one call
        Wire(site, (1, 0, 0, 0, 0), (0, 0, 0, 0, 0), 1).serve(-1, StopFlag())
        self._free = threading.Event()
        self._free.set()
        self._worker: threading.Thread | None = None

    def serve(self, once: bool = False) -> None:
        """Serve connections until :meth:`stop` (``once``: after the first element)."""
        served = False
        while not self.stopped.is_set():
            if once and served and self._free.is_set():
                break
            try:
                conn, peer = self.sock.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            if not self._free.wait(BUSY_GRACE):  # the last element may be just leaving
                self.counters["busy"] += 1
                print(
                    f"hybridlab site: {peer[0]}:{peer[1]} told the site is busy", file=sys.stderr
                )
                with conn:
                    try:
                        conn.settimeout(TICK)
                        conn.sendall(BUSY_LINE)
                    except OSError:
                        pass
                continue
            self._free.clear()
            served = True
            self._worker = threading.Thread(target=self._serve_one, args=(conn,), daemon=True)
            self._worker.start()
        if self._worker is not None:
            self._worker.join(timeout=0.5)

    def _serve_one(self, conn: socket.socket) -> None:
        """One element's connection, in its own thread; the site is free again before the
        connection closes (a next element may connect once this one sees it closed)."""
        try:
            # blocking calls that give up after TICK (the kernel's timeouts): a socket with
            # Python's own timeout polls before every recv and send, twice the system calls
            conn.settimeout(None)
            tick = struct.pack("ll", 0, round(TICK * 1e6))
            conn.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, tick)
            conn.setsockopt(socket.SOL_SOCKET, socket.SO_SNDTIMEO, tick)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.counters["connections"] += 1
            try:
                self.session(conn)
            except SiteError as err:
                self.counters[err.reason] += 1
                print(f"hybridlab site: connection closed: {err.reason}", file=sys.stderr)
            except OSError as err:  # the element went away mid-message (reset, pipe)
                self.counters["truncated"] += 1
                print(f"hybridlab site: connection lost: {err}", file=sys.stderr)
        finally:
            if isinstance(self.site, RemoteSite):
                self.site.lab.close()  # the served lab's session ends with the element's
            self._free.set()
            conn.close()

    def stop(self) -> None:
        """End :meth:`serve` and close the listening socket."""
        self.stopped.set()
        self.sock.close()

    def session(self, conn: socket.socket) -> None:
        """One element: the size header, then messages until 98/99 or the end of the
        stream (:class:`SiteError` for a message that ends it early), served by the
        compiled loop (:mod:`hybridlab.net.site_messages`)."""
        header = bytearray(SIZES.size)
        if not self._read_into(conn, memoryview(header), HEADER_TIMEOUT):
            return
        if site_messages.QUICK_ACK_OPTION:  # the header is not answered either
            conn.setsockopt(socket.IPPROTO_TCP, site_messages.QUICK_ACK_OPTION, 1)
        sizes = SIZES.unpack(header)
        ctrl, daq, data_size = sizes[:5], sizes[5:10], sizes[10]
        n = ctrl[0]
        if (
            n not in (1, 2)
            or ctrl[1:3] not in ((0, 0), (n, 0), (n, n))
            or ctrl[3] != 0
            or ctrl[4] not in (0, 1)
            or any(s not in (0, n) for s in daq[:4])
            or daq[4] not in (0, 1)
            or not max(1 + sum(ctrl), sum(daq), n * n) <= data_size <= MAX_DATA_SIZE
        ):
            raise SiteError("refused")
        site = self.site
        site.reset()
        wire = Wire(site, ctrl, daq, data_size)
        waited = 0.0
        try:
            while True:
                code = wire.serve(conn.fileno(), self.stopped)
                if code == site_messages.ENDED:
                    return
                if code == site_messages.WAITING:  # TICK without a byte
                    waited = TICK if wire.progressed else waited + TICK
                    if self.stopped.is_set():
                        raise SiteError("stopped")
                    if waited >= self.timeout:
                        raise SiteError("timeout")
                elif code == site_messages.TRIAL:
                    assert isinstance(site, RemoteSite)
                    site.set_trial()
                elif code == site_messages.SHORT_SEND:
                    self._write(conn, wire.unsent)
                elif code == site_messages.FAILED:
                    raise OSError(wire.errno, os.strerror(wire.errno))
                else:
                    raise SiteError(site_messages.REASONS[code])
        finally:
            self.counters["messages"] += wire.messages
            self.counters["commits"] += wire.commits

    def _read_into(
        self,
        conn: socket.socket,
        view: memoryview,
        timeout: float,
        at_least: int | None = None,
        inside: bool = False,
    ) -> int:
        """Read at least ``at_least`` bytes (default all of ``view``) into ``view``, and as
        many more as have come; the count, 0 when the stream ends before the first byte.
        :class:`SiteError` ``truncated`` when it ends inside them (or ``inside`` a message
        begun before), ``timeout`` when none come for ``timeout`` seconds, ``stopped`` when
        the server stops meanwhile."""
        need = len(view) if at_least is None else at_least
        got = 0
        waited = 0.0
        while got < need:
            if self.stopped.is_set():
                raise SiteError("stopped")
            try:
                n = conn.recv_into(view[got:])
            except (BlockingIOError, TimeoutError):  # TICK without a byte
                waited += TICK
                if waited >= timeout:
                    raise SiteError("timeout") from None
                continue
            if not n:
                if got or inside:
                    raise SiteError("truncated")
                return 0
            got += n
            waited = 0.0
        return got

    def _write(self, conn: socket.socket, data: bytes | memoryview) -> None:
        """Send ``data``; :class:`SiteError` ``timeout`` when the element has not read it
        within :data:`SEND_TIMEOUT`, ``stopped`` when the server stops meanwhile."""
        if self.stopped.is_set():
            raise SiteError("stopped")
        try:
            sent = conn.send(data)
        except (BlockingIOError, TimeoutError):
            sent = 0
        if sent == len(data):  # the usual case: one system call
            return
        view = memoryview(data)[sent:]
        until = time.monotonic() + SEND_TIMEOUT
        while view:
            if self.stopped.is_set():
                raise SiteError("stopped")
            if time.monotonic() >= until:
                raise SiteError("timeout")
            try:
                view = view[conn.send(view) :]
            except (BlockingIOError, TimeoutError):  # TICK without room
                continue
