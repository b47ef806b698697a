"""What the live monitor costs the real-time loop: lateness with and without it, side by side.

The IFDL shaker-lab test (``examples/ifdl_sdof_sine_lab.toml``, 1 kHz) runs in real time,
streamed to a result file as ``hybridlab run --realtime`` does, alternately

- **without** the monitor, and
- **with** it: the monitor process (:mod:`hybridlab.monitor`) reading the shared memory
  and a page connected to its stream (a client process that reads every update, as a
  browser does), from before the clock starts to the end.

It prints each run's p50/p99/max lateness and overruns, and the ratio of the median p99
with the monitor to the median p99 without (goal: at most 1.1). Usage::

    .venv/bin/python benchmarks/monitor_cost.py [--seconds 20] [--rounds 3] [--cpu 1]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.realtime import run_realtime
from hybridlab.monitor.process import LiveMonitor

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CLIENT = """
import sys, urllib.request
with urllib.request.urlopen(sys.argv[1] + "stream") as stream:
    print("connected", flush=True)
    for line in stream:
        pass
"""
"""A page's part: read the stream to its end (a separate process, as a browser is)."""


def one_run(seconds: float, folder: Path, monitored: bool, cpu: int | None) -> dict[str, float]:
    """Timing of one real-time run of the test, with or without the monitor and a page."""
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = f"{seconds} s"
    config.pop("limits", None)  # a long sine run must not trip
    test = prepare(config, EXAMPLES)
    live = LiveMonitor("127.0.0.1", 0, "monitor_cost") if monitored else None
    pages: list[subprocess.Popen[bytes]] = []

    def ready() -> None:  # the monitor listens: connect a page before the clock starts
        if live is None:
            return
        page = subprocess.Popen([sys.executable, "-c", CLIENT, live.url], stdout=subprocess.PIPE)
        pages.append(page)
        assert page.stdout is not None and page.stdout.readline() == b"connected\n"

    out = folder / ("with.h5" if monitored else "without.h5")
    result = run_realtime(
        test.method, stream_to=out, live=live, ready=ready, affinity=cpu,
        config=test.config_text,
    )  # fmt: skip
    for page in pages:
        page.wait(30)
    out.unlink()
    return result.timing


def _line(name: str, t: dict[str, float]) -> str:
    return (
        f"   {name:<16} lateness p50 {t['lateness_p50'] * 1e6:7.1f} µs, p99 "
        f"{t['lateness_p99'] * 1e6:8.1f} µs, max {t['lateness_max'] * 1e6:8.1f} µs; "
        f"overruns {t['overruns']:.0f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="per run (s)")
    parser.add_argument("--rounds", type=int, default=3, help="pairs of runs")
    parser.add_argument("--cpu", type=int, help="pin the loop to this CPU")
    args = parser.parse_args()
    print(
        f"monitor cost: IFDL shaker lab at 1 kHz, {args.seconds:g} s a run, {args.rounds} "
        f"pairs; load average {os.getloadavg()[0]:.2f}"
    )
    p99: dict[bool, list[float]] = {False: [], True: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for monitored in (False, True):
                t = one_run(args.seconds, Path(tmp), monitored, args.cpu)
                p99[monitored].append(t["lateness_p99"])
                label = f"{r + 1}: " + ("with monitor" if monitored else "without")
                print(_line(label, t), flush=True)
    without, with_ = float(np.median(p99[False])), float(np.median(p99[True]))
    ratio = with_ / max(without, 1e-9)
    verdict = "met" if ratio <= 1.1 else "MISSED"
    print(
        f"   median p99 lateness: without {without * 1e6:.1f} µs, with {with_ * 1e6:.1f} µs; "
        f"with / without = {ratio:.2f}  (goal ≤ 1.1) [{verdict}]"
    )


if __name__ == "__main__":
    main()
