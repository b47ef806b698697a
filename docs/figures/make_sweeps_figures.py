"""Figures of docs/sweeps.md: the 400-point damper design map of
``examples/sweep_ifdl_grid.toml`` and the histogram of the Monte Carlo example.

Runs both sweeps with the local engine into ``out/docs-sweeps/`` (resumed when run again).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from hybridlab.sweep import maps
from hybridlab.sweep.engines import Processes
from hybridlab.sweep.runner import load_sweep, prepare_plan, run_sweep
from hybridlab.sweep.store import SweepStore
from hybridlab.sweep.table import SweepTable

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def _run(example: str) -> SweepTable:
    sweep = load_sweep(ROOT / "examples" / example)
    store = SweepStore(ROOT / "out" / "docs-sweeps" / Path(example).stem)
    engine = Processes()
    try:
        plan = prepare_plan(sweep, store, engine)
        return run_sweep(sweep, store, engine, plan).table
    finally:
        engine.close()


def main() -> None:
    grid = _run("sweep_ifdl_grid.toml")
    fig = maps.map_figure(grid, "specimen.f0_b", "specimen.c0", "E_s")
    maps.save(fig, HERE / "sweeps_ifdl_grid_map.png")
    montecarlo = _run("sweep_ifdl_montecarlo.toml")
    fig, _ = maps.histogram_figure(montecarlo, "E_s")
    maps.save(fig, HERE / "sweeps_montecarlo_histogram.png")
    plt.close("all")


if __name__ == "__main__":
    main()
