"""What the live monitor costs the real-time loop: lateness with and without it, in one run.

The IFDL shaker-lab test (``examples/ifdl_sdof_sine_lab.toml``, 1 kHz) runs in real time,
streamed to a result file as ``hybridlab run --realtime`` does, in ``--blocks`` blocks of
``--seconds`` each, alternately (ABBA: without, with, with, without, …, so that a slow
drift of the machine's load weighs on both alike)

- **without** the monitor, and
- **with** it open: the monitor process (:mod:`hybridlab.monitor`) reading the shared
  memory, and a page connected to its stream from before the clock starts to the end —
  a client process that reads every server-sent event and parses its JSON as the page's
  script does (aiohttp), or with ``--page chromium`` Debian's headless Chromium showing
  the page itself (uPlot drawing every update).

The page is started as an operator starts a browser, not as a child of the pinned loop:
with ``--cpu N`` it may run on every CPU but ``N`` (as the monitor process and the
recording writer are moved off it). It prints each block's p50/p99/max lateness, overruns
and the load average, then for each side the median of the blocks' p99 and their spread
(min–max), the ratio of the two medians (goal: at most 1.1) and the median of the ratios
of the blocks run side by side. Usage::

    .venv/bin/python benchmarks/monitor_cost.py [--seconds 10] [--blocks 6] [--cpu 1]
        [--rt-priority 50] [--page sse|chromium]

Measured on the 2-core development machine (AMD EPYC VM) on 24 December 2026, shared with
other jobs at nice 10, load average 5.1–12 (docs/monitor.md "What the monitor costs" says
what the numbers mean); median p99 lateness without / with, ratio of the medians:

==========================================  ==================  ===================  =====
loop                                        page, blocks        p99 without / with   ratio
==========================================  ==================  ===================  =====
``--cpu 1``                                 SSE, 6 + 6          7794 / 7932 µs       1.02
``--cpu 1 --rt-priority 50``                SSE, 6 + 6          0.1 / 0.1 µs         1.00
``--cpu 1 --rt-priority 50``                Chromium, 3 + 3     0.1 / 0.1 µs         1.00
one core (``taskset -c 1``), FIFO 50        SSE, 3 + 3          0.1 / 0.1 µs         1.00
one core (``taskset -c 1``)                 SSE, 3 + 3          9160 / 8725 µs       0.95
==========================================  ==================  ===================  =====

Quiet (load average 0.5–2.2), the loop asking for the fair scheduler's shortest slice
(:mod:`hybridlab.engine.fair_slice`), no real-time class: ``--cpu 1``, SSE, 4 + 4 blocks:
0.2 / 0.2 µs, ratio 1.00; Chromium, 3 + 3: 0.2 / 0.2 µs, ratio 1.00 (before the short
slice, SSE 4 + 4: 701 / 1521 µs, 2.17).

Under load, without a real-time class the p99 is set by the other jobs on the loop's
core, with or without the monitor; with SCHED_FIFO 99 % of the ticks start within a clock
reading of their deadline, with or without it. The monitor and an SSE page use about 3 % of a core
while the clock runs.
"""

from __future__ import annotations

import argparse
import os
import resource
import socket
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.realtime import run_realtime
from hybridlab.monitor.process import LiveMonitor

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_LOAD = 3.0
"""Seconds given to Chromium to load the page and open its stream before the clock starts."""
ON_TIME = 1e-6
"""A lateness under 1 µs is a tick started on time: the spin to the deadline reads the clock
every ~0.1 µs, so two p99 of 0.07 and 0.1 µs differ by one clock reading, not by a cost.
The ratios are of the p99 floored at this value (s)."""
PIN_AND_EXEC = (
    "import os, sys; os.sched_setaffinity(0, map(int, sys.argv[1].split(','))); "
    "os.execv(sys.argv[2], sys.argv[2:])"
)
"""Start a program on the given CPUs (``sys.argv[1]``, ``0,1``), as ``taskset -c`` does."""
SSE_PAGE = """
import asyncio, json, sys
import aiohttp

async def main(url):
    async with aiohttp.ClientSession() as session:
        while True:  # the monitor listens once the run has compiled and is recording
            try:
                stream = await session.get(url + "stream")
                break
            except aiohttp.ClientConnectionError:
                await asyncio.sleep(0.05)
        print("connected", flush=True)
        async for line in stream.content:  # every event, parsed as the page's script does
            if line.startswith(b"data: "):
                json.loads(line[6:])

asyncio.run(main(sys.argv[1]))
"""
"""A page's part: read every event of the stream to its end (aiohttp), parse its JSON."""


