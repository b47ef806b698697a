"""Figures of a run (matplotlib, PNG), labelled in the units of the seed documents.

Every figure function (:func:`time_histories_figure`, :func:`hysteresis_figure`,
:func:`fourier_spectra_figure`, :func:`shaker_figure` here, those of the test methods in
:mod:`hybridlab.report.damper`, ``.eft``, ``.rths``, ``.truss``, ``.viv``) returns the
matplotlib figure. :func:`result_figures` draws the standard figures of a result's test
method (:data:`_FIGURES`) whose signals it has, with a note for each one it skips, and
:func:`write_figures` writes them as PNGs; when no figure applies they raise. Legends sit
outside the data (right of the axes). Where a realised trace overlaps its target (relative
RMS difference below 1 %), a panel below shows the difference; a ``limit_trip`` event is
drawn as a vertical marker, with the limit of the tripped channel as horizontal lines.
The Bode figure of a frequency-response estimate is :mod:`hybridlab.report.frf`.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError
from hybridlab.report.damper import isolation_histories_figure, isolation_twin_figure, loops_figure
from hybridlab.report.eft import eft_comparison_figure, eft_forces_figure, frame_response_figure
from hybridlab.report.marths import marths_figure
from hybridlab.report.rths import (
    floor_response_figure,
    synchronisation_figure,
    tracking_error_figure,
)
from hybridlab.report.truss import (
    control_frf_figure,
    hammer_figure,
    mode_shapes_figure,
    result_stability_map_figure,
)
from hybridlab.report.viv import viv_response_figure, viv_sweep_figure
from hybridlab.signals import fourier_amplitude_spectrum
from hybridlab.units import parse_quantity

# (signal, scale to display unit, display unit)
_DISPLAY = {
    "m": (1e2, "cm"),
    "m/s": (1e2, "kine (cm/s)"),
    "m/s^2": (1e2, "gal (cm/s²)"),
    "N": (1e-3, "kN"),
    "A": (1.0, "A"),
    "V": (1.0, "V"),
}
_KIND = {"m": "length", "m/s": "velocity", "m/s^2": "acceleration", "N": "force"}
"""Quantity kind (:func:`hybridlab.units.parse_quantity`) of an SI unit."""

_LIMIT_CHANNELS = {
    "slab_stroke": "slab_displacement",
    "shaker_stroke": "shaker_relative_displacement",
    "shaker_velocity": "shaker_relative_velocity",
    "motor_force": "shaker_force",
    "actuator_stroke": "actuator_displacement",
    "actuator_force": "specimen_force",
}
"""The channel each trip limit bounds (``limits()`` of the labs in :mod:`hybridlab.plants`)."""

_TRIP_MESSAGE = re.compile(
    r"(?P<name>.+?) (?P<value>\S+) (?P<unit>\S+) exceeds the limit (?P<limit>\S+) "
    r"(?P<limit_unit>\S+?)(?: \(batch member (?P<member>\d+)\))?"
)

OVERLAP = 0.01
"""Relative RMS difference below which a realised trace overlaps its target."""

_LEGEND: dict[str, Any] = {
    "loc": "upper left",
    "bbox_to_anchor": (1.01, 1.0),
    "borderaxespad": 0.0,
}
_GREY = "0.75"
_TRIP_COLOUR = "crimson"
_DPI = 110


def _display(result: Result, name: str, b: int) -> tuple[np.ndarray, str]:
    scale, unit = _scale(result, name)
    return result[name][b] * scale, unit


def _scale(result: Result, name: str) -> tuple[float, str]:
    unit = result.units.get(name, "")
    return _DISPLAY.get(unit, (1.0, unit))


def _pairs(result: Result) -> list[tuple[str, str, str]]:
    """(title, structure signal, slab signal) for the replicated response."""
    return [
        ("displacement", "structure_displacement", "slab_displacement"),
        ("velocity", "structure_velocity", "slab_velocity"),
        ("acceleration", "structure_acceleration", "slab_acceleration"),
    ]


def _legend(ax: Axes, fontsize: float = 8) -> None:
    """A legend outside the data, right of the axes (nothing when nothing is labelled)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=fontsize, **_LEGEND)


