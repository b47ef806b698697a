"""Figure of docs/rths.md: convergence of the actuator RTHS to the numerical frame."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "tests" / "methods"))

from test_methods_rths import ground, numerical_reference, rths_story_1  # noqa: E402


def main() -> None:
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


if __name__ == "__main__":
    main()
