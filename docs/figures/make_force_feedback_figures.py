"""Figures of docs/force_feedback.md and docs/viv_postprocessing.md.

- desired against achieved response of the reference loop (004 Fig. 6);
- the damping error against the modified frequency (004 Fig. 7), with the lead of Eq. (32)
  and without the cylinder's mass;
- A/D and the frequency ratio against the nominal reduced velocity for ζ = 0.01, 0.02 and
  0.05, free vibration against the wake oscillator through the rig (004 Fig. 13).

Run from the repository root: ``.venv/bin/python docs/figures/make_force_feedback_figures.py``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.analysis.damping_error import model_damping_error
from hybridlab.analysis.viv import viv_coefficients
from hybridlab.config import prepare
from hybridlab.control.virtual_dynamics import (
    DesiredSystem,
    LoopShapingDesign,
    VirtualDynamicsController,
    discrete_closed_loop,
    modified_frequency,
)
from hybridlab.engine.executor import run_virtual
from hybridlab.plants.linear_drive import REFERENCE_DRIVE, REFERENCE_RIG, LinearDrivePlant

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures"
DT = 1e-3
OMEGA_F = 2 * np.pi * 33
VOLUME = np.pi / 4 * 0.0762**2 * 0.6
PLANT = LinearDrivePlant(REFERENCE_DRIVE, REFERENCE_RIG, 1 / 180, OMEGA_F)


def design(zeta: float, wn: float, lead: float | None = None, mc: float | None = None):
    desired = DesiredSystem.from_viv(4, zeta, wn, VOLUME)
    m_c = REFERENCE_RIG.cylinder_mass if mc is None else mc
    plant = replace(PLANT, rig=replace(REFERENCE_RIG, cylinder_mass=m_c))
    return plant, LoopShapingDesign(desired, OMEGA_F, m_c, lead=lead)


def response_figure() -> None:
    w = np.linspace(1.0, 10.0, 901)
    fig, (ax_m, ax_p, ax_d) = plt.subplots(
        3, 1, figsize=(7, 7), sharex=True, constrained_layout=True
    )
    for zeta, color in ((0.05, "C0"), (0.01, "C1")):
        plant, d = design(zeta, 5.0)
        loop = discrete_closed_loop(plant.discrete(DT), VirtualDynamicsController(d, DT))
        h = loop.response(w) * d.desired.stiffness
        s = d.desired.response(w) * d.desired.stiffness
        ax_m.semilogy(w, np.abs(s), color=color, ls="--", lw=1)
        ax_m.semilogy(w, np.abs(h), color=color, label=f"ζ_c = {zeta}")
        ax_p.plot(w, np.degrees(np.unwrap(np.angle(s))), color=color, ls="--", lw=1)
        ax_p.plot(w, np.degrees(np.unwrap(np.angle(h))), color=color)
        ax_d.plot(w, np.degrees(np.angle(h / s)), color=color, label=f"ζ_c = {zeta}")
    ax_m.set_ylabel("|y/F_w| · K")
    ax_m.legend(loc="upper right", fontsize=8, title="solid: achieved, dashed: desired")
    ax_p.set_ylabel("phase [deg]")
    ax_d.set_ylabel("achieved − desired [deg]")
    ax_d.set_xlabel("ω [rad/s]")
    ax_d.axhline(0.0, color="0.5", lw=0.8)
    ax_m.set_title("m* = 4, ω_n = 5 rad/s: sampled loop against Eq. (23)")
    fig.savefig(OUT / "force_feedback_response.png", dpi=110)
    plt.close(fig)


def damping_error_figure() -> None:
    w = np.linspace(2.0, 8.0, 25)
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    cases = [(0.05, 5.0, {}, "ζ_c = 0.05, ω_n = 5"), (0.01, 5.0, {}, "ζ_c = 0.01, ω_n = 5"),
             (0.0, 5.0, {}, "ζ_c = 0, ω_n = 5"), (0.01, 3.0, {}, "ζ_c = 0.01, ω_n = 3"),
             (0.01, 7.0, {}, "ζ_c = 0.01, ω_n = 7"),
             (0.01, 5.0, {"lead": 180.0}, "ω_n = 5, lead W = 180 rad/s (Eq. 32)"),
             (0.01, 5.0, {"mc": 0.0}, "ω_n = 5, M_c = 0")]  # fmt: skip
    for zeta, wn, kw, label in cases:
        plant, d = design(zeta, wn, **kw)
        err = model_damping_error(plant, d, DT, w) - zeta
        style = "--" if kw else "-"
        ax.plot(modified_frequency(w, wn), err, style, marker="o", ms=3, label=label)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("ω_mod = ω_n (1 − (ω/ω_n)²) [rad/s]")
    ax.set_ylabel("ζ_s − ζ_c")
    ax.set_title("Damping error of the reference loop, 2–8 rad/s (004 Fig. 7)")
    ax.legend(fontsize=7, loc="upper left")
    fig.savefig(OUT / "force_feedback_damping_error.png", dpi=110)
    plt.close(fig)


def sweep_figure() -> None:
    v_rn = [2.6, 3.0, 3.35, 3.7, 4.0, 4.5, 5.0, 5.5, 6.0, 6.25, 6.5, 7.1, 7.5, 8.0, 9.0, 10.3]
    fig, (ax_a, ax_f) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, constrained_layout=True)
    for zeta in (0.01, 0.02, 0.05):
        cfg = {
            "run": {"method": "force_feedback", "dt": "1 ms", "log_interval": "5 ms"},
            "virtual_dynamics": {"mass_ratio": 4, "reduced_velocity": v_rn, "damping_ratio": zeta},
            "lab": {"type": "linear_drive"},
            "specimen": {"type": "wake_oscillator", "towing_speed": "0.25 m/s"},
            "excitation": {"type": "none", "duration": "300 s"},
        }
        test = prepare(cfg, ROOT)
        result = run_virtual(test.method, config=test.config_text, record_every=test.record_every)
        c = viv_coefficients(result, 0.25)
        ax_a.plot(c["V_rn"], c["A_D"], marker="o", ms=4, label=f"ζ_c = {zeta}")
        ax_f.plot(c["V_rn"], c["omega_water_ratio"], marker="o", ms=4, label=f"ζ_c = {zeta}")
    v = np.linspace(2.6, 10.3, 50)
    ax_f.plot(v, 0.2 * v * np.sqrt(5 / 4), "k--", lw=1, label="Strouhal Ω_f/ω_a")
    ax_f.axhline(1.0, color="0.5", lw=0.8)
    ax_f.set_ylim(0.4, 2.0)
    ax_a.set_ylabel("A/D")
    ax_f.set_ylabel("ω/ω_a (ω_a: in water, C_M = 1)")
    ax_f.set_xlabel("V_rn = 2πU/(ω_n D)")
    ax_a.legend(fontsize=8)
    ax_f.legend(fontsize=8, loc="upper left")
    ax_a.set_title("Free vibration against the wake oscillator, m* = 4, through the rig")
    fig.savefig(OUT / "force_feedback_viv_sweep.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    response_figure()
    damping_error_figure()
    if "--no-sweep" not in sys.argv:
        sweep_figure()
