"""Real-time lateness against the machine's floor, in alternating blocks of one run.

For each rate (1024, 2048 and 4096 Hz by default) the run alternates blocks of
``--seconds`` (10 s) of

- **floor**: a bare Python loop that only paces itself the way the real-time executor does
  (sleep until shortly before the deadline, then spin on ``time.perf_counter_ns``) — what
  this machine allows at best in that minute;
- **in-process**: ``hybridlab.engine.realtime.run_realtime`` running the IFDL shaker-lab
  test (``examples/ifdl_sdof_sine_lab.toml``: shaker, PID + band-pass compensation,
  sensors) at that rate;
- **udp_frames**: the same test behind its controller's raw UDP frames
  (``examples/ifdl_sdof_sine_udp.toml``) against ``hybridlab lab emulate`` in its own
  process,

``--blocks`` times (3), floor first in each round, so that each executor block sees the
same minutes of load as the floor block before it (other jobs' bursts otherwise make the
ratio of two runs minutes apart anything from 0.03 to 1.4). It prints each block's p99
lateness and, per rate and side, the median over the rounds of executor p99 / floor p99
of the same round (the goal is at most 1.2). Usage::

    .venv/bin/python benchmarks/realtime_jitter.py [--seconds 10] [--blocks 3] [--cpu 1]
        [--spin-emulator 0]

``--cpu`` pins the loops to one core (give the loop a quiet core: see docs/engine.md).
``--spin-emulator CPU`` runs the emulator polling its socket on that core (``lab emulate
--spin``), as a controller on its own clock answers within its period instead of waking
from a sleep; it keeps that core busy for every block, the floor's too.

Measured on the development machine (2 cores shared with other jobs, load average 5 to
7, no pinning, 3 rounds of 2 s blocks; median of the rounds' p99 ratios):

=======  ==========================  ===============================================
rate     in-process                  udp_frames (emulator in its own process)
=======  ==========================  ===============================================
1024 Hz  1.00 (0.91, 1.00, 1.04)     4.62 (4.62, 5.02, 4.06), deadline = dt;
         1.01 (0.66, 1.09, 1.01)     0.88 (0.74, 18.27, 0.88), deadline = 0.7 dt
2048 Hz  1.05 (1.09, 1.05, 0.98)     1.58 (1.58, 1.28, 2.49), deadline = dt
4096 Hz  0.98 (1.02, 0.96, 0.98)     129 with deadline = dt, 254 with 0.7 dt
=======  ==========================  ===============================================

On a quiet machine (load average below 1), 3 rounds of 4 s blocks, the loops on CPU 0 and
the emulator polling on CPU 1 (``--cpu 0 --spin-emulator 1``), the medians were: 1024 Hz
in-process 1.18, udp_frames 0.97; 2048 Hz 1.61 and 1.46; 4096 Hz 0.88 and 1.20 (rounds
1.12, 1.20, 1.59). At 4096 Hz the polling emulator answers in 38–51 µs at p50 (the sleeping
one 70–78 µs) and 29–33 frames a block miss the deadline (71–141 sleeping). The floors'
p99 are 8–15 µs there, so that one burst in a block moves a ratio by 0.5: the rounds
spread more than the goal's margin. With 10 s blocks, right after: 4096 Hz in-process 1.28
(1.28, 2.01, 1.25) and udp_frames 1.75 (1.75, 1.74, 2.25), both missed; 2048 Hz 0.92 and
1.17, both met.

The in-process executor keeps its floor at every rate. Behind ``udp_frames`` the loop
keeps it at 1024 Hz once the exchange's deadline leaves part of the tick to the method
(the default now); at 4096 Hz the emulator (Python, around the compiled lab) answers in
110–150 µs at p50 on this loaded machine, a third of its frames miss the 171 µs deadline,
and every lost frame costs the wait: the loop falls behind for good. A controller that
answers within the deadline (a real-time target's, not a Python process's) does not.
"""

from __future__ import annotations

import argparse
import gc
import os
import time
import tomllib
from pathlib import Path

import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.fair_slice import ask_short_slice, restore_default_slice
from hybridlab.engine.realtime import run_realtime, timing_summary, wait_until
from hybridlab.net.controller_emulator import Emulated

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SPIN = 200e-6  # s, as the executor's default


