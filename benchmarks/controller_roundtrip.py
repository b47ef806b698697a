"""Loopback round trip of a controller's link against a bare UDP ping-pong, side by side.

For each rate (1024, 2048, 4096 Hz by default), in one run, three links each exchange one
frame per tick for ``--seconds`` in all, taking turns in blocks of 0.5 s (so that each
sees the same minutes of load), paced the way the real-time executor paces
(:func:`hybridlab.engine.realtime.wait_until`), the far end in its own process:

- **floor**: a bare Python UDP ping-pong — the far end answers each datagram with one of
  the measurement frame's size (``socket.recvfrom`` / ``sendto``), the near end sends one
  of the command frame's size with a sequence number and spins on a non-blocking
  ``recv_into`` until the datagram echoing it comes (as ``udp_frames`` does: a ping-pong
  that took any datagram would, after its first reply later than the deadline, take each
  tick's answer to the tick before, already waiting, and time nothing but a send);
- **udp_frames**: :class:`hybridlab.net.udp_frames.UdpFramesLab` of
  ``examples/ifdl_sdof_sine_udp.toml`` against the same bare far end (it echoes the
  sequence field, as a controller model does): the controller is not Python in a lab, so
  what is compared is hybridlab's side of the exchange (pack, send, poll, check, unpack);
- **lab serve**: :class:`hybridlab.net.remote.RemoteLab` of the same rig against
  ``hybridlab lab serve``.

The far end blocks in its receive (as the bare ping-pong does: the same wake-up in each),
and with ``--cpu-near``/``--cpu-far`` each end is pinned the same way for every link. It
prints the p50/p99 round trip of each link and the goal ``p99 ≤ 1.2 × floor p99 + 20 µs``.
Usage::

    .venv/bin/python benchmarks/controller_roundtrip.py [--seconds 10] [--cpu-near 0 --cpu-far 1]

Measured on the development machine (2 cores, quiet: load average 0.5 to 1; loopback,
4 s per link and rate in 0.5 s turns; p50 / p99, µs), pinned near end on CPU 0 and far
ends on CPU 1, then unpinned:

=======  ===============  ===============  ===============  ============
rate     floor            udp_frames       lab serve        goal p99
=======  ===============  ===============  ===============  ============
1024 Hz  57.8 / 113.1     68.8 / 143.6     127.0 / 208.0    ≤ 155.7
2048 Hz  55.5 / 104.0     67.9 / 127.0     131.5 / 201.3    ≤ 144.8
4096 Hz  44.9 /  81.2     49.9 /  89.3      92.9 / 146.9    ≤ 117.4
1024 Hz  58.8 / 111.8     73.0 / 125.7     131.8 / 213.8    ≤ 154.2
2048 Hz  52.5 / 101.1     65.7 / 119.7     121.0 / 189.3    ≤ 141.3
4096 Hz  39.7 /  82.6     44.6 /  91.1      75.6 / 134.9    ≤ 119.1
=======  ===============  ===============  ===============  ============

``udp_frames`` meets the goal at each rate, pinned and not; ``lab serve`` misses it by
40–70 µs at p99. A ``udp_frames`` tick is one compiled call
(:func:`hybridlab.net.frame_kernels.exchange_frame`: pack, ``sendto``, poll ``recvfrom``,
check, unpack): its own round trip, from its send to the answer read, equals the floor's
(p50 / p99 48 / 96 against 49 / 99 µs at 2048 Hz, alternating in one process); what it
adds is the call from the executor's Python (about 12 µs before the send and 5 µs after
it at p50, the interpreter cache-cold after the tick's wait). Before the exchange was
compiled, on the same machine with this floor, ``udp_frames`` was at 87 / 160, 81 / 143
and 56 / 120 µs, missing the goal at 1024 and 2048 Hz. ``lab serve`` is the Python
client of :class:`~hybridlab.net.remote.RemoteLab` and a Python server around the
compiled lab, both building and checking authenticated frames; its far end wakes from a
blocking receive as the floor's does. Figures measured before this floor took only its
own answers (floor p50 about 15–20 µs) compared with a ping-pong that timed only a send.
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import numpy as np

from hybridlab.config import load_test
from hybridlab.engine.realtime import wait_until

ROOT = Path(__file__).resolve().parents[1]
TEST = ROOT / "examples" / "ifdl_sdof_sine_udp.toml"
LAB = ROOT / "examples" / "ifdl_sdof_sine_lab.toml"
SPIN = 200e-6
BLOCK = 0.5
"""Seconds of each link's turn: the links alternate in blocks so that each sees the same
minutes of the machine's load."""
Exchange = Callable[[int], int | None]
ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print("at 127.0.0.1:%d" % s.getsockname()[1], flush=True)
reply, buf = bytearray(int(sys.argv[1])), bytearray(65536)
try:
    while True:
        n, peer = s.recvfrom_into(buf)
        reply[:4] = buf[:4]  # the sequence, echoed
        s.sendto(reply, peer)
