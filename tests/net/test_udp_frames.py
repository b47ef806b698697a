"""``[lab] type = "udp_frames"`` against a controller in another process (loopback).

The IFDL rig's fields are in SI units: its A/D and D/A converters turn a one-ulp difference
of a unit conversion into a whole quantisation step, so only an exact transport (f64, SI)
can equal the virtual run; the servo-hydraulic rig has none and its fields are in mm.

The controller is tests/net/raw_controller.py: its own copy of the layouts below, packed
and unpacked with :mod:`struct`, around the same virtual rig. A run through it must equal
the in-process virtual run of the same test to 1e-12 when no frame is lost; its loss and
late counts must equal what the controller did.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.engine.executor import EXIT_TRIP, exit_status, run_virtual
from hybridlab.engine.realtime import run_realtime

EXAMPLES = Path(__file__).parents[2] / "examples"
CONTROLLER = Path(__file__).with_name("raw_controller.py")


def _field(name: str, kind: str = "f64", **extra: object) -> dict[str, object]:
    return {"name": name, "type": kind, **extra}


SEQ = _field("sequence", "u32", role="sequence")
IFDL_FRAMES = {
    "name": "ifdl_test",
    "command": [
        SEQ,
        _field("status", "u32", role="status"),
        _field("shaker_command_voltage", unit="V", range=["-10 V", "10 V"]),
        _field("damper_current", unit="A", range=["0 A", "2 A"]),
    ],
    "measurement": [
        SEQ,
        _field("status", "u32", role="status"),
        *(
            _field(name, unit=unit)
            for name, unit in (
                ("slab_displacement", "m"),
                ("slab_velocity", "m/s"),
                ("slab_acceleration", "m/s^2"),
                ("damper_force", "N"),
                ("damper_current", "A"),
                ("shaker_force", "N"),
                ("shaker_relative_velocity", "m/s"),
                ("shaker_relative_displacement", "m"),
                ("shaker_command_voltage", "V"),
            )
        ),
        *(
            _field(f"true_{name}", channel=name, unit=unit, truth=True)
            for name, unit in (
                ("slab_displacement", "m"),
                ("slab_velocity", "m/s"),
                ("slab_acceleration", "m/s^2"),
                ("damper_force", "N"),
                ("shaker_relative_velocity", "m/s"),
                ("shaker_relative_displacement", "m"),
            )
        ),
    ],
}
SERVO_FRAMES = {
    "name": "servo_test",
    "byte_order": "big",
    "command": [
        SEQ,
        _field("heartbeat", "u32", role="heartbeat"),
        _field("actuator_displacement_command", unit="mm", range=["-50 mm", "50 mm"]),
    ],
    "measurement": [
        SEQ,
        _field("heartbeat", "u32", role="heartbeat"),
        _field("actuator_displacement", unit="mm"),
        _field("actuator_velocity", unit="mm/s"),
        _field("specimen_force", unit="N"),
        _field("true_displacement", channel="actuator_displacement", unit="mm", truth=True),
        _field("true_force", channel="specimen_force", unit="N", truth=True),
    ],
}


def udp_test_file(
    example: str,
    frames: dict,
    tmp_path: Path,
    duration: str,
    records: Path | None = None,
    **lab: object,
) -> tuple[Path, dict]:
    """The example with its ``[lab]`` behind a controller of ``frames`` (port set later);
    a record it reads is taken from ``records``."""
    config = tomllib.loads((EXAMPLES / example).read_text())
    config["run"]["duration"] = duration
    rig = config["lab"]
    config["lab"] = {"type": "udp_frames", "rig": rig, "frames": frames, "port": 1, **lab}
    if records is not None:
        config["excitation"]["path"] = str(records / config["excitation"]["path"])
    path = tmp_path / example
    path.write_text(tomli_w.dumps(config))
    return path, config


@pytest.fixture
def controller() -> Iterator[Callable[..., tuple[subprocess.Popen, int]]]:
    """``controller(TEST, LAYOUT, *flags)``: raw_controller.py on a free port."""
    started: list[subprocess.Popen] = []

    def start(path: Path, layout: str, *flags: str) -> tuple[subprocess.Popen, int]:
        proc = subprocess.Popen(
            [sys.executable, str(CONTROLLER), str(path), layout, *flags],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append(proc)
        assert proc.stdout is not None
        line = proc.stdout.readline()
        if "listening at" not in line:
            raise AssertionError(f"the controller did not start: {line}{proc.communicate()[1]}")
        return proc, int(line.rsplit(":", 1)[1])

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def counts(proc: subprocess.Popen) -> dict:
    """The controller's own counts (it prints them when stopped)."""
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=10)
    return json.loads(out.strip().splitlines()[-1])


