"""Figure of docs/multi_axial_rths.md.

- ``marths_tracking.png``: the maRTHS nominal run (El Centro at 40 %, noise on): the
  target and measured strokes of both actuators over 3 s about the peak, and the x and θ of the
  numerical substructure and their estimates against the reference frame.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
HALF_WINDOW = 1.5  # s either side of the peak of x


def main() -> None:
    result = run_virtual(load_test(ROOT / "examples" / "marths_nominal.toml").method)
    t = np.arange(result.n_steps) * result.dt
    peak = t[np.argmax(np.abs(result["reference_trial_displacement_1"][0]))]
    w = np.abs(t - peak) <= HALF_WINDOW
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for i in (1, 2):
        ax = axes[0, i - 1]
        measured = np.concatenate(([0.0], result[f"measured_displacement_{i}"][0][:-1]))
        ax.plot(t[w], 1e3 * result[f"target_stroke_{i}"][0][w], label="target")
        ax.plot(t[w], 1e3 * measured[w], "--", label="measured")
        ax.set_title(f"actuator {i}")
        ax.set_ylabel("stroke (mm)")
        ax.legend(loc="upper right", fontsize=8)
    for j, (name, scale, unit) in enumerate((("x", 1e3, "mm"), ("θ", 1e3, "mrad")), start=1):
        ax = axes[1, j - 1]
        ax.plot(t[w], scale * result[f"reference_trial_displacement_{j}"][0][w], label="reference")
        ax.plot(t[w], scale * result[f"trial_displacement_{j}"][0][w], label="numerical")
        ax.plot(t[w], scale * result[f"estimated_displacement_{j}"][0][w], ":", label="estimate")
        ax.set_ylabel(f"{name} ({unit})")
        ax.set_xlabel("t (s)")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("maRTHS nominal run, El Centro 40 %: actuator tracking and the x–θ response")
    fig.tight_layout()
    fig.savefig(HERE / "marths_tracking.png", dpi=110)


if __name__ == "__main__":
    main()
