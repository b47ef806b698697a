"""Figures of a damper stroked by a table or an actuator: the component test of an MR
damper (000 §4.3.2 Figs. 4.9–4.12, one loop per current), the PNS loading test against
its target (000 Figs. 6.17–6.22) and the shake-table RTHS of a base-isolated mass (001
Figs. 6–8: time histories, displacement–force and velocity–force hysteresis), and the
planes of 001 Figs. 12–17 that compare control laws.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from hybridlab.analysis.criteria import family, finite_length, member_quantities
from hybridlab.analysis.pns import pns_target
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

_LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}


def _member(result: Result, b: int) -> None:
    if not 0 <= b < result.batch:
        raise DataFileError(f"batch member {b}: the result has members 0 to {result.batch - 1}")


def _loop(result: Result, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stroke (cm), stroke velocity (kine) and damper force (kN) of member ``b``."""
    x, v, f = (result[n][b] for n in ("table_displacement", "table_velocity", "damper_force"))
    n = finite_length(x, v, f)
    return x[:n] * 1e2, v[:n] * 1e2, f[:n] * 1e-3


def _two_panels() -> tuple[Figure, np.ndarray]:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    axes[0].set_xlabel("stroke [cm]")
    axes[1].set_xlabel("stroke velocity [kine (cm/s)]")
    for ax in axes:
        ax.set_ylabel("damper force [kN]")
        ax.grid(alpha=0.3)
        ax.axhline(0.0, color="0.5", lw=0.5)
    return fig, axes


def component_loops_figure(result: Result, b: int = 0) -> Figure:
    """Force–displacement and force–velocity loops of every member of an MR damper
    component test, one colour per current (000 Figs. 4.9–4.12)."""
    fig, axes = _two_panels()
    for m in range(result.batch):
        x, v, f = _loop(result, m)
        current = float(np.mean(result["damper_current"][m][: x.size]))
        label = f"I = {current:.3g} A"
        axes[0].plot(x, f, lw=0.8, color=f"C{m % 10}", label=label)
        axes[1].plot(v, f, lw=0.8, color=f"C{m % 10}", label=label)
    axes[1].legend(**_LEGEND)
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("MR damper component test: loops per current")
    return fig


def pns_loops_figure(result: Result, b: int = 0) -> Figure:
    """Measured loops of member ``b`` of a PNS loading test against the PNS line
    ``K_D x + C_D ẋ`` and its realisable part of 000 Eq. (6.16) (000 Figs. 6.17–6.22)."""
    _member(result, b)
    k_d = member_quantities(result, "control_law", "stiffness", "stiffness")[b]
    c_d = member_quantities(result, "control_law", "damping", "damping", 0.0)[b]
    x, v, f = _loop(result, b)
    line = (k_d * x * 1e-2 + c_d * v * 1e-2) * 1e-3
    target = pns_target(x * 1e-2, v * 1e-2, k_d, c_d) * 1e-3
    fig, axes = _two_panels()
    for ax, a in zip(axes, (x, v), strict=True):
        ax.plot(a, f, lw=0.9, label="measured damper force")
        ax.plot(a, line, "--", lw=0.9, color="0.35", label="PNS line K_D x + C_D ẋ")
        ax.plot(a, target, ":", lw=1.2, color="C3", label="realisable target (Eq. 6.16)")
    axes[1].legend(**_LEGEND)
    axes[0].legend(fontsize=7, loc="upper right")
    frequency = _frequency(result, b)
    fig.suptitle(
        f"PNS loading test: K_D = {k_d * 1e-3:.5g} kN/m, C_D = {c_d * 1e-3:.5g} kN·s/m"
        + (f", {frequency:.3g} Hz" if frequency else "")
        + (f" (member {b})" if result.batch > 1 else "")
    )
    return fig


def _frequency(result: Result, b: int) -> float | None:
    try:
        return member_quantities(result, "loading", "frequency", "frequency")[b]
    except DataFileError:
        return None


def isolation_hysteresis_figure(result: Result, b: int = 0) -> Figure:
    """Damper force against its stroke (the table displacement) and its stroke velocity
    in a shake-table RTHS (001 Figs. 7–8)."""
    _member(result, b)
    x, v, f = _loop(result, b)
    fig, axes = _two_panels()
    axes[0].plot(x, f, lw=0.8)
    axes[1].plot(v, f, lw=0.8, color="C1")
    fig.suptitle(f"Damper hysteresis{excitation_label(result.config, result.batch, b)}")
    return fig