def assert_same_run(udp: object, virtual: object) -> None:
    assert udp.n_steps == virtual.n_steps
    assert set(udp.signals) == set(virtual.signals)
    for name, values in virtual.signals.items():
        scale = max(np.max(np.abs(values)), 1e-300)
        np.testing.assert_allclose(udp.signals[name], values, rtol=0, atol=1e-12 * scale,
                                   err_msg=name)  # fmt: skip


@pytest.mark.slow
def test_ifdl_sine_lab_through_raw_frames_equals_the_virtual_run(tmp_path, controller):
    path, _ = udp_test_file("ifdl_sdof_sine_lab.toml", IFDL_FRAMES, tmp_path, "2 s")
    proc, port = controller(path, "ifdl")
    test = load_test(path, {"lab": {"port": port}})
    udp = run_realtime(test.method, test.n_steps, paced=False)
    assert exit_status(udp) == 0
    virtual = run_virtual(load_test(EXAMPLES / "ifdl_sdof_sine_lab.toml",
                                    {"run": {"duration": "2 s"}}).method)  # fmt: skip
    assert np.max(np.abs(virtual.signals["slab_displacement"])) > 1e-4  # a test that moves
    assert_same_run(udp, virtual)
    assert udp.timing["frames_lost"] == 0 and udp.timing["frames_late"] == 0
    assert udp.timing["frames_sent"] == test.n_steps + 1  # and the frame at rest
    assert "[[measurement]]" in udp.attributes["controller_layout"]
    assert counts(proc)["steps"] == test.n_steps


@pytest.mark.slow
def test_rths_benchmark_case1_through_raw_frames_equals_the_virtual_run(
    tmp_path, controller, records_dir
):
    path, config = udp_test_file(
        "rths_benchmark_case1.toml", SERVO_FRAMES, tmp_path, "1 s", records_dir
    )
    proc, port = controller(path, "servo")
    test = load_test(path, {"lab": {"port": port}})
    udp = run_realtime(test.method, test.n_steps, paced=False)
    assert exit_status(udp) == 0
    original = tomllib.loads((EXAMPLES / "rths_benchmark_case1.toml").read_text())
    original["run"]["duration"] = "1 s"
    original["excitation"]["path"] = config["excitation"]["path"]
    (tmp_path / "virtual.toml").write_text(tomli_w.dumps(original))
    virtual = run_virtual(load_test(tmp_path / "virtual.toml").method)
    assert np.max(np.abs(virtual.signals["specimen_force"])) > 1.0
    assert_same_run(udp, virtual)
    assert udp.timing["frames_lost"] == 0 and udp.timing["frames_stale"] == 0
    counts(proc)


@pytest.mark.slow
def test_paced_at_1024_hz_the_lost_and_late_counts_are_the_controllers(tmp_path, controller):
    # a deadline beyond any stall of a busy machine: what the controller does is tested, not
    # the load (a frame it holds back comes only after the next command, whatever the wait)
    path, _ = udp_test_file("ifdl_sdof_sine_lab.toml", IFDL_FRAMES, tmp_path, "1.5 s",
                            deadline="100 ms", watchdog="1 s")  # fmt: skip
    proc, port = controller(path, "ifdl", "--drop", "97", "--delay", "131")
    test = load_test(path, {"lab": {"port": port}, "run": {"dt": "0.9765625 ms"}})
    result = run_realtime(test.method, test.n_steps)
    theirs = counts(proc)
    assert theirs["dropped"] > 10 and theirs["delayed"] > 5
    t = result.timing
    assert (t["frames_lost"], t["frames_late"]) == (
        theirs["dropped"] + theirs["delayed"],
        theirs["delayed"],
    )
    assert exit_status(result) == 0


