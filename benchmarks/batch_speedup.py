"""Batch speed-up: one B = 64 IFDL run against 64 separate B = 1 runs, same process.

Prints the wall time of each and their ratio; the goal is a ratio of at least 20.
Run with ``make bench``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "methods"))

from test_methods_batch import damper_batch_config

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual

BATCH = 64
DURATION = 10.0  # s of the 000 §5.5 sine test at dt = 1 ms


def main() -> None:
    config = damper_batch_config(BATCH, DURATION)
    test = prepare(config, Path("."))
    t0 = time.perf_counter()
    batched = run_virtual(test.method, test.n_steps)
    t_batch = time.perf_counter() - t0

    t0 = time.perf_counter()
    worst = 0.0
    for b in range(BATCH):
        single = dict(config)
        single["specimen"] = {
            k: (v[b] if isinstance(v, list) else v) for k, v in config["specimen"].items()
        }
        one = prepare(single, Path("."))
        result = run_virtual(one.method, one.n_steps)
        diff = np.max(np.abs(result["slab_displacement"][0] - batched["slab_displacement"][b]))
        worst = max(worst, float(diff))
    t_single = time.perf_counter() - t0
    steps = test.n_steps
    print(f"IFDL SDOF sine, {steps} steps of 1 ms, {BATCH} damper parameter sets")
    print(f"  one batched run (B = {BATCH}):   {t_batch:8.2f} s")
    print(f"  {BATCH} separate runs (B = 1): {t_single:8.2f} s")
    print(f"  speed-up: {t_single / t_batch:.1f}x  (goal: >= 20x)")
    print(f"  largest difference in slab displacement: {worst:.2e} m")


if __name__ == "__main__":
    main()