def relative_rms_difference(target: np.ndarray, realised: np.ndarray) -> float:
    """``rms(realised − target) / rms(target)`` over the samples where both are finite."""
    ok = np.isfinite(target) & np.isfinite(realised)
    if not np.any(ok):
        return float("inf")
    ref = float(np.sqrt(np.mean(target[ok] ** 2)))
    diff = float(np.sqrt(np.mean((realised[ok] - target[ok]) ** 2)))
    return diff / ref if ref > 0.0 else (0.0 if diff == 0.0 else float("inf"))


# --------------------------------------------------------------------------- limit trips


@dataclass(frozen=True)
class Trip:
    """A ``limit_trip`` event of one batch member, as the figures draw it.

    Attributes
    ----------
    time
        Time of the trip (s).
    name
        The limit's name, e.g. ``"slab_stroke"``.
    channel
        The signal it bounds (``None`` when unknown).
    limit
        ``|channel| ≤ limit`` (SI); ``None`` when neither the message nor the resolved
        ``[limits]`` table give it.
    """

    time: float
    name: str
    channel: str | None
    limit: float | None


def _limit_from_config(result: Result, name: str, kind: str) -> float | None:
    try:
        value = tomllib.loads(result.config).get("limits", {})[name]
        return parse_quantity(value, kind, f"limits.{name}")
    except (tomllib.TOMLDecodeError, KeyError, TypeError, HybridlabError, ValueError):
        return None


def limit_trips(result: Result, b: int = 0) -> list[Trip]:
    """The ``limit_trip`` events of batch member ``b``, with the channel and limit tripped.

    The limit is read from the event message (``"slab stroke 0.601 cm exceeds the limit
    0.600 cm"``), else from the ``[limits]`` table of the resolved configuration.
    """
    trips = []
    for event in result.events:
        if event.kind != "limit_trip":
            continue
        match = _TRIP_MESSAGE.fullmatch(event.message.strip())
        if match is None:
            trips.append(Trip(event.time, "", None, None))  # a message of another form
            continue
        if match["member"] is not None and int(match["member"]) != b:
            continue
        name = match["name"].replace(" ", "_")
        channel = _LIMIT_CHANNELS.get(name)
        kind = _KIND.get(result.units.get(channel, "")) if channel else None
        limit = None
        if kind is not None:
            try:
                limit = parse_quantity(f"{match['limit']} {match['limit_unit']}", kind)
            except HybridlabError:
                limit = _limit_from_config(result, name, kind)
        trips.append(Trip(event.time, name, channel, limit))
    return trips


def _named(trip: Trip) -> str:
    return f" ({trip.name.replace('_', ' ')})" if trip.name else ""


def _mark_trips(
    ax: Axes,
    result: Result,
    trips: Sequence[Trip],
    channels: Iterable[str] = (),
    legend: bool = True,
) -> None:
    """Vertical trip markers (in the legend if ``legend``); ± limit lines for the tripped
    channels drawn on ``ax``."""
    shown = set(channels)
    for trip in trips:
        ax.axvline(
            trip.time,
            color=_TRIP_COLOUR,
            ls=":",
            lw=1.4,
            label=f"limit trip{_named(trip)} at {trip.time:.3f} s" if legend else None,
        )
        if trip.channel in shown and trip.limit is not None:
            scale, unit = _scale(result, trip.channel)
            value = trip.limit * scale
            for sign in (1.0, -1.0):
                ax.axhline(
                    sign * value,
                    color=_TRIP_COLOUR,
                    ls="--",
                    lw=0.9,
                    label=f"{trip.name.replace('_', ' ')} limit ±{value:.4g} {unit}"
                    if sign > 0
                    else None,
                )


# --------------------------------------------------------------------------- time figures