@pytest.mark.slow
def test_a_measurement_frame_of_another_size_is_refused_after_the_safe_stop(
    tmp_path, controller, capsys
):
    path, _ = udp_test_file("ifdl_sdof_sine_lab.toml", IFDL_FRAMES, tmp_path, "1 s")
    proc, port = controller(path, "ifdl", "--extra")
    (tmp_path / "pointed.toml").write_text(path.read_text().replace("port = 1", f"port = {port}"))
    status = main(["run", str(tmp_path / "pointed.toml"), "--realtime", "-q",
                   "-o", str(tmp_path / "out.h5"), "--allow-overruns"])  # fmt: skip
    err = capsys.readouterr().err
    assert status == EXIT_TRIP
    assert len(err.strip().splitlines()) == 1
    assert "link to the controller" in err
    assert "sent a 136-byte measurement frame where layout 'ifdl_test' has 128 bytes" in err
    theirs = counts(proc)
    # the safe stop reached the controller: the status word says so, the last command is rest
    assert theirs["last"]["status"][-1] == 2
    assert theirs["last"]["values"][-1] == [0.0, 0.0]
    # every tick sent the ramp, none more: the 0.2 s ramp of [limits] at 1 ms
    assert theirs["steps"] == 201 and "after 201 samples" in err


@pytest.mark.slow
def test_run_emulate_dry_runs_the_example_against_its_emulated_controller(tmp_path, capsys):
    from hybridlab.engine.result import Result

    out = tmp_path / "dry.h5"
    status = main(["run", str(EXAMPLES / "ifdl_sdof_sine_udp.toml"), "--emulate", "-q",
                   "--duration", "0.5 s", "-o", str(out)])  # fmt: skip
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert "the virtual clock (an emulated controller)" in printed
    result = Result.load(out)
    assert result.timing["frames_lost"] == 0 and result.timing["frames_sent"] == 502
    assert result.attributes["controller_frame_bytes"] == [24, 80]
    assert 'name = "ifdl_shaker"' in result.attributes["controller_layout"]


@pytest.mark.slow
def test_a_polling_emulator_answers_every_frame_as_the_sleeping_one() -> None:
    """``lab emulate --spin`` (polling its socket) and ``lab emulate`` (sleeping in its
    receive): the example's runs through them are the same, frame for frame."""
    from hybridlab.net.controller_emulator import Emulated

    example = EXAMPLES / "ifdl_sdof_sine_udp.toml"
    runs = []
    for extra in ((), ("--spin",)):
        with Emulated(example, extra=extra) as lab:
            test = load_test(example, {"lab": lab, "run": {"duration": "0.5 s"}})
            runs.append(run_realtime(test.method, test.n_steps, paced=False))
    for run in runs:
        assert run.timing["frames_lost"] == 0 and run.timing["frames_sent"] == test.n_steps + 1
    assert np.ptp(runs[0].signals["slab_displacement"]) > 0  # a run that moves
    assert_same_run(runs[1], runs[0])


@pytest.mark.slow
def test_a_check_whose_link_faults_fails_and_names_the_fault(tmp_path, controller, capsys):
    """``check`` against a controller that answers in frames of another size: the
    identification cannot run, so the check fails (exit 1) naming the link fault, instead
    of passing with nothing identified."""
    path, _ = udp_test_file("ifdl_sdof_sine_lab.toml", IFDL_FRAMES, tmp_path, "1 s")
    _, port = controller(path, "ifdl", "--extra")
    pointed = tmp_path / "pointed.toml"
    pointed.write_text(path.read_text().replace("port = 1", f"port = {port}"))
    status = main(["check", str(pointed), "-o", str(tmp_path / "check.h5"), "--json",
                   "--rest-time", "0.5 s", "--identification-time", "1 s"])  # fmt: skip
    out = capsys.readouterr().out
    data = json.loads(out)
    assert status == 1 and not data["passed"], out
    assert any("a fault of the link to the controller" in f for f in data["failures"]), out