def _children_cpu(pid: int | None = None) -> float:
    """CPU time (s) of the running descendants of process ``pid`` (this one) so far."""
    total = 0.0
    for task in Path(f"/proc/{pid or os.getpid()}/task").iterdir():
        for child in (task / "children").read_text().split():
            try:
                fields = Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # it has just ended
                continue
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
            total += _children_cpu(int(child))
    return total


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _open_page(kind: str, url: str, cpus: set[int], folder: Path) -> subprocess.Popen[bytes]:
    """Start the page on ``cpus``: the SSE client or headless Chromium on ``url``."""
    if kind == "chromium":
        argv = [
            str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
            "--disable-background-networking", "--disable-component-update",
            "--window-size=1280,900", f"--user-data-dir={folder / 'chromium-profile'}", url,
        ]  # fmt: skip
        out = subprocess.DEVNULL
    else:
        argv = [sys.executable, "-c", SSE_PAGE, url]
        out = subprocess.PIPE
    return subprocess.Popen(
        [sys.executable, "-c", PIN_AND_EXEC, ",".join(map(str, sorted(cpus))), *argv],
        stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def one_block(args: argparse.Namespace, folder: Path, monitored: bool) -> dict[str, float]:
    """Timing of one real-time run of the test, with or without the monitor and a page."""
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = f"{args.seconds} s"
    config.pop("limits", None)  # a long sine run must not trip
    test = prepare(config, EXAMPLES)
    live = page = None
    if monitored:
        port = _free_port()
        live = LiveMonitor("127.0.0.1", port, "monitor_cost")
        cpus = os.sched_getaffinity(0) - ({args.cpu} if args.cpu is not None else set())
        page = _open_page(args.page, f"http://127.0.0.1:{port}/", cpus or {0}, folder)

    started: list[float] = []

    def ready() -> None:  # the monitor listens: the page is connected before the clock starts
        if page is not None and page.stdout is not None:
            assert page.stdout.readline() == b"connected\n", "the page did not connect"
        elif page is not None:
            time.sleep(CHROMIUM_LOAD)
        started.append(_children_cpu())  # the helpers' start-up, not counted

    out = folder / "block.h5"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        result = run_realtime(
            test.method, stream_to=out, live=live, ready=ready, affinity=args.cpu,
            realtime_priority=args.rt_priority, config=test.config_text,
        )  # fmt: skip
        # the writer and the monitor have ended and been waited for; the page runs still
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        waited = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
        helpers = waited + _children_cpu() - started[0]
    finally:
        if page is not None:
            if args.page == "chromium":
                page.terminate()
            page.wait(30)
    out.unlink()
    return result.timing | {"load": os.getloadavg()[0], "helpers": helpers / args.seconds}


def _line(name: str, t: dict[str, float]) -> str:
    return (
        f"   {name:<20} lateness p50 {t['lateness_p50'] * 1e6:7.1f} µs, p99 "
        f"{t['lateness_p99'] * 1e6:8.1f} µs, max {t['lateness_max'] * 1e6:8.1f} µs; "
        f"overruns {t['overruns']:4.0f}; helpers {t['helpers'] * 100:4.1f} % CPU; "
        f"load {t['load']:.2f}"
    )


def _side(name: str, p99: list[float]) -> str:
    us = np.array(p99) * 1e6
    return (
        f"   {name:<8} median p99 {np.median(us):8.1f} µs  "
        f"(spread {us.min():.1f}–{us.max():.1f} µs over {us.size} blocks)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="per block (s)")
    parser.add_argument("--blocks", type=int, default=6, help="blocks of each side")
    parser.add_argument("--cpu", type=int, help="pin the loop to this CPU")
    parser.add_argument("--rt-priority", type=int, help="run the loop SCHED_FIFO")
    parser.add_argument("--page", choices=("sse", "chromium"), default="sse")
    args = parser.parse_args()
    if args.page == "chromium" and not CHROMIUM.is_file():
        sys.exit(f"--page chromium: {CHROMIUM} is absent (apt-get install chromium)")
    print(
        f"monitor cost: IFDL shaker lab at 1 kHz, {args.blocks} + {args.blocks} blocks of "
        f"{args.seconds:g} s, ABBA; page {args.page}; loop on CPU "
        f"{'any' if args.cpu is None else args.cpu}, "
        f"{'SCHED_FIFO ' + str(args.rt_priority) if args.rt_priority else 'SCHED_OTHER'}; "
        f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.2f}"
    )
    p99: dict[bool, list[float]] = {False: [], True: []}
    pairs: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for b in range(args.blocks):
            order = (False, True) if b % 2 == 0 else (True, False)
            pair = {}
            for monitored in order:
                t = one_block(args, Path(tmp), monitored)
                pair[monitored] = t["lateness_p99"]
                p99[monitored].append(t["lateness_p99"])
                label = f"{b + 1}: " + ("with monitor" if monitored else "without")
                print(_line(label, t), flush=True)
            pairs.append(max(pair[True], ON_TIME) / max(pair[False], ON_TIME))
    without, with_ = float(np.median(p99[False])), float(np.median(p99[True]))
    ratio = max(with_, ON_TIME) / max(without, ON_TIME)
    print(_side("without", p99[False]))
    print(_side("with", p99[True]))
    print(
        f"   with / without (p99 floored at {ON_TIME * 1e6:g} µs): ratio of the medians "
        f"{ratio:.2f}, median of the side-by-side "
        f"ratios {np.median(pairs):.2f} ({', '.join(f'{r:.2f}' for r in pairs)}); goal ≤ 1.1 "
        f"[{'met' if ratio <= 1.1 else 'MISSED'}]; load average now {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
