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

:func:`plot_bode` draws a frequency-response estimate over the excited band
(:func:`excited_band`, or a band given by the user) with the phase unwrapped in that band,
the points of low coherence greyed out, and optionally a fitted model and the analytic
loop (:func:`analytic_overlay`).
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
import scipy.signal as ss
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, MultipleLocator, NullFormatter

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError
from hybridlab.identify import FRF, FittedTF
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


# --------------------------------------------------------------------------- Bode figure


def ratio_unit(output_unit: str, input_unit: str) -> str:
    """Unit of ``output / input``: ``"(m/s)/(m/s)"``, ``"(m/s)/V"``; ``""`` if both unknown."""
    if not output_unit and not input_unit:
        return ""

    def wrap(unit: str) -> str:
        if not unit:
            return "1"
        return f"({unit})" if any(c in unit for c in "/*· ") else unit

    return f"{wrap(output_unit)}/{wrap(input_unit)}"


def parse_band(text: str) -> tuple[float, float]:
    """``"LOW,HIGH"`` (Hz) as ``(low, high)`` with ``0 < low < high``."""
    try:
        low, high = (float(v) for v in text.split(","))
    except ValueError:
        raise HybridlabError(f"--band {text!r}: expected LOW,HIGH in Hz, e.g. 0.2,6") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low < high):
        raise HybridlabError(f"--band {text!r}: expected frequencies 0 < LOW < HIGH in Hz")
    return low, high


def excited_band(
    x: np.ndarray, dt: float, drop_db: float = 20.0, nperseg: int | None = None
) -> tuple[float, float]:
    """The band (Hz) where the input's PSD is within ``drop_db`` of its peak.

    The PSD is the Welch estimate (:func:`scipy.signal.welch`, Hann, half overlap) of the
    finite leading part of ``x``, with segments of ``nperseg`` samples (default a quarter
    of the record, at least 256), without its DC bin; the band runs from the lowest to the
    highest bin at or above ``peak − drop_db``.
    """
    x = np.asarray(x, dtype=float)
    x = x[: _finite_length(x)]
    if x.size < 8:
        raise DataFileError("excited band: the input has fewer than 8 finite samples")
    if nperseg is None:
        nperseg = max(min(x.size, 256), x.size // 4)
    f, p = ss.welch(x, fs=1.0 / dt, nperseg=min(int(nperseg), x.size))
    f, p = f[1:], p[1:]
    if not np.any(p > 0.0):
        raise DataFileError("excited band: the input has no power")
    keep = np.flatnonzero(p >= p.max() * 10.0 ** (-drop_db / 10.0))
    return float(f[keep[0]]), float(f[keep[-1]])


@dataclass(frozen=True)
class Overlay:
    """A model response drawn over a Bode estimate: a legend label and ``H(f_hz)``."""

    label: str
    response: Callable[[np.ndarray], np.ndarray]


_GAIN_NAMES = ("kg1", "kg2", "kp", "ki", "kd", "kdi")
_LOOP_OUTPUTS = ("shaker_relative_velocity", "measured_shaker_relative_velocity")


def analytic_overlay(
    result: Result, input_name: str, output_name: str, b: int = 0
) -> Overlay | None:
    """The analytic ``H_io`` of a closed-loop shaker characterisation, or ``None``.

    For ``shaker_velocity_command`` → ``shaker_relative_velocity`` (or its measured
    signal) of a ``shaker_characterisation`` run in closed loop:
    :func:`hybridlab.control.closed_loop_response` with the gains and pre-filter of the
    resolved ``[controller]`` table (member ``b`` of batched gains) at the loop's
    ``[run] dt``. ``None`` for any other result or signal pair.
    """
    from hybridlab.control.filters import EQ_4_10_GAIN, EQ_4_10_SOS
    from hybridlab.control.pid import PIDGains
    from hybridlab.control.shaker_compensation import closed_loop_response

    if result.method != "shaker_characterisation" or result.attributes.get("loop") == "open":
        return None
    if input_name != "shaker_velocity_command" or output_name not in _LOOP_OUTPUTS:
        return None
    try:
        config = tomllib.loads(result.config)
        table = config["controller"]
        values = {}
        for name in _GAIN_NAMES:
            value = table[name]
            if isinstance(value, list):
                value = value[b] if b < len(value) else value[0]
            values[name] = float(value)
        gains = PIDGains(**values)
        dt = parse_quantity(config.get("run", {}).get("dt", f"{result.dt} s"), "time")
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError, HybridlabError):
        return None
    prefilter = (EQ_4_10_SOS, EQ_4_10_GAIN) if table.get("prefilter") == "eq_4_10" else None
    preset = table.get("gains", "")
    which = f"{preset} gains" if preset and preset != "custom" else "[controller] gains"

    def response(f_hz: np.ndarray) -> np.ndarray:
        return np.asarray(closed_loop_response(f_hz, gains, dt, prefilter))

    return Overlay(f"analytic H_io, {which}", response)