except KeyboardInterrupt:
    pass
"""


def far_end(args: list[str], cpu: int | None) -> tuple[subprocess.Popen, int]:
    """Start a far end printing its ``127.0.0.1:PORT``; pinned to ``cpu`` when given."""
    pre = ["taskset", "-c", str(cpu)] if cpu is not None else []
    proc = subprocess.Popen([*pre, *args], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})  # fmt: skip
    assert proc.stdout is not None
    line = proc.stdout.readline()
    return proc, int(re.findall(r"127\.0\.0\.1:(\d+)", line)[-1])


def stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)  # lab serve prints its counters, the echo ends
    try:
        proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()


def paced(rate: float, n: int, exchange: Callable[[int], int | None], k0: int) -> np.ndarray:
    """Round trips (s) of ``exchange(k)`` for ``k = k0 …`` (returning the send time, ns, or
    ``None`` when lost) paced at ``rate`` for ``n`` ticks."""
    dt_ns, spin_ns = round(1e9 / rate), round(SPIN * 1e9)
    rtt = np.full(n, np.nan)
    gc.disable()
    start = time.perf_counter_ns()
    try:
        for k in range(n):
            wait_until(start + k * dt_ns, spin_ns)
            sent = exchange(k0 + k)
            if sent is not None:
                rtt[k] = (time.perf_counter_ns() - sent) * 1e-9
    finally:
        gc.enable()
    return rtt


@contextmanager
def floor(rate: float, sizes: tuple[int, int], cpu: int | None) -> Iterator[Exchange]:
    """The bare ping-pong's exchange: like ``udp_frames`` it takes only the datagram that
    answers the frame it sent (the echoed sequence, its first 4 bytes), so that a reply
    that came after its deadline is not taken as the next frame's answer."""
    proc, port = far_end([sys.executable, "-c", ECHO, str(sizes[1])], cpu)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.connect(("127.0.0.1", port))
    sock.setblocking(False)
    out, buf = bytearray(sizes[0]), bytearray(65536)
    deadline_ns = round(1e9 / rate)

    def exchange(k: int) -> int | None:
        seq = (k + 1).to_bytes(4, "little")
        out[:4] = seq
        sent = time.perf_counter_ns()
        sock.send(out)
        while time.perf_counter_ns() - sent < deadline_ns:
            try:
                sock.recv_into(buf)
            except BlockingIOError:
                continue
            if buf[:4] == seq:
                return sent
        return None

    try:
        yield exchange
    finally:
        sock.close()
        stop(proc)


@contextmanager
def udp_frames(rate: float, n: int, sizes: tuple[int, int], cpu: int | None) -> Iterator[Exchange]:
    """``udp_frames``' exchange against the bare far end."""
    proc, port = far_end([sys.executable, "-c", ECHO, str(sizes[1])], cpu)
    dt = f"{1e3 / rate!r} ms"
    test = load_test(TEST, {"lab": {"port": port, "deadline": dt}, "run": {"dt": dt}})
    side = test.method.side.sides[0] if hasattr(test.method.side, "sides") else test.method.side
    m, t = np.zeros(len(side.truth_channels)), np.zeros(len(side.truth_channels))
    command = np.zeros(len(side.command_channels))
    side.open(n, m, t)

    def exchange(k: int) -> int | None:
        sent = time.perf_counter_ns()
        return sent if side.exchange(k, command, m, t) else None

    try:
        yield exchange
    finally:
        side.close()
        stop(proc)


