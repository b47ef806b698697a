"""The real-time executor: paced by the wall clock, the same samples as the virtual run."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.realtime import run_realtime, timing_summary
from hybridlab.engine.result import Result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def sine(duration: str, limits: dict | None = None) -> dict:
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = duration
    if limits is not None:
        config["limits"] = limits
    return config


def test_realtime_run_is_paced_and_equals_the_virtual_run(tmp_path: Path) -> None:
    test = prepare(sine("1.5 s"), EXAMPLES)
    virtual = run_virtual(test.method)
    t0 = time.perf_counter()
    real = run_realtime(test.method)
    wall = time.perf_counter() - t0
    assert 1.5 <= wall < 2.5  # 1501 ticks of 1 ms (plus setup), never faster than the clock
    for name in virtual.signals:
        np.testing.assert_array_equal(real[name], virtual[name])
    timing = real.timing
    assert timing["realtime"] == 1.0 and timing["ticks"] == 1501
    for key in ("lateness_p50", "lateness_p99", "lateness_p999", "lateness_max", "overruns"):
        assert key in timing
    assert real.tick_timing["lateness"].shape == (1501,)
    assert np.all(real.tick_timing["lateness"] >= 0) and np.all(real.tick_timing["compute"] > 0)
    loaded = Result.load(real.save(tmp_path / "rt.h5"))
    np.testing.assert_array_equal(loaded.tick_timing["compute"], real.tick_timing["compute"])


def test_limit_trip_in_real_time_ramps_down_within_the_ramp_time() -> None:
    limits = {"preset": "table_5_1", "shaker_velocity": "40 kine", "ramp_time": "0.1 s"}
    test = prepare(sine("4 s", limits), EXAMPLES)
    result = run_realtime(test.method)
    trips = [e for e in result.events if e.kind == "limit_trip"]
    assert len(trips) == 1
    k_trip = round(trips[0].time / result.dt)
    assert result.n_steps == k_trip + 100 + 1  # the 0.1 s ramp is recorded, then it stops
    # the shaker's servo voltage ramps linearly from its value at the trip to 0 V
    volts = result["shaker_command_voltage"][0]
    expected = volts[k_trip] * (1.0 - np.arange(1, 101) / 100)
    np.testing.assert_allclose(volts[k_trip + 1 :], expected, rtol=0, atol=1e-12)
    assert abs(volts[k_trip]) > 0.01 and volts[-1] == 0.0
    # the velocity command ahead of the PID is the method's own: held with the method
    # (engine/safe_stop.py; it never reaches the shaker)
    command = result["shaker_velocity_command"][0]
    np.testing.assert_array_equal(command[k_trip + 1 :], np.full(100, command[k_trip]))
    assert result.timing["wall_time"] < 4.0


def test_timing_summary_counts_ticks_that_end_after_the_next_deadline() -> None:
    lateness = np.array([0.0, 1e-4, 0.0, 5e-4])
    compute = np.array([1e-4, 1e-4, 1.2e-3, 6e-4])
    summary = timing_summary(lateness, compute, 1e-3)
    assert summary["overruns"] == 2.0
    assert summary["lateness_max"] == 5e-4 and summary["compute_max"] == 1.2e-3


def test_ready_is_called_once_right_before_the_clock_starts() -> None:
    test = prepare(sine("1 s"), EXAMPLES)
    called: list[float] = []
    result = run_realtime(test.method, ready=lambda: called.append(time.perf_counter()))
    after = time.perf_counter() - called[0]
    assert len(called) == 1
    assert result.timing["wall_time"] <= after < result.timing["wall_time"] + 0.5


def test_the_live_monitor_names_the_limit_closest_to_tripping() -> None:
    """The margin passed to the live line is max |x|/limit over the value limits at that
    tick, computed here from the recorded truth."""
    limits = {"preset": "table_5_1"}
    test = prepare(sine("0.5 s", limits), EXAMPLES)
    calls: list[tuple[int, tuple[str, float] | None]] = []

    def monitor(k: int, n: int, lateness: float, overruns: int, margin: object) -> None:
        calls.append((k, margin))

    result = run_realtime(test.method, monitor=monitor)
    assert len(calls) >= 4
    bounds = {
        "slab_stroke": ("slab_displacement", 0.10),
        "shaker_stroke": ("shaker_relative_displacement", 0.50),
        "shaker_velocity": ("shaker_relative_velocity", 1.50),
    }
    for k, margin in calls[1:]:
        expected = {
            name: abs(result[channel][0, k]) / bound for name, (channel, bound) in bounds.items()
        }
        name, fraction = margin
        assert name == max(expected, key=expected.__getitem__)
        assert fraction == pytest.approx(expected[name], rel=1e-12)


THREADED_CHILD = """
import threading, time
threading.Thread(target=time.sleep, args=(30,), daemon=True).start()
print("started", flush=True)
time.sleep(30)
"""
"""A helper process with a second thread, as the writer and the monitor have (BLAS pool,
a reader of standard input)."""


def _threaded_child() -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-c", THREADED_CHILD], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None and proc.stdout.readline() == "started\n"
    return proc


def _tids(pid: int) -> list[int]:
    return [int(t.name) for t in Path(f"/proc/{pid}/task").iterdir()]


def test_the_recording_writer_is_moved_off_the_loops_core() -> None:
    """With ``--cpu N`` every thread of a helper process may run anywhere but on core N
    (Linux sets affinity per thread: moving the process's first thread leaves the others)."""
    from hybridlab.engine.realtime import _keep_off

    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        pytest.skip("needs a machine with two CPUs to move a process between")
    proc = _threaded_child()
    try:
        assert len(_tids(proc.pid)) == 2
        _keep_off(proc.pid, cpus[-1])
        assert [os.sched_getaffinity(t) for t in _tids(proc.pid)] == [set(cpus[:-1])] * 2
    finally:
        proc.kill()
        proc.wait()


def test_the_monitor_process_gives_way_to_the_loop() -> None:
    """Every thread of the monitor process runs GIVE_WAY niceness steps below the loop."""
    from hybridlab.engine.realtime import GIVE_WAY, _give_way

    ours = os.getpriority(os.PRIO_PROCESS, 0)
    proc = _threaded_child()
    try:
        _give_way(proc.pid)
        niceness = [os.getpriority(os.PRIO_PROCESS, t) for t in _tids(proc.pid)]
        assert niceness == [min(19, ours + GIVE_WAY)] * 2
    finally:
        proc.kill()
        proc.wait()