def excitation_label(config: str, batch: int, b: int) -> str:
    """`` — <record> ×<scale>`` of member ``b`` of ``batch`` from the ``[excitation]``
    table of the test file ``config`` (``" (member b)"`` without a record, empty for a
    single member without one)."""
    try:
        table = tomllib.loads(config).get("excitation", {})
    except tomllib.TOMLDecodeError:
        return ""
    path, scale = table.get("path"), table.get("scale", 1.0)
    path = path[b] if isinstance(path, list) else path
    scale = scale[b] if isinstance(scale, list) else scale
    if not path:
        return f" (member {b})" if batch > 1 else ""
    name = str(path).replace("\\", "/").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    return f" — {name} ×{float(scale):g}"


_HISTORIES = (
    ("absolute_acceleration", 1.0, "absolute acceleration [m/s²]"),
    ("isolation_displacement", 1e2, "isolation displacement [cm]"),
    ("damper_force", 1e-3, "damper force [kN]"),
)


def isolation_histories_figure(result: Result, b: int = 0, twin: Result | None = None) -> Figure:
    """Absolute acceleration, isolation-layer displacement and damper force against time
    (001 Fig. 6); with a ``twin`` (the numerical simulation) both runs."""
    _member(result, b)
    fig, axes = plt.subplots(3, 1, figsize=(11, 7.5), sharex=True, layout="constrained")
    for ax, (name, scale, label) in zip(axes, _HISTORIES, strict=True):
        y = result[name][b] * scale
        ax.plot(result.time, y, lw=0.9, label="RTHS")
        if twin is not None:
            c = min(b, twin.batch - 1)
            ax.plot(twin.time, twin[name][c] * scale, "--", lw=0.9, label="twin (simulation)")
            ax.legend(**_LEGEND)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    what = "RTHS against its twin" if twin is not None else "Base-isolation response"
    fig.suptitle(f"{what}{excitation_label(result.config, result.batch, b)}")
    return fig


def isolation_twin_figure(result: Result, twin: Result, b: int = 0) -> Figure:
    """:func:`isolation_histories_figure` with the twin."""
    return isolation_histories_figure(result, b, twin)


def loops_figure(result: Result, b: int = 0) -> Figure:
    """The loops of a table-stroked damper: per current for a component test, against
    the PNS target for a PNS loading test, of member ``b`` in a shake-table RTHS."""
    fam = family(result)
    if fam == "pns":
        return pns_loops_figure(result, b)
    if fam == "component_test":
        return component_loops_figure(result, b)
    return isolation_hysteresis_figure(result, b)


# ------------------------------------------------------------------ 001 Figs. 12–17


@dataclass(frozen=True)
class PlanePoint:
    """One run in the plane of 001 Figs. 12–17: its label and, per ground motion, the
    isolation displacement (cm) and absolute acceleration (m/s²), peak or RMS."""

    label: str
    displacement: np.ndarray
    acceleration: np.ndarray


def plane_figure(points: Sequence[PlanePoint], plane: str, titles: Sequence[str]) -> Figure:
    """Displacement against absolute acceleration, one marker per run and one panel per
    ground motion, the origin marked as the better corner (001 Figs. 12–17).

    Parameters
    ----------
    points
        The runs.
    plane
        ``"peak"`` (Figs. 12, 14, 16) or ``"rms"`` (Figs. 13, 15, 17).
    titles
        One title per ground motion (panel).
    """
    word = {"peak": "peak", "rms": "RMS"}[plane]
    n = len(titles)
    fig, axes = plt.subplots(
        1, n, figsize=(4.6 * n + 2.0, 4.6), layout="constrained", squeeze=False
    )
    markers = "osD^v<>ph*"
    for j, ax in enumerate(axes[0]):
        for i, p in enumerate(points):
            ax.plot(
                p.displacement[j], p.acceleration[j], ls="none", marker=markers[i % len(markers)],
                ms=8, color=f"C{i % 10}", label=p.label,
            )  # fmt: skip
        ax.plot(0.0, 0.0, marker="*", ms=14, color="gold", mec="k", ls="none", label="better")
        ax.annotate("better", (0.0, 0.0), xytext=(8, 8), textcoords="offset points")
        ax.set_xlim(left=-0.02 * max(p.displacement[j] for p in points) * 5)
        ax.set_ylim(bottom=-0.02 * max(p.acceleration[j] for p in points) * 5)
        ax.set_xlabel(f"{word} isolation displacement [cm]")
        ax.set_ylabel(f"{word} absolute acceleration [m/s²]")
        ax.set_title(titles[j], fontsize=10)
        ax.grid(alpha=0.3)
    axes[0][-1].legend(**_LEGEND)
    figures = {"peak": "12, 14, 16", "rms": "13, 15, 17"}[plane]
    fig.suptitle(
        f"{word} isolation displacement against {word} absolute acceleration (001 Figs. {figures})"
    )
    return fig
