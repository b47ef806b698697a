"""``hybridlab lab emulate``: a controller of a declared frame layout around a virtual lab.

The emulator stands where a lab's real-time controller would, for a test file whose
``[lab]`` is ``type = "udp_frames"``: it builds the virtual lab of ``lab.rig`` (with the
file's ``[specimen]`` and ``[sensors]``) and answers each command frame of the layout
(:mod:`hybridlab.net.layout`) with its measurement frame, to the sender:

- the frame of sequence 0 brings the lab to rest and is answered with the reading at rest;
- the frame of sequence ``k + 1`` applies its commands over one sample (the lab's kernel,
  :func:`~hybridlab.plants.virtual_lab.lab_exchange`, tick ``k``) and is answered with the
  sample one tick later, echoing the sequence; its status word is 0, its heartbeat
  alternates; a truth field carries the lab's true value of its channel;
- a frame of another size is not answered (counted ``wrong_size``).

So a test file runs without hardware: ``hybridlab run FILE --emulate`` starts one for the
run (on the virtual clock, or paced with ``--realtime``).
"""

from __future__ import annotations

import os
import re
import socket
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net.layout import ControllerLayout, FrameCodec, read_layout
from hybridlab.plants.virtual_lab import VirtualLab, lab_exchange, lab_reset

POLL = 0.05
"""Seconds between looks at the stop flag while no frame comes."""
RECEIVE_TIMEOUT = struct.pack("ll", 0, round(POLL * 1e6))
"""``SO_RCVTIMEO``: :data:`POLL` (``struct timeval``); the receive itself sleeps, with no
``select`` before it on the path of a frame."""


def emulated_lab(
    config: dict[str, Any], base_dir: Path
) -> tuple[VirtualLab, ControllerLayout, float, int]:
    """The virtual lab of a ``udp_frames`` test file's ``lab.rig``, its layout, ``run.dt``
    and the controller's port."""
    from hybridlab.net.lab_server import build_lab

    lab_table = config.get("lab", {})
    if lab_table.get("type") != "udp_frames":
        raise ConfigError("lab.type", lab_table.get("type"), "'udp_frames' to emulate")
    rig = lab_table.get("rig")
    if not isinstance(rig, dict):
        raise ConfigError("lab.rig", rig, "the controlled rig's [lab] table")
    lab, dt = build_lab({**config, "lab": rig}, base_dir)
    source = lab_table.get("frames") or lab_table.get("layout", "")
    layout = read_layout(source, lab.command_channels, lab.truth_channels, base_dir)
    return lab, layout, dt, int(lab_table.get("port", 0))


