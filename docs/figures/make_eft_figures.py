"""Figures of docs/eft.md: the stability map, EFT against the shake table, the forces.

Run from the repository root: ``.venv/bin/python docs/figures/make_eft_figures.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.analysis.eft import EFTLoop, stability_map
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.plants.force_actuator import ServoHydraulics
from hybridlab.report.eft import eft_comparison_figure, eft_forces_figure

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures"


def stability_map_figure() -> None:
    loop = EFTLoop(ServoHydraulics(), 1.02 * 4590, 0.35e3, 1533e3)
    zetas = np.linspace(0.0, 0.06, 121)
    eps = np.linspace(-0.02, 0.06, 81)
    smap = stability_map(loop, zetas, eps)
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    levels = np.linspace(-3.0, 3.0, 25)
    cs = ax.contourf(100 * zetas, 100 * eps, 100 * smap.mode_damping, levels, cmap="RdBu",
                     extend="both")  # fmt: skip
    fig.colorbar(cs, label="frame-mode damping ratio in the loop [%]")
    ax.plot(100 * smap.boundary, 100 * eps, "k", lw=1.5, label="stability boundary")
    for z, name in ((0.00207, "bare (Table 1)"), (0.023, "shock absorbers"), (0.0821, "")):
        if z < 0.06:
            ax.axvline(100 * z, color="0.3", ls=":", lw=1)
            ax.text(100 * z + 0.1, -1.8, name, rotation=90, fontsize=8, va="bottom")
    ax.axhline(2.0, color="0.3", ls="--", lw=1, label="ε = +2 %")
    ax.set_xlabel("structural damping ratio ζ [%]")
    ax.set_ylabel("sustained over-compensation ε [%]")
    ax.set_title("EFT frame mode with 003's compensation (reference set, G_p = 1)")
    ax.legend(loc="upper left", fontsize=8)
    fig.savefig(OUT / "eft_stability_map.png", dpi=110)
    plt.close(fig)


def comparison_figures() -> None:
    eft = run_virtual(load_test(ROOT / "examples" / "eft_two_dampers_chirp.toml").method)
    table = run_virtual(load_test(ROOT / "examples" / "eft_table_two_dampers_chirp.toml").method)
    fig = eft_comparison_figure(eft, table)
    fig.savefig(OUT / "eft_vs_shake_table.png", dpi=110)
    plt.close(fig)
    fig = eft_forces_figure(eft)
    fig.savefig(OUT / "eft_forces.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    stability_map_figure()
    comparison_figures()
