"""A controller of raw UDP frames for the tests: a separate process, its own codec.

Run as ``python raw_controller.py TEST.toml LAYOUT [--drop N] [--delay M] [--extra]``. It
builds the virtual rig of the test file's ``lab.rig`` (with its ``[specimen]`` and
``[sensors]``), prints ``listening at 127.0.0.1:PORT`` and answers each command frame with a
measurement frame, packing and unpacking with :mod:`struct` from its own copy of the layout
(``LAYOUTS`` below, written from the layout tables of the tests, not with the project's
codec). ``--drop N`` leaves every N-th command unanswered, ``--delay M`` sends the answer of
every M-th command only after the next command has come (just before that one's answer);
``--extra`` appends 8 bytes to every measurement frame. On SIGINT or SIGTERM it prints its
counts as one JSON line: ``dropped``, ``delayed``, ``steps``, ``commands`` (the last values
and status words received).
"""

from __future__ import annotations

import json
import signal
import socket
import struct
import sys
import tomllib
from pathlib import Path

import numpy as np

from hybridlab.net.lab_server import build_lab
from hybridlab.plants.virtual_lab import lab_exchange, lab_reset

# (struct format, command fields as (channel, SI per raw unit), measurement fields as
# (channel, SI per raw unit, truth?)); role fields first: sequence, status or heartbeat
LAYOUTS = {
    "ifdl": (
        "<IIdd",
        [("shaker_command_voltage", 1.0), ("damper_current", 1.0)],
        "<II" + "d" * 15,
        [("slab_displacement", 1.0, False), ("slab_velocity", 1.0, False),
         ("slab_acceleration", 1.0, False), ("damper_force", 1.0, False),
         ("damper_current", 1.0, False), ("shaker_force", 1.0, False),
         ("shaker_relative_velocity", 1.0, False), ("shaker_relative_displacement", 1.0, False),
         ("shaker_command_voltage", 1.0, False),
         ("slab_displacement", 1.0, True), ("slab_velocity", 1.0, True),
         ("slab_acceleration", 1.0, True), ("damper_force", 1.0, True),
         ("shaker_relative_velocity", 1.0, True), ("shaker_relative_displacement", 1.0, True)],
    ),
    "servo": (
        ">IId",
        [("actuator_displacement_command", 1e-3)],
        ">II" + "d" * 5,
        [("actuator_displacement", 1e-3, False), ("actuator_velocity", 1e-3, False),
         ("specimen_force", 1.0, False), ("actuator_displacement", 1e-3, True),
         ("specimen_force", 1.0, True)],
    ),
}  # fmt: skip


def main(argv: list[str]) -> int:
    path, name = Path(argv[0]), argv[1]
    drop = int(argv[argv.index("--drop") + 1]) if "--drop" in argv else 0
    delay = int(argv[argv.index("--delay") + 1]) if "--delay" in argv else 0
    extra = b"\0" * 8 if "--extra" in argv else b""
    config = tomllib.loads(path.read_text())
    lab, _ = build_lab({**config, "lab": config["lab"]["rig"]}, path.parent)
    cmd_format, cmd_fields, meas_format, meas_fields = LAYOUTS[name]
    cmd, meas = struct.Struct(cmd_format), struct.Struct(meas_format)
    commands = [c.name for c in lab.command_channels]
    channels = [c.name for c in lab.truth_channels]
    p, n_state = lab.compiled(1)
    s = np.zeros((1, n_state))
    measured, truth = np.zeros(len(channels)), np.zeros(len(channels))
    command = np.zeros(len(commands))
    lab_reset(p[0], s[0], measured, truth)
    lab_exchange(0, p[0], s[0].copy(), command, measured.copy(), truth.copy(), 1.0)
    counts = {"dropped": 0, "delayed": 0, "steps": 0, "received": 0, "wrong_size": 0}
    last: dict[str, list[float]] = {"values": [], "status": []}
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.05)
    stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    print(f"listening at 127.0.0.1:{sock.getsockname()[1]}", flush=True)
    held: bytes | None = None
    beat, step = 0, -1
    while not stop:
        try:
            data, peer = sock.recvfrom(65536)
        except (TimeoutError, InterruptedError):
            continue
        counts["received"] += 1
        if len(data) != cmd.size:
            counts["wrong_size"] += 1
            continue
        seq, status, *values = cmd.unpack(data)
        last["values"].append(values)
        last["status"].append(status)
        if seq == 0:
            step = -1
            lab_reset(p[0], s[0], measured, truth)
        else:
            for (channel, factor), value in zip(cmd_fields, values, strict=True):
                command[commands.index(channel)] = value * factor
            step += 1
            lab_exchange(step, p[0], s[0], command, measured, truth, 1.0)
            counts["steps"] += 1
        beat ^= 1
        out = [truth[channels.index(c)] / f if t else measured[channels.index(c)] / f
               for c, f, t in meas_fields]  # fmt: skip
        reply = meas.pack(seq, beat if name == "servo" else 0, *out) + extra
        if held is not None:
            sock.sendto(held, peer)
            held = None
        if seq and drop and seq % drop == 0:
            counts["dropped"] += 1
        elif seq and delay and seq % delay == 0:
            counts["delayed"] += 1
            held = reply
        else:
            sock.sendto(reply, peer)
    last["values"] = last["values"][-3:]
    last["status"] = last["status"][-3:]
    print(json.dumps(counts | {"last": last}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