def floor(rate: float, seconds: float) -> dict[str, float]:
    """Lateness of a loop that does nothing but pace itself at ``rate``, scheduled as the
    executor schedules its loop (without SCHED_FIFO: the fair scheduler's shortest slice,
    :mod:`hybridlab.engine.fair_slice`)."""
    dt_ns = round(1e9 / rate)
    n = round(seconds * rate)
    lateness = np.zeros(n)
    spin_ns = round(SPIN * 1e9)
    short = ask_short_slice()
    gc.disable()
    start = time.perf_counter_ns()
    try:
        for k in range(n):
            deadline = start + k * dt_ns
            now = wait_until(deadline, spin_ns)
            lateness[k] = (now - deadline) * 1e-9
    finally:
        gc.enable()
        if short:
            restore_default_slice()
    return timing_summary(lateness, np.zeros(n), 1.0 / rate)


def executor(rate: float, seconds: float, port: int | None = None) -> dict[str, float]:
    """Lateness of the real-time executor running the IFDL shaker-lab test at ``rate``: in
    process, or (``port``) behind its controller's frames against the emulator there."""
    name = "ifdl_sdof_sine_lab.toml" if port is None else "ifdl_sdof_sine_udp.toml"
    config = tomllib.loads((EXAMPLES / name).read_text())
    config["run"]["dt"] = f"{1e3 / rate!r} ms"
    config["excitation"]["duration"] = f"{seconds} s"
    config.pop("limits", None)  # a long sine run must not trip
    if port is not None:
        config["limits"] = {"channels": {"damper_current": "2 A"}}
        # the exchange's deadline leaves 30 % of the tick to the method and the recording:
        # a lost frame then costs no overrun
        deadline = f"{0.7e3 / rate!r} ms"
        config["lab"] |= {"port": port, "deadline": deadline, "watchdog": "10 s"}
    test = prepare(config, EXAMPLES)
    return run_realtime(test.method).timing


def _line(name: str, t: dict[str, float]) -> str:
    keys = ("lateness_p50", "lateness_p99", "lateness_p999", "lateness_max")
    figures = ", ".join(f"{k.split('_')[1]} {t[k] * 1e6:8.1f} µs" for k in keys)
    line = f"   {name:<13} lateness {figures}; overruns {t['overruns']:.0f}"
    if "exchange_p99" in t:  # the executor's tick and the exchange inside it
        line += (
            f"\n   {'':<13} tick p50 {t['compute_p50'] * 1e6:.1f} µs, p99 "
            f"{t['compute_p99'] * 1e6:.1f} µs; exchange p50 {t['exchange_p50'] * 1e6:.1f} µs, "
            f"p99 {t['exchange_p99'] * 1e6:.1f} µs"
        )
    if "frames_lost" in t:
        line += f"; frames lost {t['frames_lost']:.0f}, late {t['frames_late']:.0f}"
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="per block (s)")
    parser.add_argument("--blocks", type=int, default=3, help="rounds per rate")
    parser.add_argument("--rates", default="1024,2048,4096", help="Hz, comma-separated")
    parser.add_argument("--cpu", type=int, help="pin to this CPU")
    parser.add_argument(
        "--spin-emulator",
        type=int,
        metavar="CPU",
        help="run the controller emulator polling (lab emulate --spin) on this CPU",
    )
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    print(f"real-time lateness, {args.blocks} rounds of {args.seconds:g} s blocks; "
          f"load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    spin = args.spin_emulator
    emulated = Emulated(
        EXAMPLES / "ifdl_sdof_sine_udp.toml",
        extra=("--spin",) if spin is not None else (),
        prefix=("taskset", "-c", str(spin)) if spin is not None else (),
    )
    with emulated as lab:
        for rate in (float(r) for r in args.rates.split(",")):
            print(f"{rate:g} Hz (period {1e6 / rate:.1f} µs)")
            ratios: dict[str, list[float]] = {"in-process": [], "udp_frames": []}
            for block in range(args.blocks):
                bare = floor(rate, args.seconds)
                print(_line(f"floor {block + 1}", bare))
                for side, port in (("in-process", None), ("udp_frames", lab["port"])):
                    ours = executor(rate, args.seconds, port)
                    print(_line(f"{side} {block + 1}", ours))
                    ratios[side].append(ours["lateness_p99"] / max(bare["lateness_p99"], 1e-9))
            for side, values in ratios.items():
                median = float(np.median(values))
                verdict = "met" if median <= 1.2 else "MISSED"
                shown = ", ".join(f"{v:.2f}" for v in values)
                print(f"   {side}: p99 lateness executor / floor, median of {shown} = "
                      f"{median:.2f}  (goal ≤ 1.2) [{verdict}]")  # fmt: skip


if __name__ == "__main__":
    main()
