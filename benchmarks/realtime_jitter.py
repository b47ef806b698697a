"""Real-time pacing against the machine's floor, side by side in one process.

For each rate (1024, 2048 and 4096 Hz by default) two loops run for the same time:

- **floor**: a bare Python loop that only paces itself the way the real-time executor does
  (sleep until shortly before the deadline, then spin on ``time.perf_counter_ns``) — what
  this machine allows at best;
- **executor**: ``hybridlab.engine.realtime.run_realtime`` running the IFDL shaker-lab test
  (``examples/ifdl_sdof_sine_lab.toml``, shaker, PID + band-pass compensation, sensors) at
  that rate.

It prints p50/p99/p99.9/max lateness and the overrun count of each (for the executor also
its tick and exchange times), and the ratio of the executor's p99 lateness to the floor's
(the goal is at most 1.2). Usage::

    .venv/bin/python benchmarks/realtime_jitter.py [--seconds 60] [--cpu 1]

``--cpu`` pins both loops to one core (give the loop a quiet core: see docs/engine.md).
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
from hybridlab.engine.realtime import run_realtime, timing_summary, wait_until

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SPIN = 200e-6  # s, as the executor's default


def floor(rate: float, seconds: float) -> dict[str, float]:
    """Lateness of a loop that does nothing but pace itself at ``rate``."""
    dt_ns = round(1e9 / rate)
    n = round(seconds * rate)
    lateness = np.zeros(n)
    spin_ns = round(SPIN * 1e9)
    gc.disable()
    start = time.perf_counter_ns()
    try:
        for k in range(n):
            deadline = start + k * dt_ns
            now = wait_until(deadline, spin_ns)
            lateness[k] = (now - deadline) * 1e-9
    finally:
        gc.enable()
    return timing_summary(lateness, np.zeros(n), 1.0 / rate)


def executor(rate: float, seconds: float) -> dict[str, float]:
    """Lateness of the real-time executor running the IFDL shaker-lab test at ``rate``."""
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["run"]["dt"] = f"{1e3 / rate!r} ms"
    config["excitation"]["duration"] = f"{seconds} s"
    config.pop("limits", None)  # a long sine run must not trip
    test = prepare(config, EXAMPLES)
    return run_realtime(test.method).timing


def _line(name: str, t: dict[str, float]) -> str:
    keys = ("lateness_p50", "lateness_p99", "lateness_p999", "lateness_max")
    figures = ", ".join(f"{k.split('_')[1]} {t[k] * 1e6:8.1f} µs" for k in keys)
    line = f"   {name:<9} lateness {figures}; overruns {t['overruns']:.0f}"
    if "exchange_p99" in t:  # the executor's tick and the exchange inside it
        line += (
            f"\n   {'':<9} tick p50 {t['compute_p50'] * 1e6:.1f} µs, p99 "
            f"{t['compute_p99'] * 1e6:.1f} µs; exchange p50 {t['exchange_p50'] * 1e6:.1f} µs, "
            f"p99 {t['exchange_p99'] * 1e6:.1f} µs"
        )
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="per loop and rate (s)")
    parser.add_argument("--rates", default="1024,2048,4096", help="Hz, comma-separated")
    parser.add_argument("--cpu", type=int, help="pin to this CPU")
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    print(f"real-time pacing, {args.seconds:g} s per loop; load average {os.getloadavg()[0]:.2f}")
    for rate in (float(r) for r in args.rates.split(",")):
        print(f"{rate:g} Hz (period {1e6 / rate:.1f} µs)")
        bare = floor(rate, args.seconds)
        ours = executor(rate, args.seconds)
        print(_line("floor", bare))
        print(_line("executor", ours))
        ratio = ours["lateness_p99"] / max(bare["lateness_p99"], 1e-9)
        verdict = "met" if ratio <= 1.2 else "MISSED"
        print(f"   p99 lateness executor / floor = {ratio:.2f}  (goal ≤ 1.2) [{verdict}]")


if __name__ == "__main__":
    main()
