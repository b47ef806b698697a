"""Figures of force-feedback VIV tests (004): the motion and the forces of one member, and
A/D against the reduced velocity over a batch (004 Fig. 13)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError

_DPI = 110


def viv_response_figure(result: Result, b: int = 0) -> Figure:
    """Cylinder displacement and the load-cell and feedback forces of member ``b``; with a
    batch over the reduced velocity, also A/D against ``V_rn``
    (:func:`hybridlab.analysis.viv.viv_coefficients`)."""
    from hybridlab.analysis.viv import viv_coefficients

    t = result.time
    rows = 2
    coefficients = None
    if result.batch > 1:
        try:
            coefficients = viv_coefficients(result)
        except HybridlabError as err:
            raise DataFileError(f"no VIV coefficients ({err})") from None
        if "V_rn" not in coefficients:  # in air: no reduced velocity
            coefficients = None
        else:
            rows = 3
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows), constrained_layout=True)
    axes[0].plot(t, result["cylinder_displacement"][b] * 1e3, lw=0.8)
    axes[0].set_ylabel("displacement [mm]")
    axes[0].set_title(f"force-feedback test, member {b}")
    axes[1].plot(t, result["load_cell_force"][b], lw=0.8, label="load cell F_k")
    axes[1].plot(t, result["feedback_force"][b], lw=0.8, label="filtered feedback F_f")
    axes[1].set_ylabel("force [N]")
    axes[1].set_xlabel("time [s]")
    axes[1].legend(fontsize=8, loc="upper right")
    if coefficients is not None:
        axes[2].plot(coefficients["V_rn"], coefficients["A_D"], marker="o", ms=4)
        axes[2].set_xlabel("V_rn = 2πU/(ω_n D)")
        axes[2].set_ylabel("A/D")
    return fig


def plot_viv_response(result: Result, path: Path, b: int = 0) -> Path:
    """Write :func:`viv_response_figure` to ``path`` (PNG)."""
    fig = viv_response_figure(result, b)
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path
