"""OpenSees site speed: ``hybridlab site serve`` against the native elastic element.

The 2-DOF shear frame of ``examples/opensees/shear_frame.py`` (Newmark's average
acceleration, Newton iterations, El Centro 1940 NS, 3000 steps of 10 ms) is analysed in
openseespy twice in one run, side by side: with its first story a native elastic
``zeroLength`` element of 2.0e6 N/m (the baseline), and with it a ``genericClient``
element served by ``hybridlab site serve examples/site_linear_spring.toml`` in its own
process over loopback TCP. Each analysis is timed from the first ``analyze`` to the last
(the model built and connected before); a rate is the best of ``--repeat`` runs, with the
median and the spread beside it (the machine may be shared: interference only slows a run
down), and the load average. The script also prints the messages the site answered per
step, from its counters, and the CPU per step of the site (its process, user and system,
from the moment it serves to its exit) and of the served analysis: the element and its
site take turns, so a step takes at least both, and their sum bounds the rate of a machine
where no wake-up waits for a core.

With ``--cpu N`` the analysis and the site are both pinned to CPU ``N`` (``taskset``),
the native analysis too: the element and its site take turns, one always waiting for the
other, so one core serves both and each message wakes its reader on the core it runs on
(on a virtual machine a wake-up across cores costs tens of microseconds).

Goal: the served frame at ≥ 2,000 steps/s (an absolute rate, printed for the best and the
median run). Prints, asserts nothing::

    python benchmarks/site_speed.py [--repeat 3] [--cpu 0]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "examples" / "site_linear_spring.toml"
FRAME = ROOT / "examples" / "opensees" / "shear_frame.py"
GOAL = 2000.0
"""Steps per second the served frame must reach."""


def opensees_env() -> dict[str, str]:
    """This environment with openseespy's bundled libraries on the loader path."""
    spec = importlib.util.find_spec("openseespylinux")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("openseespy is not installed (pip install '.[opensees]')")
    lib = Path(next(iter(spec.submodule_search_locations))) / "lib"
    path = os.environ.get("LD_LIBRARY_PATH", "")
    return {**os.environ, "LD_LIBRARY_PATH": f"{lib}{os.pathsep}{path}" if path else str(lib)}


def child(record: Path, port: int | None) -> None:
    """In openseespy's environment: one analysis of 3000 steps; prints its seconds, wall
    and CPU (user and system)."""
    spec = importlib.util.spec_from_file_location("shear_frame", FRAME)
    assert spec is not None and spec.loader is not None
    frame = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(frame)
    frame.build(port, 2.0e6)
    began, cpu = time.perf_counter(), time.process_time()
    result = frame.run(record, 1.0, 30.0, 0.01, 2.0 * frame.DAMPING_RATIO * frame.first_mode(2e6))
    took, cpu = time.perf_counter() - began, time.process_time() - cpu
    print(json.dumps({"seconds": took, "cpu": cpu, "steps": int(result["time"].size - 1)}))


def pinned(cpu: int | None) -> list[str]:
    """The ``taskset`` prefix that pins a command to ``cpu`` (none without)."""
    return [] if cpu is None else ["taskset", "-c", str(cpu)]


def analyse(record: Path, port: int | None, cpu: int | None) -> tuple[float, float]:
    """Steps per second of one analysis (a subprocess in openseespy's environment) and the
    seconds of its CPU per step."""
    args = [*pinned(cpu), sys.executable, __file__, "--child", str(record)]
    if port is not None:
        args += ["--port", str(port)]
    out = subprocess.run(args, capture_output=True, text=True, env=opensees_env(), timeout=600)
    if out.returncode != 0:
        raise SystemExit(out.stderr[-2000:])
    got = json.loads(out.stdout.strip().splitlines()[-1])
    return got["steps"] / got["seconds"], got["cpu"] / got["steps"]


