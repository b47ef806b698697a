"""Speed of the multi-axial RTHS benchmark (maRTHS): the nominal run and 20 batched trials.

Warm timings (the kernels compiled by a first run, timed on its own): the nominal El
Centro run at 40 % (build + run + criteria), the goal < 10 s on 2 cores; the 20
perturbed trials of ``examples/marths_trials.toml`` as one batched run, the goal < 30 s,
against the same 20 trials run one by one in the same process (the baseline), with the
check that both give the same criteria. Prints the criteria's mean over the perturbed
trials, as the package reports them.

Usage: ``python benchmarks/marths_speed.py [--trials N]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hybridlab.analysis.marths import marths_criteria
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOMINAL = EXAMPLES / "marths_nominal.toml"
TRIALS = EXAMPLES / "marths_trials.toml"


def _timed(path: Path, overrides: dict) -> tuple[float, dict[str, np.ndarray]]:
    start = time.perf_counter()
    result = run_virtual(load_test(path, overrides).method)
    criteria = marths_criteria(result)
    return time.perf_counter() - start, criteria


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    args = parser.parse_args()
    first, _ = _timed(NOMINAL, {})
    print(f"first nominal run (compiles the kernels): {first:.2f} s")
    warm, nominal = _timed(NOMINAL, {})
    print(f"nominal El Centro 40 %, warm: {warm:.2f} s (goal < 10 s)")
    print(f"  J2 {nominal['J2_1'][0]:.1f} / {nominal['J2_2'][0]:.1f} %, "
          f"V {nominal['V1'][0]:.3f} / {nominal['V2'][0]:.3f} V")  # fmt: skip
    trials = list(range(1, args.trials + 1))
    _timed(TRIALS, {"lab": {"trial": trials[:2]}})  # compile the batched loop
    batched, together = _timed(TRIALS, {"lab": {"trial": trials}})
    one_by_one = 0.0
    alone = []
    for t in trials:
        seconds, c = _timed(TRIALS, {"lab": {"trial": t}})
        one_by_one += seconds
        alone.append(c)
    for key in together:
        np.testing.assert_allclose(together[key], [c[key][0] for c in alone], rtol=1e-12)
    print(
        f"{args.trials} perturbed trials batched: {batched:.2f} s (goal < 30 s); one by one "
        f"{one_by_one:.2f} s; ratio {one_by_one / batched:.2f}; same criteria"
    )
    for key in ("J1_1", "J2_1", "J3_1", "J2_2", "J5_x", "J5_theta", "J7_x", "J8_U26"):
        print(f"  mean {key} over the trials: {np.mean(together[key]):.2f}")


if __name__ == "__main__":
    main()