def _band_phase(f: np.ndarray, h: np.ndarray, inside: np.ndarray, good: np.ndarray) -> np.ndarray:
    """Phase (rad) unwrapped within the band, its first point in (−π, π].

    The well-coherent in-band points are unwrapped and shifted so that the first of them
    lies in (−π, π]; every other in-band point takes the branch nearest to that curve;
    outside the band the phase is unwrapped outwards from the band's edges.
    """
    wrapped = np.angle(h)
    phase = wrapped.copy()
    if not np.any(inside):
        return np.unwrap(wrapped)
    ref = np.flatnonzero(inside & good)
    if ref.size == 0:
        ref = np.flatnonzero(inside)
    curve = np.unwrap(wrapped[ref])
    curve -= 2.0 * np.pi * np.round(curve[0] / (2.0 * np.pi))
    idx = np.flatnonzero(inside)
    near = np.interp(f[idx], f[ref], curve)
    phase[idx] = wrapped[idx] + 2.0 * np.pi * np.round((near - wrapped[idx]) / (2.0 * np.pi))
    first, last = idx[0], idx[-1]
    if last + 1 < f.size:
        phase[last:] = np.unwrap(np.concatenate(([phase[last]], wrapped[last + 1 :])))
    if first > 0:
        below = np.unwrap(np.concatenate(([phase[first]], wrapped[first - 1 :: -1])))
        phase[: first + 1] = below[::-1]
    return phase


def _aligned_phase(h: np.ndarray, f: np.ndarray, f_ref: float, p_ref: float) -> np.ndarray:
    """Unwrapped phase (rad) of a model, shifted whole turns to be nearest ``p_ref`` at
    ``f_ref``."""
    phase = np.unwrap(np.angle(h))
    at = float(np.interp(f_ref, f, phase))
    return phase + 2.0 * np.pi * np.round((p_ref - at) / (2.0 * np.pi))


def _limits(values: Sequence[np.ndarray], pad: float, min_span: float) -> tuple[float, float]:
    data = np.concatenate([np.ravel(v) for v in values]) if values else np.array([])
    data = data[np.isfinite(data)]
    if data.size == 0:
        return -1.0, 1.0
    lo, hi = float(data.min()), float(data.max())
    if hi - lo < min_span:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
    span = hi - lo
    return lo - pad * span, hi + pad * span


