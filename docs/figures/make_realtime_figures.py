"""Figure of docs/engine.md "Real time": the executor's lateness next to the machine's floor.

Run from the repository root: ``.venv/bin/python docs/figures/make_realtime_figures.py``
(it runs ``benchmarks/realtime_jitter.py``'s two loops for 10 s each at 2048 Hz).
"""

from __future__ import annotations

import gc
import os
import time
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.realtime import run_realtime, wait_until

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures"
RATE = 2048.0
SECONDS = 10.0
SPIN_NS = 200_000


def floor_lateness() -> np.ndarray:
    """Lateness (s) of a loop that only paces itself (the benchmark's floor)."""
    dt_ns = round(1e9 / RATE)
    n = round(SECONDS * RATE)
    lateness = np.zeros(n)
    gc.disable()
    start = time.perf_counter_ns()
    for k in range(n):
        deadline = start + k * dt_ns
        lateness[k] = (wait_until(deadline, SPIN_NS) - deadline) * 1e-9
    gc.enable()
    return lateness


def main() -> None:
    config = tomllib.loads((ROOT / "examples" / "ifdl_sdof_sine_lab.toml").read_text())
    config["run"]["dt"] = f"{1e3 / RATE!r} ms"
    config["excitation"]["duration"] = f"{SECONDS} s"
    config.pop("limits", None)
    result = run_realtime(prepare(config, ROOT / "examples").method)
    floor = floor_lateness()
    ticks = result.tick_timing
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    bins = np.logspace(-8, -1.5, 80)
    for series, label in ((floor, "floor: pacing only"), (ticks["lateness"], "executor")):
        a.hist(np.maximum(series, 1e-8), bins=bins, histtype="step", lw=1.5,
               label=f"{label}, p99 {np.percentile(series, 99) * 1e6:.0f} µs")  # fmt: skip
    a.axvline(1.0 / RATE, color="k", ls="--", lw=0.8, label="dt")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("lateness of the tick's start [s]")
    a.set_ylabel("ticks")
    a.set_title(f"{RATE:g} Hz, {SECONDS:g} s; load average {os.getloadavg()[0]:.1f}")
    a.legend(fontsize=8)
    for name, color in (("compute", "C2"), ("exchange", "C3")):
        p99 = np.percentile(ticks[name], 99) * 1e6
        b.hist(ticks[name] * 1e6, bins=np.logspace(0, 4, 80), histtype="step", color=color,
               lw=1.5, label=f"{name}, p99 {p99:.1f} µs")  # fmt: skip
    b.set_xscale("log")
    b.set_yscale("log")
    b.set_xlabel("per tick [µs]")
    b.set_title("the IFDL shaker-lab tick and its exchange")
    b.legend(fontsize=8)
    fig.savefig(OUT / "realtime_lateness.png", dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