def _rows(ratios: Sequence[float], width: float = 11.0) -> tuple[Figure, list[Axes]]:
    """A column of panels sharing the time axis, heights in the given ratios."""
    height = 0.9 + 2.0 * sum(ratios)
    fig, axes = plt.subplots(
        len(ratios),
        1,
        figsize=(width, height),
        sharex=True,
        squeeze=False,
        layout="constrained",
        gridspec_kw={"height_ratios": list(ratios)},
    )
    return fig, list(axes[:, 0])


def _member_suffix(result: Result, b: int) -> str:
    return f", batch member {b}" if result.batch > 1 else ""


def _trip_suffix(trips: Sequence[Trip]) -> str:
    if not trips:
        return ""
    first = min(trips, key=lambda trip: trip.time)
    return f" — stopped by a limit trip{_named(first)} at {first.time:.3f} s"


def _difference_panel(
    ax: Axes, t: np.ndarray, target: np.ndarray, realised: np.ndarray, unit: str, title: str
) -> None:
    """Realised − target below a pair of overlapping traces, in the pair's unit."""
    rel = relative_rms_difference(target, realised)
    ax.plot(
        t,
        realised - target,
        color="C2",
        lw=0.9,
        label=f"realised − target\n(RMS {100 * rel:.2g} % of the target)",
    )
    ax.axhline(0.0, color="0.4", lw=0.6)
    ax.set_ylabel(f"Δ {title}\n[{unit}]")


def time_histories_figure(result: Result, b: int = 0) -> Figure:
    """Structure target against slab, forces, and the tripped channel, against time.

    One panel each for displacement, velocity and acceleration (of the pairs the result
    has), a difference panel below each pair whose traces overlap (:data:`OVERLAP`), a
    force panel, and a panel for a tripped channel that no other panel shows.
    """
    t = result.time
    trips = limit_trips(result, b)
    pairs = [p for p in _pairs(result) if p[1] in result.signals and p[2] in result.signals]
    forces = tuple(n for n in ("damper_force", "shaker_force") if n in result.signals)
    plotted = {n for _, a, s in pairs for n in (a, s)} | set(forces)
    extra = sorted(
        {
            tr.channel
            for tr in trips
            if tr.channel and tr.channel in result.signals and tr.channel not in plotted
        }
    )
    # (kind, names): "pair"/"diff" (title, target, realised), "forces" names, "channel" name
    layout: list[tuple[str, tuple[str, ...]]] = []
    for pair in pairs:
        layout.append(("pair", pair))
        if relative_rms_difference(result[pair[1]][b], result[pair[2]][b]) < OVERLAP:
            layout.append(("diff", pair))
    if forces:
        layout.append(("forces", forces))
    layout += [("channel", (name,)) for name in extra]
    if not layout:
        raise DataFileError("time histories: the result has none of the signals they show")
    fig, axes = _rows([0.55 if kind == "diff" else 1.0 for kind, _ in layout])
    for i, (ax, (kind, names)) in enumerate(zip(axes, layout, strict=True)):
        first = i == 0
        if kind == "pair":
            title, target, slab = names
            y, unit = _display(result, target, b)
            ax.plot(t, y, label="structure at the damper (target)", lw=1.2)
            y, _ = _display(result, slab, b)
            ax.plot(t, y, "--", label="slab (realised)", lw=1.0)
            ax.set_ylabel(f"{title} [{unit}]")
            _mark_trips(ax, result, trips, (target, slab), legend=first)
        elif kind == "diff":
            title, target, slab = names
            y0, unit = _display(result, target, b)
            y1, _ = _display(result, slab, b)
            _difference_panel(ax, t, y0, y1, unit, title)
            _mark_trips(ax, result, trips, legend=False)
        elif kind == "forces":
            unit = ""
            for name in names:
                y, unit = _display(result, name, b)
                ax.plot(t, y, label=name.replace("_", " "), lw=1.0)
            ax.set_ylabel(f"force [{unit}]")
            _mark_trips(ax, result, trips, names, legend=first)
        else:
            (name,) = names
            y, unit = _display(result, name, b)
            ax.plot(t, y, color="C4", lw=1.0, label=name.replace("_", " "))
            ax.set_ylabel(f"{name.replace('_', ' ')}\n[{unit}]")
            _mark_trips(ax, result, trips, names, legend=first)
        ax.grid(alpha=0.3)
        _legend(ax)
    axes[-1].set_xlabel("time [s]")
    fig.align_ylabels(axes)
    fig.suptitle(f"Time histories{_member_suffix(result, b)}{_trip_suffix(trips)}")
    return fig


