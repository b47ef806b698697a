"""Figures of docs/fe_truss.md and docs/proof_mass_control.md (seed 002), from the
stand-in truss of ``examples/truss_standin.toml`` and its two variants.

Run it with the project's interpreter (from any directory)::

    .venv/bin/python docs/figures/make_truss_figures.py

It writes ``truss_*.png`` next to this file and prints the tables quoted in the pages
(frequencies of the full and the Guyan-reduced model, the dead mass at each node, the
absorber tuning, the peak inertances and the stability map).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.control.output_feedback import closed_loop_matrix, free_response
from hybridlab.methods.proof_mass_control import load_truss
from hybridlab.plants.proof_mass import LOWEST_TUNING_HZ, PROOF_MASS_002, ProofMassActuator
from hybridlab.report.truss import plot_stability_map
from hybridlab.structures.frequency_response import inertance
from hybridlab.structures.modal import eigen
from hybridlab.structures.reduction import guyan, point_mass_frequencies

HERE = Path(__file__).parent
EXAMPLES = HERE.parents[1] / "examples"


def modes_figure() -> None:
    truss = load_truss(EXAMPLES / "truss_standin.toml")
    model = truss.grillage
    k, m = model.matrices()
    full, modes = eigen(m, k)
    full, modes = full[:14], modes[:, :14]
    r = guyan(k, m, model.translation_dofs)
    reduced, _ = eigen(r.mass, r.stiffness)
    print("mode  full 42-DOF [Hz]  Guyan 14-DOF [Hz]  difference")
    for i, (a, b) in enumerate(zip(full, reduced, strict=True), 1):
        print(f"{i:4d}  {a:16.3f}  {b:17.3f}  {100 * (b / a - 1):+9.3f} %")
    swept = point_mass_frequencies(r.stiffness, r.mass, np.arange(14), 0.725)
    print("dead mass 0.725 kg at node j: first five frequencies [Hz]")
    for j in (8, 2, 3, 4, 5, 6, 7, 10):
        print(f"  node {j:2d}: " + "  ".join(f"{f:6.2f}" for f in swept[j - 1, :5]))
    x, y = model.nodes.T
    fig, axes = plt.subplots(3, 2, figsize=(11, 6.2), layout="constrained")
    w = modes[model.translation_dofs]
    free = np.array(model.free_nodes) - 1
    for i, ax in enumerate(axes.flat):
        for a, b, _ in model.elements:
            ax.plot(x[[a - 1, b - 1]], y[[a - 1, b - 1]], color="0.8", lw=1.0)
        shape = np.zeros(model.n_nodes)
        shape[free] = w[:, i] / np.max(np.abs(w[:, i]))
        sc = ax.scatter(x, y, c=shape, cmap="RdBu_r", vmin=-1, vmax=1, s=90, edgecolor="k")
        for node in range(model.n_nodes):
            ax.annotate(str(node + 1), (x[node], y[node]), xytext=(0, 7),
                        textcoords="offset points", ha="center", fontsize=7)  # fmt: skip
        ax.plot(x[list(np.array(model.clamped) - 1)], y[list(np.array(model.clamped) - 1)],
                "ks", ms=9)  # fmt: skip
        ax.set_title(f"mode {i + 1}: {full[i]:.2f} Hz (Guyan {reduced[i]:.2f} Hz)", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.3, 3.8)
        ax.set_ylim(-0.3, 0.8)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.colorbar(sc, ax=axes, label="out-of-plane translation w (scaled to ±1)", shrink=0.7)
    fig.suptitle("stand-in truss: the six lowest modes (squares: clamped nodes 15, 16)")
    fig.savefig(HERE / "truss_mode_shapes.png", dpi=110)
    plt.close(fig)


def inertance_figure() -> None:
    cases = {
        "inactive actuator (dead mass)": "truss_standin.toml",
        "passive absorber, Eq. (5) on mode 4": "truss_passive_absorber.toml",
        "absorber + velocity feedback": "truss_active_feedback.toml",
    }
    f = np.linspace(0.3, 60.0, 6000)
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.5), layout="constrained", sharex=True)
    f4 = None
    for label, name in cases.items():
        truss = load_truss(EXAMPLES / name)
        if f4 is None:
            f4 = eigen(truss.structure)[0][3]
        m = truss.model
        n = m.n_dof
        d = m.damping - np.outer(truss.actuator_input, truss.gains @ truss.output_matrix)
        force = np.zeros(n)
        force[m.dof_names.index("w8")] = 1.0
        a = np.abs(inertance(m.mass, d, m.stiffness, force, f))
        band = (f > 0.8 * f4) & (f < 1.2 * f4)
        for ax, node in zip(axes, (8, 1), strict=True):
            response = a[:, m.dof_names.index(f"w{node}")]
            ax.semilogy(f, response, lw=1.1, label=label)
            print(f"{label:38s} node 8 -> {node}: peak in 0.8-1.2 f4 {response[band].max():.4f}")
    for ax, node in zip(axes, (8, 1), strict=True):
        ax.axvspan(0.8 * f4, 1.2 * f4, color="0.92")
        ax.set_ylabel(f"|inertance| 8 → {node} [m/s²/N]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[0].set_title("point (node 8) and transfer (8 → 1) inertance; grey: 0.8–1.2 f₄")
    axes[1].set_xlabel("frequency [Hz]")
    fig.savefig(HERE / "truss_inertance.png", dpi=110)
    plt.close(fig)


def stability_figures() -> None:
    truss = load_truss(EXAMPLES / "truss_active_feedback.toml")
    grid = truss.map()
    plot_stability_map(grid.g1, grid.g2, grid.max_real, HERE / "truss_stability_map.png",
                       truss.gains)  # fmt: skip
    print("stability map (rows g2, columns g1):")
    for j, g2 in enumerate(grid.g2):
        print(f"  {g2:5.0f} " + " ".join("S" if s else "U" for s in grid.stable[j]))
    m = truss.model
    hammer = np.zeros(2 * m.n_dof)
    hammer[m.n_dof :] = np.linalg.solve(m.mass, np.eye(m.n_dof)[m.dof_names.index("w8")])
    node1 = m.dof_names.index("w1")
    fig, ax = plt.subplots(figsize=(10, 4.2), layout="constrained")
    args = (m.mass, m.damping, m.stiffness, truss.actuator_input, truss.output_matrix)
    for gains, style in (((0.0, 0.0), "-"), (tuple(truss.gains), "-"), ((5.0, -15.0), "--")):
        i = np.argmin(np.abs(grid.g1 - gains[0]))
        j = np.argmin(np.abs(grid.g2 - gains[1]))
        z = free_response(closed_loop_matrix(*args, np.array(gains)), 0.1 * hammer, 2e-3, 5000)
        ax.plot(2e-3 * np.arange(z.shape[0]), 1e3 * z[:, m.n_dof + node1], style, lw=0.8,
                label=f"g = {gains} N·s/m, max Re λ = {grid.max_real[j, i]:+.3f} 1/s")  # fmt: skip
    ax.set_xlabel("time [s]")
    ax.set_ylabel("velocity of node 1 [mm/s]")
    ax.set_title("hammer impulse 0.1 N·s at node 8, closed loop")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.savefig(HERE / "truss_hammer_time.png", dpi=110)
    plt.close(fig)


def actuator_figure() -> None:
    """The stroke per coil force of the grounded actuator (002 Fig. 5, Eq. 6)."""
    f = np.linspace(1.0, 60.0, 3000)
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(9, 5.5), layout="constrained", sharex=True)
    for tuning in (8.0, 14.4, 25.0):
        act = ProofMassActuator.tuned(PROOF_MASS_002, 0.5, tuning, 0.05)
        h = act.stroke_response(f)
        label = f"tuned to {tuning:g} Hz (k = {act.stiffness:.0f} N/m), ζ = 5 %"
        mag.semilogy(f, 1e3 * np.abs(h), label=label)
        phase.plot(f, np.degrees(np.angle(-h)), label=label)
    for ax in (mag, phase):
        ax.axvspan(0, LOWEST_TUNING_HZ, color="0.9")
    mag.text(1.5, 2e-1, "over-damped by friction\n(no tuning below 8 Hz)", fontsize=8)
    mag.set_ylabel("|stroke / coil force| [mm/N]")
    phase.set_ylabel("phase of −stroke/force [°]")
    phase.set_xlabel("frequency [Hz]")
    mag.legend(loc="upper right", fontsize=8)
    mag.set_title("proof-mass actuator with its housing held (002 Fig. 5): f_a = √(k/m)/2π")
    fig.savefig(HERE / "truss_actuator_frf.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    actuator_figure()
    modes_figure()
    inertance_figure()
    stability_figures()