class ControllerEmulator:
    """A virtual lab behind the frames of ``layout`` (module docstring).

    Parameters
    ----------
    lab
        The virtual lab.
    layout
        The controller's frames.
    bind, port
        Where to listen (port 0: any free port, see :attr:`port`).
    """

    def __init__(self, lab: VirtualLab, layout: ControllerLayout, bind: str = "127.0.0.1",
                 port: int = 0) -> None:  # fmt: skip
        self.lab = lab
        self.layout = layout
        self.rx = FrameCodec(layout.command)
        self.tx = FrameCodec(layout.measurement)
        self.p, n_state = lab.compiled(1)
        self.s = np.zeros((1, n_state))
        n_ch = len(lab.truth_channels)
        self.measured, self.truth = np.zeros(n_ch), np.zeros(n_ch)
        self.command = np.zeros(len(lab.command_channels))
        commands = [c.name for c in lab.command_channels]
        channels = [c.name for c in lab.truth_channels]
        self._in = [(i, f, commands.index(f.channel)) for i, f in enumerate(layout.command)
                    if not f.role]  # fmt: skip
        self._out = [(i, f, channels.index(f.channel)) for i, f in enumerate(layout.measurement)
                     if not f.role]  # fmt: skip
        self._seq_in = layout.role("command", "sequence")
        self._seq_out = layout.role("measurement", "sequence")
        self._status_out = layout.role("measurement", "status")
        self._beat_out = layout.role("measurement", "heartbeat")
        self.raw_out: list[float] = [0.0] * len(layout.measurement)
        self.buffer = bytearray(65536)  # any datagram whole
        self.counters: Counter[str] = Counter()
        self.step = -1
        self.beat = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((bind, port))
        except OSError as err:
            self.sock.close()
            raise HybridlabError(
                f"--port {port}: cannot listen at {bind}:{port} ({err})"
            ) from None
        self.port: int = self.sock.getsockname()[1]
        self.stopped = False
        lab_reset(self.p[0], self.s[0], self.measured, self.truth)  # compile (load) now
        lab_exchange(0, self.p[0], self.s[0].copy(), self.command, self.measured.copy(),
                     self.truth.copy(), 1.0)  # fmt: skip

    def serve(self, spin: bool = False) -> None:
        """Answer frames until :attr:`stopped` is set; with ``spin``, poll the socket
        instead of sleeping in its receive (a round trip shorter by the wake-up of a
        sleeping process, for a core kept busy)."""
        view = memoryview(self.buffer)
        self.sock.setblocking(not spin)
        if not spin:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, RECEIVE_TIMEOUT)
        while not self.stopped:
            try:
                n, peer = self.sock.recvfrom_into(view)
            except BlockingIOError:  # POLL without a frame
                continue
            except OSError:
                return
            reply = self.answer(view, n)
            if reply is not None:
                self.sock.sendto(reply, peer)

    def answer(self, data: memoryview, n: int) -> memoryview | None:
        """The measurement frame answering the ``n``-byte command frame ``data``."""
        self.counters["frames"] += 1
        if n != self.rx.size:
            self.counters["wrong_size"] += 1
            return None
        raw = self.rx.unpack(data)
        seq = raw[self._seq_in]
        if seq == 0:
            self.step = -1
            lab_reset(self.p[0], self.s[0], self.measured, self.truth)
            self.counters["resets"] += 1
        else:
            for i, f, c in self._in:
                self.command[c] = f.to_si(raw[i])
            self.step += 1
            lab_exchange(self.step, self.p[0], self.s[0], self.command, self.measured,
                         self.truth, 1.0)  # fmt: skip
            self.counters["steps"] += 1
        out = self.raw_out
        for i, f, c in self._out:
            out[i] = f.to_raw(self.truth[c] if f.truth else self.measured[c])
        out[self._seq_out] = seq
        if self._status_out >= 0:
            out[self._status_out] = 0
        if self._beat_out >= 0:
            self.beat ^= 1
            out[self._beat_out] = self.beat
        return self.tx.pack(out).data

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


class Emulated:
    """``with Emulated(path) as lab:`` — ``hybridlab lab emulate`` of the test file
    ``path`` in its own process on a free loopback port; ``lab`` is the ``[lab]`` override
    that points the test at it. ``extra`` are more arguments of ``lab emulate`` (such as
    ``--spin``), ``prefix`` a command to start it with (such as ``taskset -c 1``)."""

    def __init__(
        self, path: str | Path, extra: tuple[str, ...] = (), prefix: tuple[str, ...] = ()
    ) -> None:
        self.path = Path(path)
        self.extra = extra
        self.prefix = prefix
        self.proc: subprocess.Popen[str] | None = None

    def __enter__(self) -> dict[str, Any]:
        self.proc = subprocess.Popen(
            [
                *self.prefix,
                sys.executable,
                "-m",
                "hybridlab.cli",
                "lab",
                "emulate",
                str(self.path),
                "--port",
                "0",
                *self.extra,
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        found = re.findall(r"127\.0\.0\.1:(\d+)", line)
        if not found:
            _, err = self.proc.communicate(timeout=30)
            lines = [x for x in err.strip().splitlines() if x.strip()]
            why = lines[-1].removeprefix("hybridlab: error: ") if lines else "no answer"
            raise HybridlabError(f"the emulator of {self.path} did not start: {why}")
        return {"host": "127.0.0.1", "port": int(found[-1]), "local_port": 0}

    def __exit__(self, *exc: object) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.communicate()
