"""Every real-time run ends with its timing verdict: a run that cannot keep up exits 5
(or 0 with --allow-overruns), one that keeps real time exits 0; the verdict is stored."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.engine.result import Result
from hybridlab.engine.timing_verdict import EXIT_OVERRUNS, TimingVerdict

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HYBRIDLAB = [sys.executable, "-m", "hybridlab.cli"]


def sine(folder: Path) -> Path:
    path = folder / "sine.toml"
    path.write_text((EXAMPLES / "ifdl_sdof_sine.toml").read_text())
    return path


def realtime(test: Path, out: Path, *flags: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*HYBRIDLAB, "run", str(test), "--realtime", "-q", "-o", str(out), *flags],
        capture_output=True,
        text=True,
        timeout=300,
    )


def overruns_from_the_deadlines(result: Result, dt: float) -> tuple[int, float]:
    """Ticks that ended after the next deadline, and the longest such overrun (s), from the
    stored per-tick times: tick k ends at k·dt + lateness + compute, its next deadline is
    (k + 1)·dt, so it ended ``lateness + compute - dt`` past it (k·dt cancels; formed
    without it, a tick that ends on its deadline to the nanosecond is not miscounted by
    the rounding of k·dt)."""
    past = result.tick_timing["lateness"] + result.tick_timing["compute"] - dt
    return int(np.sum(past > 0)), float(past.max())


FAST = ("--dt", "0.01 ms", "--duration", "0.1 s")
"""100 kHz: a tick of the Python-paced loop takes longer than 10 µs, so most ticks overrun."""


@pytest.mark.slow
def test_a_run_that_cannot_keep_up_exits_5_with_its_verdict(tmp_path: Path) -> None:
    out = tmp_path / "fast.h5"
    proc = realtime(sine(tmp_path), out, *FAST)
    assert proc.returncode == EXIT_OVERRUNS, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last.startswith("  timing verdict: did NOT keep real time: "), proc.stdout
    assert "at most 0.1 % allowed" in last and "at most 10 µs allowed" in last
    assert "did not keep real time" in proc.stderr and "Traceback" not in proc.stderr
    result = Result.load(out)  # written all the same
    assert result.n_steps == 10_001
    assert result.timing["kept_real_time"] == 0.0


@pytest.mark.slow
def test_allow_overruns_exits_0_and_still_prints_and_stores_the_verdict(tmp_path: Path) -> None:
    out = tmp_path / "fast.h5"
    proc = realtime(sine(tmp_path), out, *FAST, "--allow-overruns")
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last.startswith("  timing verdict: did NOT keep real time: ")
    result = Result.load(out)
    verdict = TimingVerdict.from_timing(result.timing)
    assert verdict is not None and not verdict.kept
    overruns, longest = overruns_from_the_deadlines(result, 1e-5)
    assert (verdict.ticks, verdict.overruns) == (10_001, overruns)
    assert verdict.longest_overrun == pytest.approx(longest, rel=1e-9)
    assert overruns > 10  # more than 0.1 % of the ticks
    assert verdict.max_overrun_fraction == 0.001 and verdict.max_overrun_length == 1e-5
    assert f"{overruns:,} of 10,001 ticks overran" in last


@pytest.mark.slow
def test_a_slow_run_under_a_loose_criterion_kept_real_time(tmp_path: Path) -> None:
    """50 Hz for 0.4 s; any share of overruns allowed, none longer than 1 s (a loaded
    machine may be late by milliseconds, not by a second)."""
    out = tmp_path / "slow.h5"
    flags = ("--max-overrun-fraction", "100 %", "--max-overrun-length", "1 s")
    proc = realtime(sine(tmp_path), out, "--dt", "20 ms", "--duration", "0.4 s", *flags)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last.startswith("  timing verdict: kept real time: "), proc.stdout
    assert "at most 100 % allowed" in last and "at most 1 s allowed" in last
    result = Result.load(out)
    assert result.timing["kept_real_time"] == 1.0
    assert result.timing["max_overrun_fraction"] == 1.0
    assert result.timing["max_overrun_length"] == 1.0


def test_a_virtual_run_has_no_verdict(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "v.h5"
    assert main(["run", str(sine(tmp_path)), "--duration", "0.1 s", "-o", str(out), "-q"]) == 0
    assert "timing verdict" not in capsys.readouterr().out
    assert TimingVerdict.from_timing(Result.load(out).timing) is None


@pytest.mark.parametrize(
    ("flag", "value"),
    [("--max-overrun-fraction", "often"), ("--max-overrun-length", "5")],
)
def test_a_bad_criterion_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flag: str, value: str
) -> None:
    out = tmp_path / "r.h5"
    assert main(["run", str(sine(tmp_path)), "--realtime", "-o", str(out), flag, value]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # not even the recording line: nothing was loaded
    assert captured.err.strip().startswith(f"hybridlab: error: {flag}: got {value!r}")
    assert not out.exists()
