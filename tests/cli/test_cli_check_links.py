"""``hybridlab check`` across a link, on loopback: against ``lab serve`` (a nominal and a
30 % slower actuator), a raw-frame controller (``lab emulate``) and an OpenFresco target.

These tests pace the check on the wall clock against a server in another process, so they
run alone (tests/conftest.py); the in-process checks are in ``test_cli_check.py``.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_cli import EXAMPLES, ROOT
from test_cli_check import NOMINAL, SERVO, SLOW, hybridlab


def launch(*args: str) -> subprocess.Popen[str]:
    """``hybridlab ARGS --port 0`` in another process."""
    return subprocess.Popen(
        [sys.executable, "-m", "hybridlab.cli", *args, "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip


def port_of(proc: subprocess.Popen[str]) -> int:
    """The loopback port a server started by :func:`launch` prints when it listens."""
    assert proc.stdout is not None
    line = proc.stdout.readline()
    found = re.findall(r"127\.0\.0\.1:(\d+)", line)
    assert found, line + proc.stderr.read() if proc.stderr else line
    return int(found[-1])


def start(*args: str) -> tuple[subprocess.Popen[str], int]:
    """``hybridlab ARGS --port 0`` in another process, and the loopback port it prints."""
    proc = launch(*args)
    return proc, port_of(proc)


@pytest.fixture
def served(tmp_path: Path) -> Iterator[dict[str, int]]:
    """``lab serve`` of the nominal and of the slow actuator, each on a free port."""
    procs = {}
    for name, lab in (("nominal", NOMINAL), ("slow", SLOW)):  # both start at once
        path = tmp_path / f"{name}.toml"
        path.write_text(SERVO.replace("LAB", lab))
        procs[name] = launch("lab", "serve", str(path))
    ports = {name: port_of(proc) for name, proc in procs.items()}
    yield ports
    for proc in procs.values():
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)


def _remote(tmp_path: Path, port: int) -> Path:
    rig = 'rig = { type = "servo_hydraulic", moving_mass = "29.13 kg" }'
    link = f'type = "remote"\nport = {port}\ndeadline = "20 ms"\nmax_lost = 50\n{rig}'
    path = tmp_path / f"remote_{port}.toml"
    path.write_text(SERVO.replace("LAB", link))
    return path


@pytest.mark.slow
def test_served_lab_passes_and_a_30_percent_slower_actuator_fails(
    served: dict[str, int], tmp_path: Path
) -> None:
    short = ["--rest-time", "1 s", "--identification-time", "4 s", "--json"]
    results = {}
    for name, port in served.items():
        out = tmp_path / f"{name}.h5"
        proc = hybridlab("check", str(_remote(tmp_path, port)), "-o", str(out), *short)
        results[name] = proc
    nominal, slow = results["nominal"], results["slow"]
    assert nominal.returncode == 0, nominal.stderr
    data = json.loads(nominal.stdout)
    assert data["side_type"] == "remote" and data["passed"]
    channels = {c["name"]: c for c in data["channels"]}  # the benchmark's noise, no A/D
    assert channels["actuator_displacement"]["noise_rms"] == pytest.approx(1.6e-5, rel=0.1)
    assert channels["specimen_force"]["noise_rms"] == pytest.approx(2.18, rel=0.1)
    assert slow.returncode == 1, slow.stderr
    failed = json.loads(slow.stdout)["failures"]
    assert any(f.startswith("delay mismatch") for f in failed), failed
    assert any(f.startswith("gain mismatch") for f in failed), failed
    assert "hybridlab: check failed: delay mismatch" in slow.stderr
    # the slower actuator lags more and passes less at every judged frequency
    for p in json.loads(slow.stdout)["frequencies"]:
        if p["coherence"] >= 0.9:
            assert p["delay"] > p["model_delay"] and p["gain_db"] < p["model_gain_db"]


@pytest.mark.slow
def test_a_controller_of_raw_udp_frames_is_checked_as_any_side(tmp_path: Path) -> None:
    """``check`` of a ``udp_frames`` test against ``hybridlab lab emulate`` of it (the
    controller in another process): it passes, and the delay it measures through the raw
    frames equals the in-process model's within 0.2 ms."""
    example = EXAMPLES / "ifdl_sdof_sine_udp.toml"
    emulator, port = start("lab", "emulate", str(example))
    try:
        layout = (EXAMPLES / "controllers" / "ifdl_shaker.toml").as_posix()
        text = example.read_text().replace("port = 25000", f"port = {port}")
        path = tmp_path / "udp.toml"
        path.write_text(text.replace('"controllers/ifdl_shaker.toml"', f'"{layout}"'))
        short = ["--rest-time", "1 s", "--identification-time", "4 s", "--json"]
        proc = hybridlab("check", str(path), "-o", str(tmp_path / "udp.h5"), *short)
    finally:
        emulator.send_signal(signal.SIGINT)
        emulator.wait(timeout=10)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["side_type"] == "udp_frames" and data["passed"]
    assert data["delay"] == pytest.approx(data["model_delay"], abs=2e-4)


@pytest.mark.slow
def test_an_openfresco_target_is_checked_as_any_side(tmp_path: Path) -> None:
    """``check`` of an ``openfresco_target`` test against ``lab serve --protocol
    openfresco`` (the target in another process, TCP on loopback): it passes, and the gain
    and delay it measures through the predictor–corrector are the ideal actuator's. The
    target holds its daq at each target (docs/openfresco_target.md), so what ``acquire()``
    reads is the spring at the commanded displacement: 0 dB and no delay; a daq read one
    sample before the target would show 1/1024 s, a step late 10/1024 s."""
    example = EXAMPLES / "rths_sdof_openfresco.toml"
    lab = EXAMPLES / "openfresco_spring_lab.toml"
    target, port = start(
        "lab", "serve", str(lab), "--protocol", "openfresco", "--substeps", "10",
        "--daq", "actuator_displacement,specimen_force",
    )  # fmt: skip
    try:
        path = tmp_path / "openfresco.toml"
        path.write_text(example.read_text().replace("port = 8095", f"port = {port}"))
        short = ["--rest-time", "1 s", "--identification-time", "3 s", "--json"]
        proc = hybridlab("check", str(path), "-o", str(tmp_path / "of.h5"), *short)
    finally:
        target.send_signal(signal.SIGTERM)
        out, err = target.communicate(timeout=20)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["side_type"] == "openfresco_target" and data["passed"], data["failures"]
    assert (data["drive"], data["response"]) == (
        "actuator_displacement_command",
        "actuator_displacement",
    )
    assert data["model_delay"] == pytest.approx(0.0, abs=1e-9)  # the ideal actuator's
    assert data["delay"] == pytest.approx(0.0, abs=1e-6)  # not a sample (9.8e-4 s)
    assert len(data["frequencies"]) >= 3
    for f in data["frequencies"]:
        assert f["gain_db"] == pytest.approx(0.0, abs=0.01), f
        assert f["delay"] == pytest.approx(0.0, abs=1e-6), f
    counters = json.loads(out.strip().splitlines()[-1])
    assert target.returncode == 0, err
    # one session, ended by the FE side's newTarget = −1 (not by the target's watchdog)
    assert counters["sessions"] == 1 and counters["ends"] == 1
