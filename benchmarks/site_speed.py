"""OpenSees site speed: ``hybridlab site serve`` against the native elastic element.

The 2-DOF shear frame of ``examples/opensees/shear_frame.py`` (Newmark's average
acceleration, Newton iterations, El Centro 1940 NS, 3000 steps of 10 ms) is analysed in
openseespy twice in one run, side by side: with its first story a native elastic
``zeroLength`` element of 2.0e6 N/m (the baseline), and with it a ``genericClient``
element served by ``hybridlab site serve examples/site_linear_spring.toml`` in its own
process over loopback TCP. Each analysis is timed from the first ``analyze`` to the last
(the model built and connected before); a rate is the best of ``--repeat`` runs, with the
median beside it (the machine may be shared: interference only slows a run down). The
script also prints the messages the site answered per step, from its counters.

With ``--cpu N`` the analysis and the site are both pinned to CPU ``N`` (``taskset``),
the native analysis too: the element and its site take turns, one always waiting for the
other, so one core serves both and each message wakes its reader on the core it runs on
(on a virtual machine a wake-up across cores costs tens of microseconds).

Goal: the served frame at ≥ 2,000 steps/s. Prints, asserts nothing::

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
    """In openseespy's environment: one analysis of 3000 steps; prints its seconds."""
    spec = importlib.util.spec_from_file_location("shear_frame", FRAME)
    assert spec is not None and spec.loader is not None
    frame = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(frame)
    frame.build(port, 2.0e6)
    began = time.perf_counter()
    result = frame.run(record, 1.0, 30.0, 0.01, 2.0 * frame.DAMPING_RATIO * frame.first_mode(2e6))
    took = time.perf_counter() - began
    print(json.dumps({"seconds": took, "steps": int(result["time"].size - 1)}))


def pinned(cpu: int | None) -> list[str]:
    """The ``taskset`` prefix that pins a command to ``cpu`` (none without)."""
    return [] if cpu is None else ["taskset", "-c", str(cpu)]


def analyse(record: Path, port: int | None, cpu: int | None) -> float:
    """Steps per second of one analysis (a subprocess in openseespy's environment)."""
    args = [*pinned(cpu), sys.executable, __file__, "--child", str(record)]
    if port is not None:
        args += ["--port", str(port)]
    out = subprocess.run(args, capture_output=True, text=True, env=opensees_env(), timeout=600)
    if out.returncode != 0:
        raise SystemExit(out.stderr[-2000:])
    got = json.loads(out.stdout.strip().splitlines()[-1])
    return got["steps"] / got["seconds"]


def served(record: Path, cpu: int | None) -> tuple[float, dict[str, int]]:
    """Steps per second with the first story served; the site's counters."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": str(ROOT / "src")}
    cmd = [*pinned(cpu), sys.executable, "-m", "hybridlab.cli", "site", "serve", str(SITE)]
    proc = subprocess.Popen(
        [*cmd, "--port", "0", "--once"], stdout=subprocess.PIPE, text=True, env=env
    )
    assert proc.stdout is not None
    port = int(re.findall(r"127\.0\.0\.1:(\d+)", proc.stdout.readline())[-1])
    try:
        rate = analyse(record, port, cpu)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=10)
    return rate, json.loads(out.strip().splitlines()[-1])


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
    native, site, counts = [], [], {}
    for _ in range(args.repeat):  # interleaved: both see the same minutes of load
        native.append(analyse(record, None, args.cpu))
        rate, counts = served(record, args.cpu)
        site.append(rate)
    native.sort()
    site.sort()
    best, median = site[-1], site[len(site) // 2]
    print(f"native elastic story: best {native[-1]:,.0f} steps/s, median "
          f"{native[len(native) // 2]:,.0f}")  # fmt: skip
    print(f"served story:         best {best:,.0f} steps/s, median {median:,.0f} "
          f"({best / native[-1]:.3f} of native)")  # fmt: skip
    steps = counts.get("commits", 0) or 1
    print(f"site messages per step: {counts.get('messages', 0) / steps:.2f} ({counts})")
    verdict = "met" if best >= GOAL else "MISSED"
    print(f"goal: served ≥ {GOAL:,.0f} steps/s [{verdict}]")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
