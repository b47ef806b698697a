"""Monte Carlo of the RTHS benchmark problem: 20 draws × 4 cases as four batched runs.

The uncertain parameters of the benchmark's definition (``rths_benchmark.md`` "Control
plant") are drawn here with ``numpy.random.default_rng(SEED)``: the specimen stiffness
``k_e`` (the damping ``c_e`` and ``K_n`` follow it), the servo-valve ``β1``, ``β2`` and the
actuator pole ``a3``. Each case is one batched run of its 20 members (the draws given to
``load_test`` as lists); the script prints the mean and standard deviation of J1–J9 and of
the peak actuator force per case, the wall time of the four batched runs including the
criteria (the first compilation timed on its own, before), and the same Monte Carlo run
member by member for comparison, checking that both give the same criteria.

Usage: ``python benchmarks/rths_montecarlo.py [--compensator benchmark|feedforward]
[--draws N]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hybridlab.analysis.rths import rths_benchmark_criteria
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "rths_benchmark_case1.toml"
SEED = 2020
CAPACITY = 8900.0  # N
COMPENSATORS = {
    "benchmark": {"type": "benchmark"},
    "feedforward": {
        "type": "derivative_feedforward",
        "delay": "10.4 ms",
        "feedback": True,
        "kp": 2.0,
        "ki": 95.0,
    },
}


def draws(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` draws of the uncertain parameters (SI; the benchmark's nominal ± σ)."""
    return {
        "ke": rng.normal(1.19e6, 5e4, n),
        "beta1": rng.normal(425.0, 3.3, n),
        "beta2": rng.normal(9.9976e4, 3.3e3, n),
        "a3": rng.normal(3.3, 1.3, n),
    }


def overrides(case: int, values: dict[str, np.ndarray], compensator: dict) -> dict:
    """``load_test`` overrides for ``case`` with one member per draw (lists) or one."""

    def listed(x: np.ndarray, unit: str = "") -> list | str | float:
        items = [f"{float(v)!r} {unit}" if unit else float(v) for v in np.atleast_1d(x)]
        return items if np.ndim(x) else items[0]

    return {
        "structure": {"case": case},
        "specimen": {"stiffness": listed(values["ke"], "N/m")},
        "lab": {k: listed(values[k]) for k in ("beta1", "beta2", "a3")},
        "compensator": compensator,
    }


def evaluate(case: int, values: dict[str, np.ndarray], compensator: dict) -> dict:
    """One run (batched when ``values`` are arrays): J1–J9 and the peak force per member."""
    test = load_test(EXAMPLE, overrides(case, values, compensator))
    result = run_virtual(test.method)
    out = rths_benchmark_criteria(result)
    out["peak_force"] = np.max(np.abs(result["specimen_force"]), axis=1)
    y1 = result["floor_displacement_1"]
    out["end_ratio"] = np.max(np.abs(y1[:, -4096:]), axis=1) / np.max(np.abs(y1), axis=1)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compensator", choices=tuple(COMPENSATORS), default="feedforward")
    parser.add_argument("--draws", type=int, default=20)
    args = parser.parse_args()
    compensator = COMPENSATORS[args.compensator]
    rng = np.random.default_rng(SEED)
    sample = {case: draws(args.draws, rng) for case in (1, 2, 3, 4)}

    t0 = time.perf_counter()
    evaluate(1, {k: v[:1] for k, v in sample[1].items()}, compensator)
    t_first = time.perf_counter() - t0

    t0 = time.perf_counter()
    batched = {case: evaluate(case, sample[case], compensator) for case in (1, 2, 3, 4)}
    t_batch = time.perf_counter() - t0

    t0 = time.perf_counter()
    worst = 0.0
    for case in (1, 2, 3, 4):
        for m in range(args.draws):
            one = evaluate(case, {k: v[m] for k, v in sample[case].items()}, compensator)
            worst = max(worst, abs(float(one["J2"][0]) - float(batched[case]["J2"][m])))
    t_single = time.perf_counter() - t0

    keys = [f"J{i}" for i in range(1, 10)] + ["peak_force"]
    print(
        f"RTHS benchmark Monte Carlo, El Centro at 40 %, compensator {args.compensator}, "
        f"{args.draws} draws per case (seed {SEED}): mean ± std"
    )
    print("case " + " ".join(f"{k:>17}" for k in keys))
    for case, values in batched.items():
        cells = [f"{np.mean(values[k]):8.3g} ± {np.std(values[k], ddof=1):<6.2g}" for k in keys]
        print(f"{case:>4} " + " ".join(cells))
        over = int(np.sum(values["peak_force"] >= CAPACITY))
        print(
            f"     peak force {np.max(values['peak_force']):.0f} N (capacity {CAPACITY:.0f} N, "
            f"{over} members over); largest end/peak ratio {np.max(values['end_ratio']):.2e}"
        )
    print(f"first compilation and one member:       {t_first:8.2f} s")
    print(f"four batched runs with the criteria:    {t_batch:8.2f} s  (goal: < 30 s)")
    print(f"the same {4 * args.draws} members one by one:      {t_single:8.2f} s")
    print(f"speed-up: {t_single / t_batch:.1f}x; largest J2 difference: {worst:.1e} %")


if __name__ == "__main__":
    main()