@contextmanager
def lab_serve(rate: float, n: int, cpu: int | None, tmp: Path) -> Iterator[Exchange]:
    """The remote lab's exchange against ``hybridlab lab serve``."""
    from hybridlab.net.remote import RemoteLab

    dt = f"{1e3 / rate!r} ms"
    text = LAB.read_text().replace('dt = "1 ms"', f'dt = "{dt}"')
    (tmp / "lab.toml").write_text(text)
    cli = [sys.executable, "-m", "hybridlab.cli"]
    # the links take turns: the served session must outlive the others' turns (its
    # default watchdog, 0.5 s, would end it during them and lose every later frame)
    serve = [*cli, "lab", "serve", str(tmp / "lab.toml"), "--port", "0", "--watchdog", "30 s"]
    proc, port = far_end(serve, cpu)
    rig = load_test(tmp / "lab.toml").method.side
    rig = rig.sides[0] if hasattr(rig, "sides") else rig
    side = RemoteLab(rig, "127.0.0.1", port, 1.0 / rate, 1.0 / rate, 10**9)
    m, t = np.zeros(len(rig.truth_channels)), np.zeros(len(rig.truth_channels))
    command = np.zeros(len(rig.command_channels))
    side.open(n, m, t)

    def exchange(k: int) -> int | None:
        sent = time.perf_counter_ns()
        return sent if side.exchange(k, command, m, t) else None

    try:
        yield exchange
    finally:
        side.close()
        stop(proc)


def _figures(rtt: np.ndarray) -> tuple[float, float, int]:
    finite = rtt[np.isfinite(rtt)]
    p50, p99 = np.percentile(finite, [50, 99]) * 1e6 if finite.size else (np.nan, np.nan)
    return float(p50), float(p99), int(np.count_nonzero(~np.isfinite(rtt)))


def main() -> None:
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="per link and rate (s)")
    parser.add_argument("--rates", default="1024,2048,4096", help="Hz, comma-separated")
    parser.add_argument("--cpu-near", type=int, help="pin this process to this CPU")
    parser.add_argument("--cpu-far", type=int, help="pin each far end to this CPU")
    args = parser.parse_args()
    if args.cpu_near is not None:
        os.sched_setaffinity(0, {args.cpu_near})
    lab = load_test(TEST).method.side
    lab = lab.sides[0] if hasattr(lab, "sides") else lab
    sizes = (lab.tx.size, lab.rx.size)
    print(f"loopback round trip, {args.seconds:g} s per link; load {os.getloadavg()[0]:.2f}; "
          f"frames {sizes[0]} / {sizes[1]} bytes (lab serve: its own)")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (float(r) for r in args.rates.split(",")):
            block = round(BLOCK * rate)
            rounds = max(1, round(args.seconds / BLOCK))
            with ExitStack() as links:
                exchanges = {
                    "floor": links.enter_context(floor(rate, sizes, args.cpu_far)),
                    "udp_frames": links.enter_context(
                        udp_frames(rate, rounds * block, sizes, args.cpu_far)
                    ),
                    "lab serve": links.enter_context(
                        lab_serve(rate, rounds * block, args.cpu_far, Path(tmp))
                    ),
                }
                rtt: dict[str, list[np.ndarray]] = {name: [] for name in exchanges}
                for r in range(rounds):  # the links in turn, a block each: the same load
                    for name, exchange in exchanges.items():
                        rtt[name].append(paced(rate, block, exchange, r * block))
            figures = {name: _figures(np.concatenate(v)) for name, v in rtt.items()}
            goal = 1.2 * figures["floor"][1] + 20.0
            print(f"{rate:g} Hz (period {1e6 / rate:.1f} µs); goal p99 ≤ {goal:.1f} µs")
            for name, (p50, p99, lost) in figures.items():
                verdict = "" if name == "floor" else ("  [met]" if p99 <= goal else "  [MISSED]")
                print(f"   {name:<10} p50 {p50:7.1f} µs  p99 {p99:7.1f} µs  lost {lost}{verdict}")


if __name__ == "__main__":
    main()
