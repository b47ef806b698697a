"""Bode figures of ``hybridlab frf``: excited band, unwrapped phase, greyed points, H_io.

The acceptance test runs ``examples/ifdl_compensation_frf.toml`` (120 s of a 0.2–6 Hz
white-noise velocity command through the Table 5.2 loop, about 15 s to run) with the
command line and checks the figure object ``cmd_frf`` draws.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from hybridlab import cli
from hybridlab.errors import HybridlabError
from hybridlab.identify import FRF
from hybridlab.report import frf
from hybridlab.report.frf import excited_band, parse_band, plot_bode, ratio_unit

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "ifdl_compensation_frf.toml"
INPUT, OUTPUT = "shaker_velocity_command", "shaker_relative_velocity"


def _hybridlab(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("hybridlab", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "hybridlab.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=300)


@pytest.fixture(scope="module")
def compensation_result(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("frf") / "compensation.h5"
    proc = _hybridlab("run", "-q", str(EXAMPLE), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    return out


def _frf_figure(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    result: Path,
    png: Path,
    *extra: str,
) -> tuple[Figure, str]:
    """Run ``hybridlab frf … --plot`` in-process and keep the figure ``plot_bode`` returns."""
    drawn: list[Figure] = []

    def keep(*args: object, **kwargs: object) -> Figure:
        fig = plot_bode(*args, **kwargs)  # type: ignore[arg-type]
        drawn.append(fig)
        return fig

    monkeypatch.setattr(frf, "plot_bode", keep)
    argv = ["frf", str(result), "--input", INPUT, "--output", OUTPUT, "--plot", str(png)]
    assert cli.main([*argv, *extra]) == 0
    assert len(drawn) == 1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return drawn[0], capsys.readouterr().out


def _line(ax: object, start: str) -> Line2D:
    lines = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith(start)]  # type: ignore[attr-defined]
    assert len(lines) == 1, [ln.get_label() for ln in ax.get_lines()]  # type: ignore[attr-defined]
    return lines[0]


def test_bode_of_compensation_frf_shows_the_excited_band_and_the_analytic_loop(
    compensation_result: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    fig, text = _frf_figure(monkeypatch, capsys, compensation_result, tmp_path / "bode.png")
    gain_ax, phase_ax, coh_ax = fig.axes[:3]
    # the title names the ratio and its unit
    assert fig.get_suptitle() == f"{OUTPUT} / {INPUT} ((m/s)/(m/s))"
    assert "dB of (m/s)/(m/s)" in gain_ax.get_ylabel()
    # x axis: the excited band 0.2–6 Hz, not the whole estimate (0.1–500 Hz)
    lo, hi = gain_ax.get_xlim()
    assert 0.15 <= lo <= 0.25
    assert 5.0 <= hi <= 7.0
    assert gain_ax.get_xscale() == "log"
    # phase unwrapped in the band: its axis within ±360°, the band's first point in ±180°
    p_lo, p_hi = phase_ax.get_ylim()
    assert -360.0 <= p_lo < p_hi <= 360.0
    est_phase = _line(phase_ax, "estimate (H1)")
    f = np.asarray(est_phase.get_xdata(), float)
    phase = np.asarray(est_phase.get_ydata(), float)
    in_band = (f >= 0.2) & (f <= 6.0) & np.isfinite(phase)
    assert abs(phase[in_band][0]) <= 180.0
    assert np.all((phase[in_band] >= p_lo) & (phase[in_band] <= p_hi))
    # points of coherence < 0.8 are masked from the estimate and drawn light grey, unjoined
    coherence = np.asarray(_line(coh_ax, "estimate (H1)").get_ydata(), float)
    grey_coh = np.asarray(_line(coh_ax, "coherence < 0.8").get_ydata(), float)
    low = np.isfinite(grey_coh)
    assert low.sum() > 100  # above 6 Hz the loop is not excited
    assert np.all(grey_coh[low] < 0.8)
    assert np.all(np.isnan(coherence[low])) and np.all(coherence[~low] >= 0.8)
    for ax in (gain_ax, phase_ax):
        est = np.asarray(_line(ax, "estimate (H1)").get_ydata(), float)
        grey = _line(ax, "coherence < 0.8")
        grey_y = np.asarray(grey.get_ydata(), float)
        np.testing.assert_array_equal(np.isfinite(grey_y), low)
        assert np.all(np.isnan(est[low]))
        assert grey.get_linestyle() == "None"
        rgb = mcolors.to_rgb(grey.get_color())
        assert min(rgb) > 0.6 and max(rgb) - min(rgb) < 0.05  # light grey
    # the analytic H_io of the resolved Table 5.2 gains, on the estimate where it is good
    analytic = _line(gain_ax, "analytic H_io")
    fa = np.asarray(analytic.get_xdata(), float)
    ga = np.asarray(analytic.get_ydata(), float)
    est_gain = np.asarray(_line(gain_ax, "estimate (H1)").get_ydata(), float)
    one_hz = np.argmin(np.abs(f - 1.0))
    assert abs(np.interp(1.0, fa, ga) - est_gain[one_hz]) < 0.5  # dB
    assert _line(phase_ax, "analytic H_io") is not None
    # the text output names the ratio and the gain's unit, and gives H_io beside the estimate
    assert f"FRF {OUTPUT} / {INPUT} ((m/s)/(m/s))" in text
    assert "gain (dB of (m/s)/(m/s))" in text
    assert "H_io (dB)" in text
    assert "band 0.2 to 6.03 Hz" in text


def test_band_option_overrides_the_excited_band(
    compensation_result: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    fig, text = _frf_figure(
        monkeypatch, capsys, compensation_result, tmp_path / "b.png", "--band", "1,3"
    )
    lo, hi = fig.axes[0].get_xlim()
    assert 0.9 <= lo <= 1.0 and 3.0 <= hi <= 3.3
    assert "band 1 to 3 Hz (set with --band)" in text
    p_lo, p_hi = fig.axes[1].get_ylim()
    assert -180.0 <= p_lo < p_hi <= 180.0  # H_io goes from -12° to -111° over 1–3 Hz
    # a higher threshold greys out more points
    fig, _ = _frf_figure(
        monkeypatch, capsys, compensation_result, tmp_path / "c.png", "--min-coherence", "0.999"
    )
    grey = np.asarray(_line(fig.axes[2], "coherence < 0.999").get_ydata(), float)
    in_view = np.asarray(_line(fig.axes[2], "coherence < 0.999").get_xdata(), float) < 6.0
    assert np.isfinite(grey[in_view]).sum() > 0


def test_band_option_errors(compensation_result: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["frf", str(compensation_result), "--input", INPUT, "--output", OUTPUT]
    assert cli.main([*args, "--band", "6,0.2"]) == 2
    assert "--band '6,0.2'" in capsys.readouterr().err
    assert cli.main([*args, "--band", "600,900"]) == 2
    assert "the estimate covers" in capsys.readouterr().err
    assert cli.main([*args, "--min-coherence", "1.5"]) == 2
    assert "--min-coherence" in capsys.readouterr().err


def test_ratio_unit_and_band_parsing() -> None:
    assert ratio_unit("m/s", "m/s") == "(m/s)/(m/s)"
    assert ratio_unit("m/s", "V") == "(m/s)/V"
    assert ratio_unit("N", "m") == "N/m"
    assert ratio_unit("", "") == ""
    assert parse_band("0.2,6") == (0.2, 6.0)
    for bad in ("0.2", "a,b", "0,6", "6,2"):
        with pytest.raises(HybridlabError, match="--band"):
            parse_band(bad)


def test_excited_band_of_band_limited_noise() -> None:
    dt = 0.002
    rng = np.random.default_rng(1)
    n = 60_000
    spectrum = np.fft.rfft(rng.standard_normal(n))
    freq = np.fft.rfftfreq(n, dt)
    spectrum[(freq < 1.0) | (freq > 8.0)] = 0.0
    x = np.fft.irfft(spectrum, n)
    lo, hi = excited_band(x, dt)
    assert 0.9 <= lo <= 1.05 and 7.9 <= hi <= 8.1


def test_plot_bode_without_a_band_shows_the_whole_estimate(tmp_path: Path) -> None:
    f = np.linspace(0.1, 20.0, 200)
    h = 1.0 / (1.0 + 1j * f / 2.0) * np.exp(-2j * np.pi * f * 0.05)  # a lag and a delay
    coherence = np.where(f > 15.0, 0.3, 0.99)
    fig = plot_bode(
        FRF(f, h, coherence), tmp_path / "x.png", "u", "y", input_unit="V", output_unit="m"
    )
    assert (tmp_path / "x.png").is_file()
    lo, hi = fig.axes[0].get_xlim()
    assert lo < 0.1 < 20.0 < hi
    assert fig.get_suptitle() == "y / u (m/V)"
    phase = np.asarray(_line(fig.axes[1], "estimate (H1)").get_ydata(), float)
    assert np.all(np.diff(phase[np.isfinite(phase)]) < 0.0)  # unwrapped: no ±360° jumps
    assert phase[np.isfinite(phase)][-1] < -300.0  # 15 Hz: -270° of delay, -82° of lag
    grey = np.asarray(_line(fig.axes[0], "coherence < 0.8").get_ydata(), float)
    np.testing.assert_array_equal(np.isfinite(grey), f > 15.0)
