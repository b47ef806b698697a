"""Figures of the truss with a proof-mass actuator (002 §3–4): the impulse-hammer test
with its inertance estimates, the inertance with and without control (002 Figs. 4, 6),
the mode shapes of the truss, and the closed-loop stability map over the two gains."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

_DPI = 110


def stability_map_figure(
    g1: ArrayLike, g2: ArrayLike, max_real: ArrayLike, gains: ArrayLike | None = None
) -> Figure:
    """Largest real part of the closed-loop poles over (g₁, g₂), S/U marked (002 Table 6)."""
    g1, g2, z = np.asarray(g1), np.asarray(g2), np.asarray(max_real)
    fig, ax = plt.subplots(figsize=(8.0, 5.0), layout="constrained")
    # blue for the (small) negative real parts, red for the positive ones, each to its end
    norm = TwoSlopeNorm(
        vmin=min(float(z.min()), -1e-9), vcenter=0.0, vmax=max(float(z.max()), 1e-9)
    )
    step1 = g1[1] - g1[0] if g1.size > 1 else 1.0
    step2 = g2[1] - g2[0] if g2.size > 1 else 1.0
    extent = (g1[0] - step1 / 2, g1[-1] + step1 / 2, g2[0] - step2 / 2, g2[-1] + step2 / 2)
    image = ax.imshow(z, origin="lower", extent=extent, cmap="RdBu_r", norm=norm, aspect="auto")
    for j, y in enumerate(g2):
        for i, x in enumerate(g1):
            ax.text(x, y, "S" if z[j, i] < 0 else "U", ha="center", va="center", fontsize=8)
    if g1.size > 1 and g2.size > 1:
        ax.contour(g1, g2, z, levels=[0.0], colors="k", linewidths=1.2)
    if gains is not None and np.any(np.asarray(gains) != 0.0):
        at = np.asarray(gains, dtype=float)
        ax.plot(at[0], at[1], marker="*", ms=14, color="gold", mec="k", label="gains of the test")
        ax.legend(loc="lower right", fontsize=8)
    fig.colorbar(image, ax=ax, label="largest real part of the poles [1/s]")
    ax.set_xlabel("g₁ (sensor 1) [N·s/m]")
    ax.set_ylabel("g₂ (sensor 2) [N·s/m]")
    ax.set_title("closed-loop stability: S stable, U unstable (black: boundary)")
    return fig


def plot_stability_map(
    g1: ArrayLike, g2: ArrayLike, max_real: ArrayLike, path: Path, gains: ArrayLike | None = None
) -> Path:
    """Write :func:`stability_map_figure` to ``path`` (PNG)."""
    fig = stability_map_figure(g1, g2, max_real, gains)
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def hammer_figure(result: Result, b: int = 0) -> Figure:
    """The hammer force, the recorded accelerations, and their inertance estimates.

    The inertance is the ratio of the Fourier transforms ``A(f) / F(f)`` of the whole
    record (the force pulse is short and the response has died out, as in a hammer test),
    shown up to the frequency where the pulse's spectrum falls to 1 % of its peak.
    """
    names = [n for n in result.signals if n.startswith("acceleration_w")]
    if "hammer_force" not in result.signals or not names:
        raise DataFileError("hammer test: the result has no hammer_force and accelerations")
    t = result.time
    force = np.nan_to_num(result["hammer_force"][b])
    fig, axes = plt.subplots(3, 1, figsize=(10, 8.5), layout="constrained")
    axes[0].plot(t, force, lw=1.0)
    axes[0].set_ylabel("hammer force [N]")
    axes[0].set_xlim(0, min(t[-1], 0.05))
    axes[0].set_xlabel("time [s]")
    dt = float(t[1] - t[0])
    spectrum = np.fft.rfft(force)
    freq = np.fft.rfftfreq(force.size, dt)
    keep = (freq > 0) & (np.abs(spectrum) > 0.01 * np.abs(spectrum).max())
    top = freq[keep].max() if np.any(keep) else freq[-1]
    keep &= freq <= min(top, 120.0)
    for name in names:
        a = np.nan_to_num(result[name][b])
        axes[1].plot(t, a, lw=0.8, label=name.replace("acceleration_w", "node "))
        h = np.fft.rfft(a) / spectrum
        label = name.replace("acceleration_w", "node ")
        axes[2].semilogy(freq[keep], np.abs(h[keep]), lw=1.0, label=label)
    axes[1].set_ylabel("acceleration [m/s²]")
    axes[1].set_xlabel("time [s]")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[2].set_ylabel("inertance [m/s²/N]")
    axes[2].set_xlabel("frequency [Hz]")
    axes[2].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(
        f"impulse-hammer test, hammer at node {result.attributes.get('hammer_node', '?')}"
    )
    return fig


def result_stability_map_figure(result: Result, b: int = 0) -> Figure:
    """The stability map kept with a ``proof_mass_control`` result (its attributes)."""
    grid = result.attributes.get("stability_map")
    if not isinstance(grid, dict):
        raise DataFileError("stability map: the result keeps none (an inactive actuator)")
    return stability_map_figure(grid["g1"], grid["g2"], grid["max_real"], grid.get("gains"))


def control_frf_figure(result: Result, b: int = 0) -> Figure:
    """Inertance at each response node with and without control, from the model of the
    stored configuration (:mod:`hybridlab.analysis.truss`), with the estimate from the
    record (FFT of the acceleration over that of the hammer force)."""
    import dataclasses

    from hybridlab.analysis.truss import BAND, inertance, stored_model

    truss = stored_model(result)
    open_loop = dataclasses.replace(truss, gains=np.zeros_like(truss.gains))
    names = truss.model.dof_names
    hammer = names.index(f"w{result.attributes.get('hammer_node', '')}")
    nodes = list(result.attributes.get("response_nodes", []))
    if not nodes:
        raise DataFileError("the result names no response node ('response_nodes')")
    f_hz = np.geomspace(BAND[0], 120.0, 3000)
    force = np.nan_to_num(result["hammer_force"][b])
    spectrum = np.fft.rfft(force)
    freq = np.fft.rfftfreq(force.size, result.dt)
    keep = (freq >= BAND[0]) & (freq <= 120.0)
    m, n = truss.model.mass, truss.model.n_dof
    fig, axes = plt.subplots(
        len(nodes), 1, figsize=(10, 3.2 * len(nodes) + 0.8), sharex=True, squeeze=False,
        layout="constrained",
    )  # fmt: skip
    for ax, node in zip(axes[:, 0], nodes, strict=True):
        dof = names.index(f"w{node}")
        h = inertance(truss.state_matrix(), n, m, hammer, dof, f_hz)
        h0 = inertance(open_loop.state_matrix(), n, m, hammer, dof, f_hz)
        measured = np.fft.rfft(np.nan_to_num(result[f"acceleration_w{node}"][b])) / spectrum
        ax.semilogy(f_hz, np.abs(h0), lw=1.0, color="0.45", label="without control (model)")
        ax.semilogy(f_hz, np.abs(h), lw=1.2, color="C0", label="with control (model)")
        ax.semilogy(freq[keep], np.abs(measured[keep]), ".", ms=2.5, color="C1",
                    label="with control (record)")  # fmt: skip
        ax.set_ylabel(f"inertance, node {node}\n[m/s²/N]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1, 0].set_xscale("log")
    axes[-1, 0].set_xlabel("frequency [Hz]")
    fig.suptitle(
        f"Inertance with and without control, hammer at node {result.attributes['hammer_node']}"
    )
    return fig


def mode_shapes_figure(result: Result, b: int = 0, modes: int = 4) -> Figure:
    """The ``modes`` lowest mode shapes of the truss without the actuator (out-of-plane
    translation of each free node, mass-normalised), the actuator and sensor nodes
    marked."""
    from hybridlab.analysis.truss import stored_model
    from hybridlab.structures.modal import eigen

    truss = stored_model(result)
    frequencies, shapes = eigen(truss.structure)
    names = truss.structure.dof_names
    nodes = [int(n[1:]) for n in names]
    fig, axes = plt.subplots(modes, 1, figsize=(9, 2.1 * modes + 0.8), sharex=True,
                             layout="constrained")  # fmt: skip
    sensors = {int(names[d][1:]) for d in truss.sensor_dofs}
    actuator = int(names[truss.actuator_dof][1:])
    for i, ax in enumerate(axes):
        ax.plot(
            nodes, shapes[:, i], "-o", ms=4, lw=1.0, label=f"mode {i + 1}, {frequencies[i]:.3g} Hz"
        )
        ax.plot(actuator, shapes[nodes.index(actuator), i], "s", ms=10, mfc="none", mec="C3",
                label="actuator node")  # fmt: skip
        marked = sorted(sensors)
        ax.plot(marked, [shapes[nodes.index(n), i] for n in marked], "^", ms=9, mfc="none",
                mec="C2", label="sensor nodes")  # fmt: skip
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_ylabel("w [kg^-1/2]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1].set_xlabel("node [–]")
    fig.suptitle("Mode shapes of the truss (out-of-plane translations)")
    return fig
