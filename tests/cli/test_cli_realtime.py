"""``hybridlab run --realtime`` and Ctrl-C: paced runs, graceful stops, samples kept."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hybridlab.engine.result import Result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HYBRIDLAB = [sys.executable, "-m", "hybridlab.cli"]


def variant(tmp_path: Path, example: str, *edits: tuple[str, str]) -> Path:
    text = (EXAMPLES / example).read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{len(list(tmp_path.glob('*.toml')))}_{example}"
    path.write_text(text)
    return path


def test_realtime_run_takes_its_duration_and_equals_the_virtual_run(tmp_path: Path) -> None:
    path = variant(tmp_path, "ifdl_sdof_sine.toml", ('duration = "10 s"', 'duration = "2 s"'))
    virtual = tmp_path / "v.h5"
    subprocess.run([*HYBRIDLAB, "run", str(path), "-o", str(virtual)], check=True, timeout=300)
    real = tmp_path / "r.h5"
    t0 = time.perf_counter()
    proc = subprocess.run(
        # the timing verdict is tested on its own (test_cli_realtime_verdict.py); on a busy
        # machine this run may not keep real time, which is not what is tested here
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-o", str(real)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    assert "timing: lateness p50" in proc.stdout
    assert proc.stdout.strip().splitlines()[-1].startswith("  timing verdict: ")
    assert wall > 2.0  # paced: not faster than its duration (the process's time also
    # holds compiling the paced loop, a minute on a fresh checkout: the paced part alone is
    # timing["wall_time"], checked below)
    a, b = Result.load(virtual), Result.load(real)
    assert b.timing["realtime"] == 1.0 and 1.9 < b.timing["wall_time"] < 2.2
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name])


def _interrupt(cmd: list[str], after: float, begun: str) -> tuple[int, str]:
    """SIGINT ``after`` s once the run has started (its line ``begun`` is out: "virtual
    clock: …" once a virtual run's loop is compiled, "real time at …" once a real-time
    loop's clock has started)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    first = ""
    while begun not in first:
        line = proc.stdout.readline()
        assert line, proc.communicate()[1]
        first += line
    time.sleep(after)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, first + out + err


@pytest.mark.slow
def test_ctrl_c_in_real_time_ramps_down_and_keeps_every_sample(tmp_path: Path) -> None:
    path = variant(
        tmp_path,
        "ifdl_sdof_sine.toml",
        ('duration = "10 s"', 'duration = "60 s"'),
        ('washout = "0.1 Hz"', 'washout = "0 Hz"'),  # 000's law: no centring force after
    )
    warm = tmp_path / "warm.h5"
    short = variant(tmp_path, "ifdl_sdof_sine.toml", ('duration = "10 s"', 'duration = "0.1 s"'))
    subprocess.run([*HYBRIDLAB, "run", str(short), "-o", str(warm)], check=True, timeout=300)
    out = tmp_path / "r.h5"
    code, err = _interrupt(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-o", str(out)],
        2.0,
        "real time at",
    )
    assert code == 130, (code, err[-2000:])
    result = Result.load(out)
    kinds = [e.kind for e in result.events]
    assert kinds == ["interrupted"]
    k_stop = round(result.events[0].time / result.dt)
    assert 0 < k_stop < 59_000
    assert result.n_steps == k_stop + 200 + 1  # the default 0.2 s ramp-down is recorded
    assert abs(result["shaker_force"][0, -1]) == 0.0


@pytest.mark.slow
def test_ctrl_c_in_a_virtual_run_keeps_every_sample_so_far(tmp_path: Path) -> None:
    path = variant(
        tmp_path,
        "ifdl_sdof_sine_lab.toml",
        ('duration = "10 s"', 'duration = "20000 s"'),
        ('dt = "1 ms"', 'dt = "1 ms"\nlog_interval = "100 ms"'),
    )
    short = variant(
        tmp_path, "ifdl_sdof_sine_lab.toml", ('duration = "10 s"', 'duration = "0.1 s"')
    )
    subprocess.run([*HYBRIDLAB, "run", str(short), "-o", str(tmp_path / "w.h5")], check=True)
    out = tmp_path / "v.h5"
    code, err = _interrupt([*HYBRIDLAB, "run", str(path), "-o", str(out)], 1.5, "virtual clock")
    assert code == 130, f"exit {code}; the run printed:\n{err[-3000:]}"
    result = Result.load(out)
    assert [e.kind for e in result.events if e.kind == "interrupted"] == ["interrupted"]
    assert 0 < result.n_steps < 200_001
    assert np.all(np.isfinite(result["slab_displacement"]))


@pytest.mark.slow
def test_sigkill_in_real_time_leaves_a_readable_file_up_to_the_last_flush(tmp_path: Path) -> None:
    path = variant(tmp_path, "ifdl_sdof_sine.toml", ('duration = "10 s"', 'duration = "60 s"'))
    out = tmp_path / "killed.h5"
    proc = subprocess.Popen(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    while "real time at" not in proc.stdout.readline():
        pass
    started = time.perf_counter()  # the loop starts right after this line
    time.sleep(3.0)
    proc.kill()
    killed_after = time.perf_counter() - started
    proc.wait(timeout=30)
    time.sleep(1.0)  # the writer notices, writes the rest and closes the file
    result = Result.load(out)
    dt = result.dt
    assert result.n_steps >= (killed_after - 0.5 - 0.3) / dt  # all but the last 0.5 s
    # never more than it can have run: the line reaches this process a little (here up to
    # 0.1 s on a loaded machine) after the child's clock started
    assert result.n_steps <= (killed_after + 0.1) / dt + 1
    assert np.all(np.isfinite(result["slab_displacement"]))
    assert not any(e.kind == "limit_trip" for e in result.events)


def test_a_force_feedback_run_in_real_time_reports_its_loop_timing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The force-feedback controller is discretised for its dt (004): a real-time run says
    whether the loop kept it."""
    from hybridlab.cli import main

    path = variant(
        tmp_path,
        "force_feedback_pluck.toml",
        ("damping_ratio = [0.0, 0.01]", "damping_ratio = 0.01"),
        ('ramp = "2 s"', 'ramp = "0.3 s"'),
        ('hold = "1 s"', 'hold = "0.1 s"'),
        ('duration = "40 s"', 'duration = "0.6 s"'),
    )
    saved = tmp_path / "ff.h5"
    assert main(["run", str(path), "--realtime", "--allow-overruns", "-o", str(saved)]) == 0
    out = capsys.readouterr().out
    assert "loop timing" in out
    assert Result.load(saved).timing["ticks"] == 601