def served(record: Path, cpu: int | None) -> tuple[float, float, dict[str, int], float]:
    """Steps per second with the first story served and the analysis' CPU per step (s);
    the site's counters; the seconds of CPU (user and system) its process used from the
    moment it serves to its exit."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": str(ROOT / "src")}
    cmd = [*pinned(cpu), sys.executable, "-m", "hybridlab.cli", "site", "serve", str(SITE)]
    proc = subprocess.Popen(
        [*cmd, "--port", "0", "--once"], stdout=subprocess.PIPE, text=True, env=env
    )
    assert proc.stdout is not None
    port = int(re.findall(r"127\.0\.0\.1:(\d+)", proc.stdout.readline())[-1])
    started = cpu_seconds(proc.pid)
    try:
        rate, element_cpu = analyse(record, port, cpu)
        out = proc.stdout.read()  # to its exit, then reaped here for its resource usage
        _, _, usage = os.wait4(proc.pid, 0)
        proc.returncode = 0
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=10)
    used = usage.ru_utime + usage.ru_stime - started
    return rate, element_cpu, json.loads(out.strip().splitlines()[-1]), used


def cpu_seconds(pid: int) -> float:
    """User and system CPU of process ``pid`` so far (s; ``/proc/PID/stat``, in ticks)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cpu", type=int, help="pin the analyses and the site to this CPU")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--port", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        child(args.child, args.port)
        return
    from hybridlab.signals.records import records_folder

    record = records_folder() / "elcentro_1940_ns_peknold.AT2"
    if not record.is_file():
        raise SystemExit(f"{record}: the El Centro record is needed (hybridlab records)")
    where = "unpinned" if args.cpu is None else f"all pinned to CPU {args.cpu}"
    print(f"load average at start: {os.getloadavg()[0]:.2f}; {where}")
    native, site, site_cpu, element_cpu, counts = [], [], [], [], {}
    for _ in range(args.repeat):  # interleaved: both see the same minutes of load
        native.append(analyse(record, None, args.cpu)[0])
        rate, element, counts, seconds = served(record, args.cpu)
        site.append(rate)
        element_cpu.append(element)
        site_cpu.append(seconds / max(counts.get("commits", 0), 1))
    best, median = max(site), sorted(site)[len(site) // 2]
    print(f"native elastic story: {rates(native)}")
    print(f"served story:         {rates(site)}; best {best / max(native):.3f} of native")
    steps = counts.get("commits", 0) or 1
    messages = counts.get("messages", 0) / steps
    print(f"site messages per step: {messages:.2f} ({counts})")
    # the element and its site take turns: a step needs at least the CPU of both
    per_step = middle(site_cpu) + middle(element_cpu)
    print(f"CPU per step (medians): site {middle(site_cpu) * 1e6:.0f} µs "
          f"({middle(site_cpu) / messages * 1e6:.1f} µs per message), served analysis "
          f"{middle(element_cpu) * 1e6:.0f} µs: at most {1 / per_step:,.0f} steps/s "
          "where no wake-up waits")  # fmt: skip
    print(f"goal: served ≥ {GOAL:,.0f} steps/s: best {best:,.0f} [{verdict(best)}], "
          f"median {median:,.0f} [{verdict(median)}]")  # fmt: skip
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


def rates(runs: list[float]) -> str:
    """Best, median and spread of ``runs`` (steps/s)."""
    ordered = sorted(runs)
    return (
        f"best {ordered[-1]:,.0f} steps/s, median {ordered[len(ordered) // 2]:,.0f} "
        f"(spread {ordered[0]:,.0f}–{ordered[-1]:,.0f} over {len(ordered)})"
    )


def middle(values: list[float]) -> float:
    """The median of ``values`` (the upper one of an even count)."""
    return sorted(values)[len(values) // 2]


def verdict(rate: float) -> str:
    """``met`` or ``MISSED``: ``rate`` (steps/s) against :data:`GOAL`."""
    return "met" if rate >= GOAL else "MISSED"


if __name__ == "__main__":
    main()
