"""Figures of the truss with a proof-mass actuator (002 §3–4): the impulse-hammer test
with its inertance estimates, and the closed-loop stability map over the two gains."""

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
        ax.plot(*gains, marker="*", ms=14, color="gold", mec="k", label="gains of the test")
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


def plot_hammer(result: Result, path: Path, b: int = 0) -> Path:
    """Write :func:`hammer_figure` to ``path`` (PNG)."""
    fig = hammer_figure(result, b)
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def plot_result_stability_map(result: Result, path: Path, b: int = 0) -> Path:
    """The stability map kept with a ``proof_mass_control`` result (its attributes)."""
    grid = result.attributes.get("stability_map")
    if not isinstance(grid, dict):
        raise DataFileError("stability map: the result keeps none (an inactive actuator)")
    return plot_stability_map(grid["g1"], grid["g2"], grid["max_real"], path, grid.get("gains"))