def hysteresis_figure(result: Result, b: int = 0) -> Figure:
    """Damper force against stroke and against stroke velocity."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), layout="constrained")
    f, f_unit = _display(result, "damper_force", b)
    x, x_unit = _display(result, "slab_displacement", b)
    axes[0].plot(x, f, lw=0.8)
    axes[0].set_xlabel(f"stroke [{x_unit}]")
    if "slab_velocity" in result.signals:
        v, v_unit = _display(result, "slab_velocity", b)
        axes[1].plot(v, f, lw=0.8, color="C1")
        axes[1].set_xlabel(f"stroke velocity [{v_unit}]")
    else:
        axes[1].set_axis_off()
    for ax in axes:
        ax.set_ylabel(f"damper force [{f_unit}]")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Damper hysteresis{_member_suffix(result, b)}")
    return fig


def _plain_log_ticks(ax: Axes) -> None:
    """Frequency ticks at 1, 2, 5 × 10^k labelled as plain numbers (0.2, 1, 5, 10)."""
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _finite_length(*signals: np.ndarray) -> int:
    """Number of leading samples where every signal is finite."""
    ok = np.logical_and.reduce([np.isfinite(s) for s in signals])
    return int(ok.size if ok.all() else np.argmin(ok))


def fourier_spectra_figure(result: Result, b: int = 0, f_max: float = 10.0) -> Figure:
    """Fourier amplitude spectra of the target and realised responses, log–log.

    The frequency resolution ``1/T`` (``T`` the finite part of the record) is in the
    axis label.
    """
    pairs = [p for p in _pairs(result) if p[1] in result.signals and p[2] in result.signals]
    if not pairs:
        raise DataFileError("Fourier spectra: the result has no target/slab signal pair")
    fig, axes = _rows([1.0] * len(pairs), width=10.0)
    duration = 0.0
    for ax, (title, target, slab) in zip(axes, pairs, strict=True):
        y0, unit = _display(result, target, b)
        y1, _ = _display(result, slab, b)
        n = _finite_length(y0, y1)
        if n < 2:
            raise DataFileError(f"Fourier spectra: {target} has fewer than 2 finite samples")
        duration = n * result.dt
        shown = []
        for y, style, label in ((y0, "-", "structure (target)"), (y1, "--", "slab (realised)")):
            freq, amp = fourier_amplitude_spectrum(y[:n], result.dt)
            keep = (freq > 0.0) & (freq <= f_max) & (amp > 0.0)
            ax.loglog(freq[keep], amp[keep], style, label=label, lw=1.0)
            shown.append(amp[keep])
        amps = np.concatenate(shown)
        if amps.size:
            peak = float(amps.max())
            ax.set_ylim(max(float(amps.min()) / 2.0, peak * 1e-6), peak * 3.0)
        ax.set_xlim(1.0 / duration, min(f_max, 0.5 / result.dt))
        _plain_log_ticks(ax)
        ax.set_ylabel(f"{title} [{unit}·s]")
        ax.grid(alpha=0.3, which="major")
        ax.grid(alpha=0.12, which="minor", axis="x")
        _legend(ax)
    axes[-1].set_xlabel(
        f"frequency [Hz] — resolution 1/T = {1.0 / duration:.3g} Hz (T = {duration:.4g} s)"
    )
    fig.suptitle(f"Fourier amplitude spectra{_member_suffix(result, b)}")
    return fig


def shaker_figure(result: Result, b: int = 0) -> Figure:
    """Shaker relative velocity: command against realisation (and their difference)."""
    t = result.time
    trips = limit_trips(result, b)
    cmd, real = "shaker_velocity_command", "shaker_relative_velocity"
    y0, unit = _display(result, cmd, b)
    y1, _ = _display(result, real, b)
    overlap = relative_rms_difference(y0, y1) < OVERLAP
    fig, axes = _rows([1.3, 0.7] if overlap else [1.3])
    ax = axes[0]
    ax.plot(t, y0, label="velocity command (target)", lw=1.0)
    ax.plot(t, y1, "--", label="shaker relative velocity (realised)", lw=1.0)
    ax.set_ylabel(f"shaker relative velocity [{unit}]")
    _mark_trips(ax, result, trips, (real,))
    if overlap:
        _difference_panel(axes[1], t, y0, y1, unit, "velocity")
        _mark_trips(axes[1], result, trips, legend=False)
    for ax in axes:
        ax.grid(alpha=0.3)
        _legend(ax)
    axes[-1].set_xlabel("time [s]")
    fig.align_ylabels(axes)
    fig.suptitle(f"Shaker velocity{_member_suffix(result, b)}{_trip_suffix(trips)}")
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


@dataclass(frozen=True)
class FigureKind:
    """One standard figure of :func:`result_figures`.

    Attributes
    ----------
    file, label
        PNG file name and the name used in notes.
    draw
        ``draw(result, b) -> Figure`` (with a reference: ``draw(result, reference, b)``).
    needs
        The signals it draws: a result with none of them is of another kind of test.
    families
        Test-method families (:func:`hybridlab.analysis.criteria.family`) it is drawn
        for; empty: any result with the signals.
    """

    file: str
    label: str
    draw: Callable[..., Figure]
    needs: tuple[str, ...]
    families: tuple[str, ...] = ()


_FIGURES = (
    FigureKind("time_histories.png", "time histories", time_histories_figure,
               ("structure_displacement", "slab_displacement")),
    FigureKind("hysteresis.png", "hysteresis", hysteresis_figure,
               ("damper_force", "slab_displacement"), ("ifdl",)),
    FigureKind("fourier_spectra.png", "Fourier spectra", fourier_spectra_figure,
               ("structure_displacement", "slab_displacement")),
    FigureKind("shaker_velocity.png", "shaker velocity", shaker_figure,
               ("shaker_velocity_command", "shaker_relative_velocity")),
    FigureKind("isolation_histories.png", "base-isolation time histories",
               isolation_histories_figure,
               ("absolute_acceleration", "isolation_displacement", "damper_force"),
               ("shake_table_rths",)),
    FigureKind("damper_loops.png", "damper loops", loops_figure,
               ("damper_force", "table_displacement", "table_velocity"),
               ("shake_table_rths", "component_test", "pns")),
    FigureKind("hammer_test.png", "hammer test", hammer_figure, ("hammer_force",)),
    FigureKind("control_frf.png", "inertance with and without control", control_frf_figure,
               ("hammer_force",), ("proof_mass_control",)),
    FigureKind("mode_shapes.png", "mode shapes", mode_shapes_figure, ("hammer_force",),
               ("proof_mass_control",)),
    FigureKind("stability_map.png", "stability map", result_stability_map_figure,
               ("generated_force",)),
    FigureKind("eft_forces.png", "EFT force command and applied force", eft_forces_figure,
               ("effective_force_command", "applied_force"), ("eft",)),
    FigureKind("frame_response.png", "frame response", frame_response_figure,
               ("frame_displacement",)),
    FigureKind("synchronisation.png", "synchronisation subspace plot", synchronisation_figure,
               ("target_displacement_1", "actuator_displacement")),
    FigureKind("tracking_error.png", "actuator tracking error", tracking_error_figure,
               ("target_displacement_1", "actuator_displacement")),
    FigureKind("floor_response.png", "reference against hybrid floor response",
               floor_response_figure, ("reference_displacement_1", "floor_displacement_1"),
               ("rths",)),
    FigureKind("marths_tracking.png", "actuator tracking and the x–θ response", marths_figure,
               ("target_stroke_1", "estimated_displacement_1"), ("multi_axial_rths",)),
    FigureKind("viv_response.png", "force-feedback response", viv_response_figure,
               ("cylinder_displacement", "load_cell_force", "feedback_force")),
    FigureKind("viv_sweep.png", "A/D and frequency ratio against reduced velocity",
               viv_sweep_figure, ("cylinder_displacement", "load_cell_force"),
               ("force_feedback",)),
)  # fmt: skip

_COMPARISONS = (
    FigureKind("eft_vs_shake_table.png", "EFT against the shake-table test",
               eft_comparison_figure, ("frame_displacement",)),
    FigureKind("isolation_vs_twin.png", "RTHS against its twin", isolation_twin_figure,
               ("absolute_acceleration", "isolation_displacement", "damper_force")),
)  # fmt: skip
"""Figures of a result against a reference result (``hybridlab plot --reference``)."""


class DrawnFigures(list[tuple[str, Figure]]):
    """``(file name, figure)`` pairs (a list), and :attr:`notes` on the figures skipped.

    ``notes`` has one line per figure not drawn and why, e.g. ``"hysteresis skipped:
    the result has no damper_force"``.
    """

    def __init__(self) -> None:
        super().__init__()
        self.notes: list[str] = []


class WrittenFigures(list[Path]):
    """The paths of the figures written (a list), and :attr:`notes` on those skipped."""

    def __init__(self, paths: Iterable[Path] = (), notes: Iterable[str] = ()) -> None:
        super().__init__(paths)
        self.notes: list[str] = list(notes)


def _applies(kind: FigureKind, fam: str, *results: Result) -> list[str] | None:
    """The signals missing for ``kind``; ``None`` when the figure is of another test."""
    if kind.families and fam not in kind.families:
        return None
    missing = [n for n in kind.needs if any(n not in r.signals for r in results)]
    return None if len(missing) == len(kind.needs) else missing


def result_figures(result: Result, b: int = 0, reference: Result | None = None) -> DrawnFigures:
    """The standard figures of the result's test method (:data:`_FIGURES`) whose signals
    it has, and with a ``reference`` the comparisons whose signals both have.

    A figure of which the result has only some signals, or that cannot be drawn, is
    noted; figures of other kinds of test are passed over in silence. The caller closes
    the figures (:func:`write_figures` does).

    Raises
    ------
    DataFileError
        For a batch member the result does not have, or when no figure applies: the
        message names the result's method and why.
    """
    from hybridlab.analysis.criteria import family

    if not 0 <= b < result.batch:
        raise DataFileError(f"batch member {b}: the result has members 0 to {result.batch - 1}")
    fam = family(result)
    out = DrawnFigures()
    for kind in _FIGURES:
        missing = _applies(kind, fam, result)
        if missing is None:
            continue
        if missing:
            out.notes.append(f"{kind.label} skipped: the result has no {' and no '.join(missing)}")
            continue
        try:
            out.append((kind.file, kind.draw(result, b)))
        except DataFileError as err:
            plt.close("all")
            out.notes.append(f"{kind.label} skipped: {err}")
    if reference is not None:
        for kind in _COMPARISONS:
            missing = _applies(kind, fam, result, reference)
            if missing is None or missing:
                name = missing[0] if missing else kind.needs[0]
                out.notes.append(f"{kind.label} skipped: the two results do not both have {name}")
                continue
            out.append((kind.file, kind.draw(result, reference, min(b, reference.batch - 1))))
    if not out:
        why = "; ".join(out.notes) if out.notes else "it has none of the signals they draw"
        raise DataFileError(f"no figure applies to this {fam or 'unnamed'} result: {why}")
    return out


def write_figures(
    result: Result, directory: Path, b: int = 0, reference: Result | None = None
) -> WrittenFigures:
    """Write :func:`result_figures` as PNGs into ``directory``; returns the paths (a list)
    with the notes on the figures skipped (:class:`WrittenFigures`).

    Raises
    ------
    DataFileError
        As :func:`result_figures` (then nothing is written).
    """
    drawn = result_figures(result, b, reference)
    directory.mkdir(parents=True, exist_ok=True)
    return WrittenFigures((_save(fig, directory / name) for name, fig in drawn), drawn.notes)
