"""``hybridlab lab serve`` in a second process, over loopback UDP, against the in-process lab."""

from __future__ import annotations

import copy
import json
import signal
import subprocess
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.realtime import run_realtime
from hybridlab.errors import HybridlabError

Server = tuple[subprocess.Popen, int]
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
LAB_TEST = EXAMPLES / "ifdl_sdof_sine_lab.toml"
RATE_DT = "0.9765625 ms"  # 1024 Hz


def lab_test(duration: str) -> dict:
    """The shaker-lab IFDL test at 1024 Hz, shortened."""
    config = tomllib.loads(LAB_TEST.read_text())
    config["run"]["dt"] = RATE_DT
    config["excitation"]["duration"] = duration
    return config


def served(config: dict, port: int, **link: object) -> dict:
    """The same test with its lab replaced by the remote lab at ``port``."""
    remote = copy.deepcopy(config)
    remote["lab"] = {"type": "remote", "port": port, "rig": config["lab"], **link}
    return remote


@pytest.fixture
def lab_server(tmp_path: Path, serve: Callable[..., Server]) -> Server:
    """``hybridlab lab serve`` of the 1024 Hz shaker lab in its own process."""
    path = tmp_path / "lab.toml"
    path.write_text(LAB_TEST.read_text().replace('dt = "1 ms"', f'dt = "{RATE_DT}"'))
    return serve("lab", "serve", str(path))


def counters(proc: subprocess.Popen) -> dict[str, int]:
    """Stop the server; its frame counters (the JSON line it prints at the end)."""
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.slow
def test_remote_lab_at_1024_hz_equals_the_in_process_lab(
    lab_server: Server,
) -> None:
    proc, port = lab_server
    config = lab_test("2 s")
    local = run_virtual(prepare(config, EXAMPLES).method)
    # a deadline far beyond any stall of a busy machine: the protocol, not the load, is tested
    remote = run_realtime(prepare(served(config, port, deadline="250 ms"), EXAMPLES).method)
    assert remote.timing["frames_lost"] == 0
    assert remote.n_steps == local.n_steps == 2049
    for name in local.signals:  # no latency in samples: the server answers tick k with k
        np.testing.assert_array_equal(remote[name], local[name], err_msg=name)
    rtt = remote.tick_timing["round_trip"]
    assert rtt.shape == (2049,) and np.all(rtt > 0)
    assert remote.timing["round_trip_p50"] == pytest.approx(np.median(rtt))
    assert np.all(remote.tick_timing["exchange"] >= rtt)  # the exchange holds the round trip
    seen = counters(proc)
    assert seen["steps"] == 2049 and seen["sessions"] == 1
    assert seen["frames"] == 2049 + 3  # every command, the two HELLOs and the BYE


@pytest.mark.slow
def test_a_dead_lab_trips_the_watchdog_and_stops_at_once(
    lab_server: Server,
) -> None:
    proc, port = lab_server
    config = served(lab_test("3 s"), port, deadline="10 ms", max_lost=3)
    config["limits"]["ramp_time"] = "50 ms"
    test = prepare(config, EXAMPLES)
    lost_from = 512

    class Killer:
        """Stops the server half a second into the run (a monitor is called every 0.1 s)."""

        def __call__(self, k: int, n: int, lateness: float, overruns: int, margin: object) -> None:
            if k >= lost_from and proc.poll() is None:
                proc.kill()
                proc.wait()

    result = run_realtime(test.method, monitor=Killer())
    trips = [e for e in result.events if e.kind == "communication_loss"]
    assert len(trips) == 1
    k_trip = round(trips[0].time / result.dt)
    lost = result.tick_timing["lost"]
    assert lost[k_trip] == 1 and np.all(lost[k_trip - 2 : k_trip + 1] == 1)  # 3 in a row
    assert k_trip >= lost_from  # the lab died at tick 612 (the monitor's call after 512)
    # no ramp over the dead link (the lab ramps on its own watchdog): the run ends there
    assert result.n_steps == k_trip + 1
    assert any(e.kind == "frames_lost" for e in result.events)


def test_a_lab_of_another_dt_refuses_the_session(
    lab_server: Server,
) -> None:
    proc, port = lab_server
    config = lab_test("1 s")
    config["run"]["dt"] = "1 ms"
    test = prepare(served(config, port), EXAMPLES)
    with pytest.raises(HybridlabError, match=r"dt = 0\.976562 ms"):
        run_realtime(test.method)
    assert counters(proc)["refused"] == 1


@pytest.mark.slow
def test_a_virtual_run_of_a_remote_lab_equals_the_in_process_lab(lab_server: Server) -> None:
    """A virtual run steps the remote lab on a virtual clock: each tick waits for its frame,
    and the samples are the in-process lab's."""
    _, port = lab_server
    config = lab_test("0.5 s")
    local = run_virtual(prepare(config, EXAMPLES).method)
    remote = run_virtual(prepare(served(config, port, deadline="1 s"), EXAMPLES).method)
    assert remote.timing["frames_lost"] == 0 and "lateness_p50" not in remote.timing
    assert remote.n_steps == local.n_steps == 513
    for name in local.signals:
        np.testing.assert_array_equal(remote[name], local[name], err_msg=name)
