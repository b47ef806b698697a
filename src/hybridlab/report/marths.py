"""Figure of multi-axial RTHS: actuator tracking and the x–θ response.

Top: the target and measured stroke of each actuator; bottom: each trial DOF (x, θ) of
the reference frame, of the numerical substructure and as estimated from the measured
strokes — over 3 s about the peak of the reference's first trial DOF. The measured stroke
recorded at sample ``k`` is the reading at ``t_{k+1}`` (docs/engine.md "The clock") and
is shifted one sample; the estimates are recorded at the tick that used them.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from hybridlab.engine.result import Result

HALF_WINDOW = 1.5
"""Seconds drawn either side of the peak."""


def _scaled(unit: str) -> tuple[float, str]:
    return (1e3, "mm") if unit == "m" else (1e3, "mrad")


def marths_figure(result: Result, b: int = 0) -> Figure:
    """The module docstring's four panels for batch member ``b``."""
    s = result.signals
    n_act = sum(1 for k in s if k.startswith("target_stroke_"))
    n_trial = min(2, sum(1 for k in s if k.startswith("trial_displacement_")))
    t = np.arange(s["target_stroke_1"].shape[1]) * result.dt
    ref = np.nan_to_num(s["reference_trial_displacement_1"][b])
    w = np.abs(t - t[np.argmax(np.abs(ref))]) <= HALF_WINDOW
    cols = max(n_act, n_trial)
    fig, axes = plt.subplots(2, cols, figsize=(5 * cols, 6), sharex=True, squeeze=False)
    for i in range(1, n_act + 1):
        ax = axes[0, i - 1]
        measured = np.concatenate(([0.0], s[f"measured_displacement_{i}"][b][:-1]))
        ax.plot(t[w], 1e3 * s[f"target_stroke_{i}"][b][w], label="target")
        ax.plot(t[w], 1e3 * measured[w], "--", label="measured")
        ax.set_title(f"actuator {i}")
        ax.set_ylabel("stroke (mm)")
        ax.legend(loc="upper right", fontsize=8)
    for j in range(1, n_trial + 1):
        ax = axes[1, j - 1]
        unit = result.units.get(f"trial_displacement_{j}", "m" if j == 1 else "rad")
        scale, label = _scaled(unit)
        name = "x" if unit == "m" else "θ"
        ax.plot(t[w], scale * s[f"reference_trial_displacement_{j}"][b][w], label="reference")
        ax.plot(t[w], scale * s[f"trial_displacement_{j}"][b][w], label="numerical")
        ax.plot(t[w], scale * s[f"estimated_displacement_{j}"][b][w], ":", label="estimate")
        ax.set_ylabel(f"{name} ({label})")
        ax.set_xlabel("t (s)")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("multi-axial RTHS: actuator tracking and the x–θ response")
    fig.tight_layout()
    return fig
