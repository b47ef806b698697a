"""Figures of docs/nonlinear_substructures.md: the interface energy under a destabilising
delay, and the example's energy balance.

Run from the repository root: ``.venv/bin/python docs/figures/make_nonlinear_figures.py``
(the El Centro record must be in the records folder, ``hybridlab records``).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures"
EXAMPLE = ROOT / "examples" / "nonlinear_shear_building_elcentro.toml"
DELAY = {"run": {"duration": "20 s"}, "specimen": {"stiffness": "200 MN/m"},
         "excitation": {"peak": "0.5 m/s^2"},
         "limits": {"actuator_stroke": "1 m", "actuator_force": "1 GN"}}  # fmt: skip


def delay_figure() -> None:
    """Story-1 drift and ``−E_F`` with and without a 25-sample actuator delay."""
    ideal = run_virtual(load_test(EXAMPLE, DELAY).method)
    late = {**DELAY, "lab": {"type": "delayed_actuator", "delay_samples": 25}}
    delayed = run_virtual(load_test(EXAMPLE, late).method)
    t = np.arange(ideal["energy_input"][0].size) * ideal.dt
    e0 = np.abs(ideal["energy_input"][0]).max()
    peak0 = np.abs(ideal["floor_displacement_1"][0]).max()
    fig, (top, energy) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, constrained_layout=True)
    top.plot(t, 1e3 * ideal["floor_displacement_1"][0], "0.5", lw=0.8, label="ideal actuator")
    top.plot(t, 1e3 * delayed["floor_displacement_1"][0], "C3", lw=0.8, label="50 ms delay")
    top.axhline(1.5e3 * peak0, color="k", ls=":", lw=0.8)
    top.axhline(-1.5e3 * peak0, color="k", ls=":", lw=0.8, label="1.5 × ideal peak")
    top.set_ylim(-4e3 * peak0, 4e3 * peak0)
    top.set_ylabel("story 1 drift [mm]")
    top.legend(loc="upper left", fontsize=8)
    energy.plot(t, -ideal["energy_interface"][0] / e0, "0.5", lw=1, label="ideal actuator")
    energy.plot(t, -delayed["energy_interface"][0] / e0, "C3", lw=1, label="50 ms delay")
    energy.axhline(0.05, color="k", ls=":", lw=0.8, label="5 % of the input energy")
    energy.set_ylim(-0.1, 1.0)
    energy.set_ylabel("energy into the structure\nfrom the interface, −E_F / E_I [-]")
    energy.set_xlabel("time [s]")
    energy.legend(loc="upper left", fontsize=8)
    top.set_title("200 MN/m specimen at story 1, El Centro NS at 0.5 m/s²")
    fig.savefig(OUT / "nonlinear_interface_energy.png", dpi=120)
    plt.close(fig)


def balance_figure() -> None:
    """The energies of the bilinear example (CR, ideal actuator)."""
    result = run_virtual(load_test(EXAMPLE).method)
    t = np.arange(result["energy_input"][0].size) * result.dt
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    names = ("input", "kinetic", "damping", "strain", "hysteretic", "interface", "balance_error")
    for name in names:
        ax.plot(t, 1e-3 * result[f"energy_{name}"][0], lw=1, label=name.replace("_", " "))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [kJ]")
    ax.set_title("10-story bilinear building, El Centro NS at 4 m/s², CR, dt = 2 ms")
    ax.legend(fontsize=8)
    fig.savefig(OUT / "nonlinear_energy_balance.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    delay_figure()
    balance_figure()
