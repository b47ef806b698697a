"""Figures of docs/rths.md and docs/compensation.md.

- ``rths_convergence.png``: convergence of the actuator RTHS to the numerical frame;
- ``rths_critical_delay.png``: the critical delay of a split SDOF, closed form against the
  growth rate of simulated free vibration, and stability returning at longer delays;
- ``rths_compensators.png``: compensators compared on the RTHS benchmark (J2 of the four
  El Centro cases, and the synchronisation subspace plot of case 1).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "methods"))

from test_methods_rths import ground, numerical_reference, rths_story_1  # noqa: E402

from hybridlab.analysis.rths import (  # noqa: E402
    critical_delay,
    rths_benchmark_criteria,
    split_sdof_growth_rates,
    stability_windows,
)
from hybridlab.config import load_test  # noqa: E402
from hybridlab.engine.executor import run_virtual  # noqa: E402

M, F, ZETA = 1000.0, 1.0, 0.02
K = M * (2 * math.pi * F) ** 2
C = 2 * ZETA * M * 2 * math.pi * F
PI = {"feedback": True, "kp": 2.0, "ki": 95.0}
COMPENSATORS = {
    "sample controller (PI + phase lead)": {"type": "benchmark"},
    "PI + model-based inverse, τ = 10.4 ms": {"type": "inverse", "delay": "10.4 ms", **PI},
    "PI + order-3 extrapolation, τ = 10.4 ms": {
        "type": "extrapolation",
        "delay": "10.4 ms",
        "order": 3,
        "node_spacing": "2 ms",
        **PI,
    },
    "PI + derivative feed-forward, τ = 10.4 ms": {
        "type": "derivative_feedforward",
        "delay": "10.4 ms",
        **PI,
    },
    "PI + adaptive (starts at 5 ms)": {"type": "adaptive", "delay": "5 ms", **PI},
}


def convergence() -> None:
    steps = np.array([8e-3, 4e-3, 2e-3, 1e-3, 0.5e-3])
    errors = []
    for dt in steps:
        ag = ground(dt)
        exact = numerical_reference(dt, ag)
        errors.append(np.max(np.abs(rths_story_1(dt, ag)[0] - exact)) / np.max(np.abs(exact)))
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.loglog(steps * 1e3, errors, "o-", label="RTHS, ideal actuator")
    ax.loglog(steps * 1e3, errors[-1] * steps / steps[-1], "k--", label="slope 1")
    ax.set_xticks(steps * 1e3, [f"{v:g}" for v in steps * 1e3])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("time step dt (ms)")
    ax.set_ylabel("peak error of story-1 displacement / peak")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(HERE / "rths_convergence.png", dpi=120)
    plt.close(fig)


def critical_delay_figure() -> None:
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for share, color in ((1.0, "C0"), (0.5, "C1"), (0.25, "C2")):
        tau_c = critical_delay(M, C, (1 - share) * K, share * K)
        dt = tau_c / 20
        tau, sigma = split_sdof_growth_rates(M, F, ZETA, share, np.arange(10, 31, 2), dt)
        a0.plot(tau / tau_c, sigma, "o", color=color, label=f"k_e/k = {share:g} (simulated)")
        a0.axvline(1.0, color="k", lw=0.8)
    a0.axhline(0.0, color="k", lw=0.5)
    a0.set_xlabel("delay τ / closed-form τ_c")
    a0.set_ylabel("growth rate σ of free vibration [1/s]")
    a0.set_title("sign change of σ at the imaginary-axis crossing")
    a0.grid(alpha=0.3)
    a0.legend(fontsize=8)
    share, dt = 0.25, 2e-3
    delays = np.arange(2, 651, 8)
    tau, sigma = split_sdof_growth_rates(M, F, ZETA, share, delays, dt, periods=30)
    for lo, hi in stability_windows(M, C, (1 - share) * K, share * K, tau[-1]):
        a1.axvspan(lo, hi, color="C2", alpha=0.15)
    a1.plot(tau, sigma, ".-", color="C2", lw=0.8, label="simulated, k_e/k = 0.25")
    a1.axhline(0.0, color="k", lw=0.5)
    a1.set_xlabel("delay τ [s]")
    a1.set_ylabel("growth rate σ [1/s]")
    a1.set_title("k_e < k_n: stability returns (shaded: closed form)")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    fig.savefig(HERE / "rths_critical_delay.png", dpi=120)
    plt.close(fig)


def compensators_figure() -> None:
    example = ROOT / "examples" / "rths_benchmark_case1.toml"
    j2, sync = {}, {}
    for label, comp in COMPENSATORS.items():
        test = load_test(example, {"structure": {"case": [1, 2, 3, 4]}, "compensator": comp})
        result = run_virtual(test.method)
        j2[label] = rths_benchmark_criteria(result)["J2"]
        d = result["target_displacement_1"][0] * 1e3
        xm = np.concatenate(([0.0], result["measured_actuator_displacement"][0][:-1])) * 1e3
        sync[label] = (d, xm)
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    width = 0.8 / len(j2)
    for i, (label, values) in enumerate(j2.items()):
        a0.bar(np.arange(4) + (i - 2) * width, values, width, label=label)
    a0.set_xticks(range(4), [f"case {c}" for c in (1, 2, 3, 4)])
    a0.set_ylim(0.0, 1.5 * max(float(np.max(v)) for v in j2.values()))
    a0.set_ylabel("J2 = 100·std(x_m − y1)/std(y1) [%]")
    a0.set_title("RTHS benchmark, El Centro at 40 %, nominal plant")
    a0.grid(axis="y", alpha=0.3)
    a0.legend(fontsize=7)
    for label in (next(iter(COMPENSATORS)), "PI + derivative feed-forward, τ = 10.4 ms"):
        d, xm = sync[label]
        a1.plot(d, xm, lw=0.5, label=label)
    span = np.max(np.abs(sync[next(iter(COMPENSATORS))][0]))
    a1.plot([-span, span], [-span, span], "k--", lw=0.8, label="perfect tracking")
    a1.set_aspect("equal")
    a1.set_xlabel("target displacement d [mm]")
    a1.set_ylabel("measured displacement x_m [mm]")
    a1.set_title("synchronisation subspace plot, case 1")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7, loc="upper left")
    fig.savefig(HERE / "rths_compensators.png", dpi=120)
    plt.close(fig)
    for label, values in j2.items():
        print(f"{label:45s} J2 = " + ", ".join(f"{v:.2f}" for v in values))


def main() -> None:
    convergence()
    critical_delay_figure()
    compensators_figure()


if __name__ == "__main__":
    main()
