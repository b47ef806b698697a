"""Time-history figures: legends outside, difference panels, trip markers, skip notes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hybridlab import cli
from hybridlab.engine.result import Event, Result
from hybridlab.report.figures import (
    fourier_spectra_figure,
    limit_trips,
    shaker_figure,
    time_histories_figure,
    write_figures,
)

DT = 0.01
N = 1001  # 10 s


def _small(
    realised_gain: float = 1.002,
    events: list[Event] | None = None,
    config: str = "",
    **extra: np.ndarray,
) -> Result:
    """A 10 s, 0.5 Hz run with structure and slab signals only (no damper, no shaker)."""
    t = np.arange(N) * DT
    w = 2 * np.pi * 0.5
    x = 0.01 * np.sin(w * t)  # 1 cm
    target = {"displacement": x, "velocity": 0.01 * w * np.cos(w * t)}
    target["acceleration"] = -(w**2) * x
    signals: dict[str, np.ndarray] = {}
    units = {}
    for name, unit in (("displacement", "m"), ("velocity", "m/s"), ("acceleration", "m/s^2")):
        signals[f"structure_{name}"] = target[name][None, :]
        signals[f"slab_{name}"] = realised_gain * target[name][None, :]
        units[f"structure_{name}"] = units[f"slab_{name}"] = unit
    for name, values in extra.items():
        signals[name] = values[None, :]
        units[name] = "m" if "displacement" in name else "N"
    return Result(
        dt=DT, signals=signals, units=units, config=config, method="ifdl", events=events or []
    )


def _axes_with_ylabel(fig: Figure, start: str) -> list[Axes]:
    return [ax for ax in fig.axes if ax.get_ylabel().startswith(start)]


def test_write_figures_notes_each_figure_it_skips(tmp_path: Path) -> None:
    written = write_figures(_small(), tmp_path)
    assert [p.name for p in written] == ["time_histories.png", "fourier_spectra.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in written)
    # noted: a figure the result has some signals of; passed over: figures of other tests
    assert written.notes == ["hysteresis skipped: the result has no damper_force"]
    with_shaker = _small(shaker_velocity_command=np.zeros(N))
    assert (
        "shaker velocity skipped: the result has no shaker_relative_velocity"
        in write_figures(with_shaker, tmp_path).notes
    )
    with_damper = _small(damper_force=np.zeros(N))
    assert "hysteresis skipped" not in " ".join(write_figures(with_damper, tmp_path).notes)


def test_plot_command_prints_the_skip_notes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _small().save(tmp_path / "small.h5")
    assert cli.main(["plot", str(path), "-o", str(tmp_path / "fig")]) == 0
    out = capsys.readouterr().out
    assert "wrote " in out
    assert "note: hysteresis skipped: the result has no damper_force" in out


def test_legends_sit_right_of_the_axes() -> None:
    fig = time_histories_figure(_small(damper_force=np.zeros(N)))
    fig.canvas.draw()
    legends = 0
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        legends += 1
        box, frame = legend.get_window_extent(), ax.get_window_extent()
        assert box.x0 >= frame.x1  # outside, to the right of the data
        assert box.x1 <= fig.bbox.x1 + 1.0  # and still inside the figure
    assert legends == len(fig.axes)


def test_difference_panel_only_where_the_traces_overlap() -> None:
    close = time_histories_figure(_small(realised_gain=1.002))  # 0.2 % RMS difference
    panels = _axes_with_ylabel(close, "Δ displacement")
    assert len(panels) == 1 and "[cm]" in panels[0].get_ylabel()
    diff = np.asarray(panels[0].get_lines()[0].get_ydata(), float)
    t = np.arange(N) * DT
    np.testing.assert_allclose(diff, 0.002 * np.sin(np.pi * t), atol=1e-12)  # cm
    assert "realised − target" in panels[0].get_lines()[0].get_label()
    assert len(_axes_with_ylabel(close, "Δ")) == 3
    apart = time_histories_figure(_small(realised_gain=0.9))  # 10 %: visibly different
    assert _axes_with_ylabel(apart, "Δ") == []
    assert len(apart.axes) == 3


def _vertical_at(ax: Axes, t: float) -> bool:
    return any(
        np.allclose(np.asarray(ln.get_xdata(), float), t) and ln.get_color() == "crimson"
        for ln in ax.get_lines()
    )


def _horizontal_levels(ax: Axes) -> set[float]:
    levels = set()
    for ln in ax.get_lines():
        y = np.asarray(ln.get_ydata(), float)
        if y.size == 2 and y[0] == y[1] and ln.get_color() == "crimson":
            levels.add(round(float(y[0]), 9))
    return levels


def test_trip_marker_and_limit_lines_from_the_message() -> None:
    trip = Event(7.25, "limit_trip", "slab stroke 1.000 cm exceeds the limit 0.800 cm")
    result = _small(events=[trip])
    assert limit_trips(result)[0].channel == "slab_displacement"
    assert limit_trips(result)[0].limit == pytest.approx(0.008)
    fig = time_histories_figure(result)
    assert "limit trip (slab stroke) at 7.250 s" in fig.get_suptitle()
    assert all(_vertical_at(ax, 7.25) for ax in fig.axes)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert "limit trip (slab stroke) at 7.250 s" in labels  # in the top panel's legend
    (disp,) = _axes_with_ylabel(fig, "displacement")
    assert _horizontal_levels(disp) == {0.8, -0.8}  # cm
    (vel,) = _axes_with_ylabel(fig, "velocity")
    assert _horizontal_levels(vel) == set()  # the velocity did not trip


def test_limit_from_the_resolved_limits_table_and_a_panel_for_an_unplotted_channel() -> None:
    trip = Event(2.0, "limit_trip", "shaker stroke 4.1 cm exceeds the limit 4 blips")
    config = '[limits]\npreset = "none"\nshaker_stroke = "0.04 m"\n'
    t = np.arange(N) * DT
    result = _small(events=[trip], config=config, shaker_relative_displacement=0.041 * np.sin(t))
    assert limit_trips(result)[0].limit == pytest.approx(0.04)
    fig = time_histories_figure(result)
    (panel,) = _axes_with_ylabel(fig, "shaker relative displacement")
    assert _horizontal_levels(panel) == {4.0, -4.0}  # cm
    assert _vertical_at(panel, 2.0)


def test_trips_of_other_batch_members_are_not_drawn() -> None:
    trip = Event(3.0, "limit_trip", "slab stroke 1 cm exceeds the limit 0.9 cm (batch member 1)")
    result = _small(events=[trip])
    assert limit_trips(result, 0) == []
    assert limit_trips(result, 1)[0].limit == pytest.approx(0.009)


def test_shaker_figure_difference_panel() -> None:
    t = np.arange(N) * DT
    cmd = 0.5 * np.sin(2 * np.pi * t)
    result = Result(
        dt=DT,
        signals={"shaker_velocity_command": cmd[None], "shaker_relative_velocity": cmd[None]},
        units={"shaker_velocity_command": "m/s", "shaker_relative_velocity": "m/s"},
    )
    fig = shaker_figure(result)
    assert len(fig.axes) == 2
    assert fig.axes[1].get_ylabel() == "Δ velocity\n[kine (cm/s)]"


def test_fourier_spectra_are_log_log_with_the_resolution_stated() -> None:
    fig = fourier_spectra_figure(_small())
    for ax in fig.axes:
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert "1/T = 0.0999 Hz" in fig.axes[-1].get_xlabel()  # T = 1001 × 0.01 s
    assert fig.axes[0].get_xlim()[0] == pytest.approx(1 / 10.01)
