"""Figures of a sweep's table: maps of a column over two parameters, scatter plots of two
columns, histograms of a Monte Carlo column with its mean and standard deviation.

A map over the two axes of a grid is a filled contour of the column at the grid points
(with labelled contour lines, after the K_D × C_D maps of 000 Figs. 6.4–6.7); over two
columns that do not form a grid (a Monte Carlo), a contour of the Delaunay triangulation
of the points. A member whose value is not finite is left out (a gap in the map).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure

from hybridlab.errors import HybridlabError
from hybridlab.sweep.table import SweepTable

_DPI = 110


def _column(table: SweepTable, name: str, flag: str) -> np.ndarray:
    if name not in table.frame.columns:
        known = ", ".join(str(c) for c in table.frame.columns)
        raise HybridlabError(f"{flag} {name}: no such column; the table has {known}")
    values = table.frame[name].to_numpy()
    if values.dtype.kind not in "fiu":
        raise HybridlabError(f"{flag} {name}: not a numeric column")
    return values.astype(float)


def map_figure(table: SweepTable, x: str, y: str, z: str) -> Figure:
    """Contour map of column ``z`` over ``x`` and ``y``.

    On the two axes of a grid the map is drawn on the grid itself; any other parameter
    of the table must have one value (else the map would mix members).

    Raises
    ------
    HybridlabError
        For an unknown or non-numeric column, or a grid with other varying parameters.
    """
    xs, ys, zs = _column(table, x, "--x"), _column(table, y, "--y"), _column(table, z, "--z")
    fig, ax = plt.subplots(figsize=(7.0, 5.4))
    on_grid = table.kind == "grid" and x in table.parameters and y in table.parameters
    filled: ContourSet
    lines: ContourSet
    if on_grid:
        others = [p for p in table.parameters if p not in (x, y)]
        varying = [p for p in others if table.frame[p].nunique() > 1]
        if varying:
            raise HybridlabError(
                f"--x {x} --y {y}: the grid also varies {', '.join(varying)}; expected a grid "
                "over the two parameters of the map"
            )
        grid = table.frame.pivot_table(index=y, columns=x, values=z, aggfunc="first")
        gx, gy = np.meshgrid(grid.columns.to_numpy(float), grid.index.to_numpy(float))
        values = np.ma.masked_invalid(grid.to_numpy(float))
        filled = ax.contourf(gx, gy, values, levels=16, cmap="viridis")
        labelled = np.asarray(filled.levels)[::3]
        lines = ax.contour(gx, gy, values, levels=labelled, colors="k", linewidths=0.6)
        ax.plot(gx.ravel(), gy.ravel(), ".", color="w", markersize=1.5, alpha=0.6)
    else:
        good = np.isfinite(xs) & np.isfinite(ys) & np.isfinite(zs)
        if good.sum() < 3:
            raise HybridlabError(f"--z {z}: fewer than three members with finite values")
        filled = ax.tricontourf(xs[good], ys[good], zs[good], levels=16, cmap="viridis")
        labelled = np.asarray(filled.levels)[::3]
        lines = ax.tricontour(
            xs[good], ys[good], zs[good], levels=labelled, colors="k", linewidths=0.6
        )
    ax.clabel(lines, fontsize=7, fmt="%.3g")
    fig.colorbar(filled, ax=ax, label=table.label(z))
    ax.set_xlabel(table.label(x))
    ax.set_ylabel(table.label(y))
    ax.set_title(f"{z} over {x} and {y} ({len(table.frame)} members)", fontsize=10)
    fig.tight_layout()
    return fig


def scatter_figure(table: SweepTable, x: str, y: str, colour: str | None = None) -> Figure:
    """Scatter plot of column ``y`` against ``x``, coloured by ``colour`` when given
    (e.g. peak isolation displacement against peak absolute acceleration, 001 Figs. 12–17).
    """
    xs, ys = _column(table, x, "--x"), _column(table, y, "--y")
    fig, ax = plt.subplots(figsize=(7.0, 5.4))
    if colour is None:
        ax.plot(xs, ys, ".", markersize=4, alpha=0.7)
    else:
        points = ax.scatter(xs, ys, c=_column(table, colour, "--z"), s=10, cmap="viridis")
        fig.colorbar(points, ax=ax, label=table.label(colour))
    ax.set_xlabel(table.label(x))
    ax.set_ylabel(table.label(y))
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{y} against {x} ({len(table.frame)} members)", fontsize=10)
    fig.tight_layout()
    return fig


@dataclass(frozen=True)
class Statistics:
    """Sample statistics of a column over its finite values."""

    mean: float
    std: float
    """Sample standard deviation (``ddof = 1``)."""
    count: int
    """Finite values."""
    members: int


def statistics(values: np.ndarray) -> Statistics:
    """Mean and sample standard deviation of the finite ``values``."""
    finite = values[np.isfinite(values)]
    std = float(np.std(finite, ddof=1)) if finite.size > 1 else float("nan")
    mean = float(np.mean(finite)) if finite.size else float("nan")
    return Statistics(mean, std, int(finite.size), int(values.size))


def histogram_figure(table: SweepTable, column: str, bins: int = 40) -> tuple[Figure, Statistics]:
    """Histogram of ``column`` with its mean and mean ± one standard deviation marked."""
    values = _column(table, column, "--hist")
    stats = statistics(values)
    if stats.count == 0:
        raise HybridlabError(f"--hist {column}: no member has a finite value")
    unit = table.units.get(column, "")
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    ax.hist(values[np.isfinite(values)], bins=bins, color="tab:blue", alpha=0.75)
    label = f"mean {stats.mean:.4g} {unit}"
    ax.axvline(stats.mean, color="k", label=label)
    for side in (-1, 1):
        ax.axvline(
            stats.mean + side * stats.std,
            color="k",
            linestyle="--",
            label=f"± std {stats.std:.4g} {unit}" if side > 0 else None,
        )
    ax.set_xlabel(table.label(column))
    ax.set_ylabel("members")
    shown = f"{stats.count} of {stats.members} members" if stats.count < stats.members else ""
    ax.set_title(f"{column}, {shown or f'{stats.members} members'}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig, stats


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG (folders created) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path