def plot_bode(
    frf: FRF,
    path: Path | None,
    input_name: str,
    output_name: str,
    fit: FittedTF | None = None,
    *,
    input_unit: str = "",
    output_unit: str = "",
    band: tuple[float, float] | None = None,
    band_source: str = "",
    min_coherence: float = 0.8,
    analytic: Overlay | None = None,
) -> Figure:
    """Bode figure (gain in dB, phase in degrees, coherence) of an estimated FRF.

    Parameters
    ----------
    frf
        The estimate (row 0 of a batch).
    path
        PNG to write; ``None`` writes nothing.
    input_name, output_name
        Signal names; the title is ``"output / input (unit)"``.
    fit
        A fitted model, drawn dashed over the band.
    input_unit, output_unit
        SI units of the signals (gain in dB of their ratio).
    band
        ``(low, high)`` (Hz) the axes show and the phase is unwrapped in; default the
        whole estimate. Use :func:`excited_band` for the band the input excites.
    band_source
        How the band was found, for the subtitle.
    min_coherence
        Points of lower coherence are drawn light grey and not joined.
    analytic
        A model (e.g. :func:`analytic_overlay`) drawn over the band.

    Returns
    -------
    matplotlib.figure.Figure
        Axes 0 gain, 1 phase, 2 coherence. The estimate's lines are labelled
        ``"estimate (H1) …"`` (NaN at the greyed points) and ``"coherence < …"`` (the
        greyed points alone).
    """
    f = np.asarray(frf.frequency, dtype=float)
    h = np.atleast_2d(frf.response)[0]
    coh = np.atleast_2d(frf.coherence)[0]
    lo, hi = (float(f[0]), float(f[-1])) if band is None else (float(band[0]), float(band[1]))
    if not lo < hi:
        raise HybridlabError(f"band {lo:g} to {hi:g} Hz: expected low < high")
    inside = (f >= lo) & (f <= hi)
    if not np.any(inside):
        raise HybridlabError(
            f"band {lo:.3g} to {hi:.3g} Hz: the estimate has no frequency there "
            f"(it covers {f[0]:.3g} to {f[-1]:.3g} Hz)"
        )
    if hi / lo < 1.5:  # a narrow band (a sine): show some of its neighbourhood
        centre = np.sqrt(lo * hi)
        x_lo, x_hi = centre / 1.3, centre * 1.3
    else:
        x_lo, x_hi = lo / 1.05, hi * 1.05
    visible = (f >= x_lo) & (f <= x_hi)
    good = coh >= min_coherence
    with np.errstate(divide="ignore"):
        gain = 20.0 * np.log10(np.abs(h))
    phase = np.degrees(_band_phase(f, h, inside, good))
    ratio = ratio_unit(output_unit, input_unit)

    fig, axes = plt.subplots(
        3,
        1,
        figsize=(11, 8.5),
        sharex=True,
        layout="constrained",
        gridspec_kw={"height_ratios": [1.0, 1.0, 0.55]},
    )
    ax_g, ax_p, ax_c = axes
    label = f"estimate (H1), coherence ≥ {min_coherence:g}"
    grey_label = f"coherence < {min_coherence:g} (not reliable)"
    for ax, y in ((ax_g, gain), (ax_p, phase), (ax_c, coh)):
        ax.semilogx(f, np.where(good, y, np.nan), "-o", color="C0", lw=1.2, ms=2.5, label=label)
        ax.semilogx(
            f,
            np.where(good, np.nan, y),
            ls="none",
            marker="o",
            ms=3.0,
            color=_GREY,
            label=grey_label,
        )
    gain_values = [gain[visible & good]] if np.any(visible & good) else [gain[visible]]
    phase_values = [phase[visible & good]] if np.any(visible & good) else [phase[visible]]
    fd = np.geomspace(x_lo, x_hi, 400)
    ref = np.flatnonzero(inside & good)
    i_ref = int(ref[0] if ref.size else np.flatnonzero(inside)[0])
    reliable = f[visible & good] if np.any(visible & good) else f[visible]
    span = (fd >= reliable.min()) & (fd <= reliable.max()) if reliable.size else fd > 0.0
    models = []
    if analytic is not None:
        models.append((analytic.label, analytic.response(fd), "-", "C3"))
    if fit is not None:
        n_num, n_den = np.shape(fit.num)[-1] - 1, np.shape(fit.den)[-1] - 1
        models.append((f"fitted {n_num}/{n_den}", np.atleast_2d(fit.response(fd))[0], "--", "C1"))
    for name, hm, style, colour in models:
        with np.errstate(divide="ignore"):
            gm = 20.0 * np.log10(np.abs(hm))
        pm = np.degrees(_aligned_phase(hm, fd, f[i_ref], np.radians(phase[i_ref])))
        ax_g.semilogx(fd, gm, style, color=colour, lw=1.4, label=name)
        ax_p.semilogx(fd, pm, style, color=colour, lw=1.4, label=name)
        gain_values.append(gm[span])  # the axes follow the reliable part of the estimate
        phase_values.append(pm[span])
    ax_g.set_ylim(*_limits(gain_values, 0.12, 3.0))
    p_lo, p_hi = _limits(phase_values, 0.04, 30.0)
    ax_p.set_ylim(15.0 * np.floor(p_lo / 15.0), 15.0 * np.ceil(p_hi / 15.0))
    ax_p.yaxis.set_major_locator(MultipleLocator(45.0 if p_hi - p_lo <= 300.0 else 90.0))
    ax_c.axhline(min_coherence, color="0.3", ls="--", lw=0.8, label=f"threshold {min_coherence:g}")
    ax_c.set_ylim(0.0, 1.05)
    ax_c.set_xlim(x_lo, x_hi)
    _plain_log_ticks(ax_c)
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    ax_g.set_ylabel(f"gain [dB of {ratio}]" if ratio else "gain [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_c.set_ylabel("coherence [–]")
    ax_c.set_xlabel("frequency [Hz]")
    _legend(ax_g)
    _legend(ax_c)
    how = f": {band_source}" if band_source else ""
    ax_g.set_title(
        f"band {lo:.3g}–{hi:.3g} Hz{how} · grey: coherence < {min_coherence:g}", fontsize=9
    )
    fig.suptitle(f"{output_name} / {input_name}" + (f" ({ratio})" if ratio else ""))
    if path is not None:
        fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return fig
