"""What the monitor computes, on a replayed result file whose answers are closed forms;
the command's refusals."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybridlab.contracts import Event
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.monitor.feeds import ReplayFeed
from hybridlab.monitor.process import parse_address
from hybridlab.monitor.scopes import Scopes

ROOT = Path(__file__).resolve().parents[2]
DT = 1e-3
F, AMPLITUDE, DELAY, GAIN = 1.0, 0.02, 0.025, 0.9  # Hz, m, s, –


def _write(path: Path, n: int = 8000) -> Path:
    """An RTHS-like result: d = X sin ωt, the reading at t_i is G X sin ω(t_i − τ) and is
    recorded at sample i − 1 (docs/engine.md "The clock"); a 30 mm limit on it."""
    t = np.arange(n) * DT
    w = 2 * np.pi * F
    target = AMPLITUDE * np.sin(w * t)
    read = GAIN * AMPLITUDE * np.sin(w * (t - DELAY))
    recorded = np.concatenate((read[1:], [GAIN * AMPLITUDE * np.sin(w * (n * DT - DELAY))]))
    lateness = np.linspace(0.0, 1.5 * DT, n)  # uniform: a third beyond dt
    result = Result(
        dt=DT,
        signals={
            "target_displacement_1": target[None],
            "displacement_command_1": 1.1 * target[None],
            "measured_actuator_displacement": recorded[None],
        },
        units=dict.fromkeys(
            ("target_displacement_1", "displacement_command_1", "measured_actuator_displacement"),
            "m",
        ),
        config="",
        method="rths",
        events=[Event(2.0, "limit_trip", "stroke"), Event(7.5, "note", "late")],
        timing={"ticks": float(n)},
        tick_timing={"lateness": lateness, "compute": np.full(n, 0.1 * DT)},
        attributes={
            "limit_use": {
                "stroke": {
                    "channel": "measured_actuator_displacement",
                    "peak": [0.0],
                    "limit": [0.03],
                    "unit": "m",
                    "display_unit": "mm",
                    "display_scale": 1e3,
                },
            }
        },
    )
    result.save(path)
    return path


class Clock:
    """A replay clock the test sets (s)."""

    now = 0.0

    def __call__(self) -> float:
        return self.now


def test_replay_gives_the_closed_forms(tmp_path: Path) -> None:
    clock = Clock()
    feed = ReplayFeed(_write(tmp_path / "r.h5"), speed=2.0, clock=clock)
    scopes = Scopes(feed)
    assert [k["role"] for k in scopes.header()["key"]] == ["target", "command", "measured"]
    clock.now = 1.0  # 2 s of test time replayed: the samples up to t = 2 s
    first = scopes.update()
    assert first["samples"] == 2001 and not first["finished"]
    # the trip at 2.0 s is at the last sample replayed, the note at 7.5 s still to come
    assert [e["kind"] for e in first["events"]] == ["limit_trip"]
    clock.now = 10.0
    last = scopes.update()
    assert last["finished"] and last["samples"] == 8000
    assert [e["kind"] for e in last["events"]] == ["limit_trip", "note"]
    # the points are every 10th sample, and the last one
    t = np.array(first["t"] + last["t"])
    np.testing.assert_allclose(t, np.append(np.arange(0, 8000, 10), 7999) * DT, atol=1e-12)
    # FEI of the last 4 s (four whole periods): the gain and the delay
    fei = last["fei"]
    assert fei["A"] == pytest.approx(GAIN, rel=1e-3)
    assert fei["delay_ms"] == pytest.approx(DELAY * 1e3, rel=1e-3)
    assert fei["f_eq"] == pytest.approx(F, rel=1e-6)
    # the running delay: a point every 0.25 s of test time, whatever the replay's pace;
    # once the window holds 4 s (whole periods) each is the delay
    delays = first["delays"] + last["delays"]
    np.testing.assert_allclose(
        [d["time"] for d in delays], (np.arange(250, 8001, 250) - 1) * DT, atol=1e-12
    )
    for d in delays:
        if d["time"] > 4.0:
            assert d["delay_ms"] == pytest.approx(DELAY * 1e3, rel=1e-3), d
    # running RMS after whole periods: |G e^{−iωτ} − 1| X / √2
    w = 2 * np.pi * F
    closed = abs(GAIN * np.exp(-1j * w * DELAY) - 1) * AMPLITUDE / np.sqrt(2)
    rms = dict(zip(np.round(t, 6), first["rms"] + last["rms"], strict=True))
    assert rms[7.0] == pytest.approx(closed, rel=2e-3)
    # the limit: |x| / 30 mm now and its peak G X / 30 mm
    (bar,) = last["limits"]
    assert bar["peak"] == pytest.approx(GAIN * AMPLITUDE / 0.03, rel=1e-5)
    x_end = GAIN * AMPLITUDE * np.sin(w * (8000 * DT - DELAY))
    assert bar["margin"] == pytest.approx(abs(x_end) / 0.03, rel=1e-9)
    # lateness uniform on [0, 1.5 dt]: 1/1.5 of the ticks in the 20 bins, a third beyond
    counts = np.array(last["histogram"])
    assert counts.sum() == 8000 and last["ticks"] == 8000
    assert counts[-1] == pytest.approx(8000 / 3, abs=2)
    np.testing.assert_allclose(counts[:-1], 8000 / 1.5 / 20, atol=2)
    # an overrun: lateness + 0.1 dt > dt, i.e. lateness > 0.9 dt: 0.6/1.5 of the ticks
    assert last["overruns"] == pytest.approx(8000 * 0.6 / 1.5, abs=2)


def test_bad_speed_and_address_are_refused(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.h5", n=100)
    for speed in (0.0, -1.0, float("nan")):
        with pytest.raises(ConfigError, match="--speed"):
            ReplayFeed(path, speed)
    assert parse_address("8080") == ("127.0.0.1", 8080)
    assert parse_address("0.0.0.0:0") == ("0.0.0.0", 0)
    for text in ("http", "70000", "host:-1"):
        with pytest.raises(HybridlabError, match="PORT or HOST:PORT"):
            parse_address(text)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", *args],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip


@pytest.mark.slow
def test_the_commands_refuse_in_one_line(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.h5", n=100)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        cases = [
            (("monitor", str(tmp_path / "none.h5")), "none.h5"),
            (("monitor", str(path), "--speed", "0"), "--speed"),
            (("monitor", str(path), "--port", "http"), "PORT or HOST:PORT"),
            (("monitor", str(path), "--port", str(port)), f"cannot listen on 127.0.0.1:{port}"),
            (("run", str(ROOT / "examples" / "ifdl_sdof_demo.toml"), "--monitor"), "--realtime"),
        ]
        for args, said in cases:
            proc = _cli(*args)
            assert proc.returncode == 2, (args, proc.stderr)
            assert said in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
