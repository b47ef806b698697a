"""The live monitor beside a real real-time run: off the loop's core and below its
priority (benchmarks/monitor_cost.py measures what is left of its cost)."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest

from hybridlab.config import prepare
from hybridlab.engine.realtime import GIVE_WAY, run_realtime
from hybridlab.monitor.process import LiveMonitor

LAB = Path(__file__).resolve().parents[2] / "examples" / "ifdl_sdof_sine_lab.toml"


def _threads(pid: int) -> list[int]:
    return [int(t.name) for t in Path(f"/proc/{pid}/task").iterdir()]


@pytest.mark.slow
def test_the_monitor_runs_off_the_loops_core_and_below_it(tmp_path: Path) -> None:
    """With ``--cpu N``, every thread of the monitor process (its server, its reader of
    standard input, numpy's pool) may run anywhere but on core N, at GIVE_WAY niceness
    steps below the loop, from before the clock starts."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        pytest.skip("needs a machine with two CPUs to keep the monitor off the loop's one")
    config = tomllib.loads(LAB.read_text())
    config["excitation"]["duration"] = "0.3 s"
    test = prepare(config, LAB.parent)
    live = LiveMonitor("127.0.0.1", 0, "beside the loop")
    seen: dict[str, list] = {}

    def ready() -> None:  # the clock starts next: the monitor is where it will stay
        assert live.process is not None
        tids = _threads(live.process.pid)
        seen["affinity"] = [os.sched_getaffinity(t) for t in tids]
        seen["niceness"] = [os.getpriority(os.PRIO_PROCESS, t) for t in tids]
        seen["loop"] = [os.sched_getaffinity(0)]

    ours = os.getpriority(os.PRIO_PROCESS, 0)
    try:
        result = run_realtime(
            test.method, stream_to=tmp_path / "run.h5", live=live, ready=ready,
            affinity=cpus[-1], config=test.config_text,
        )  # fmt: skip
    finally:
        os.sched_setaffinity(0, cpus)  # the run pinned this process to the loop's core
    assert seen["loop"] == [{cpus[-1]}]
    assert len(seen["affinity"]) >= 2  # the server and its reader of standard input
    assert seen["affinity"] == [set(cpus[:-1])] * len(seen["affinity"])
    assert seen["niceness"] == [min(19, ours + GIVE_WAY)] * len(seen["niceness"])
    assert result.timing["affinity_granted"] == 1.0
    assert result.tick_timing["lateness"].size == result.n_steps  # every tick was timed
