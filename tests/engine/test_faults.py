"""Every stop reaches the hardware; a recording cannot fail quietly; bad run-time input.

The physical command channel of the IFDL shaker lab is ``shaker_command_voltage``, the
servo voltage that drives the shaker (000 Eq. 4.7); its rest value is 0 V. After every
kind of stop the recorded voltage must follow the lab's own ramp from the value it applied
last before the stop, ``u_j = u_held (1 − j/R)`` for ``j = 1 … R`` (``R`` the ticks of
``limits.ramp_time``), and end at exactly 0 V — whatever the method computes meanwhile
(its PID would go on driving the shaker). The ramp is checked against that closed form,
written here from the equation, not from the code's output.

Every case runs the real thing: ``hybridlab`` in its own process, real signals (SIGINT,
SIGKILL, SIGSTOP), a real UDP lab server, a real writer process, real full file systems
(a tmpfs mounted in a private mount namespace, when the machine lets this process mount).
"""

from __future__ import annotations

import json
import os
import re
import resource
import select
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.loop import distinct_digits
from hybridlab.engine.result import Result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HYBRIDLAB = [sys.executable, "-m", "hybridlab.cli"]
RAMP = 0.05
"""Ramp time of these tests (s): 50 ticks at 1 ms."""
R = round(RAMP / 1e-3)
WATCHDOG = 0.2
"""Silence after which the served lab rests (s)."""


def lab_test(tmp_path: Path, duration: str, limits: dict | None = None, **lab: object) -> Path:
    """The IFDL shaker-lab sine test of ``duration``, ramp time :data:`RAMP`, as a file."""
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = duration
    config["limits"] = {"preset": "table_5_1", **(limits or {}), "ramp_time": f"{RAMP} s"}
    if lab:
        config["lab"] = {"type": "remote", "rig": config["lab"], **lab}
    path = tmp_path / f"test_{len(list(tmp_path.glob('*.toml')))}.toml"
    path.write_bytes(tomli_w.dumps(config).encode())
    return path


def assert_ramped_to_rest(result: Result, kind: str, atol: float = 1e-12) -> None:
    """The stop event ``kind`` is there; from its tick ``k`` the shaker voltage follows
    ``u_k (1 − j/R)`` (to ``atol``) and is exactly 0 V within ``R + 2`` ticks, to the end of
    the record."""
    stops = [e for e in result.events if e.kind == kind]
    assert len(stops) == 1, result.events
    k = round(stops[0].time / result.dt)
    ticks = round(RAMP / result.dt)
    volts = result["shaker_command_voltage"][0]
    assert abs(volts[k]) > 0.01, "the test must stop while the shaker is driven"
    expected = volts[k] * (1.0 - np.arange(1, ticks + 1) / ticks)
    np.testing.assert_allclose(volts[k + 1 : k + ticks + 1], expected, rtol=0, atol=atol)
    assert volts[-1] == 0.0 and np.all(volts[k + ticks :] == 0.0)
    assert result.n_steps - 1 <= k + ticks + 2


def event_of(result: Result, kind: str) -> object:
    return next(e for e in result.events if e.kind == kind)


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*HYBRIDLAB, *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def one_line(stderr: str) -> str:
    """The only line on stderr (no traceback)."""
    lines = stderr.strip().splitlines()
    assert "Traceback" not in stderr and len(lines) == 1, stderr
    return lines[0]


def started(cmd: list[str]) -> subprocess.Popen[str]:
    """``cmd`` running, once its loop has started (it printed "real time at")."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    for line in proc.stdout:
        if "real time at" in line:
            return proc
    raise AssertionError(proc.communicate()[1])


def writer_of(proc: subprocess.Popen[str]) -> int:
    """The pid of the recording writer, the child process of ``proc``."""
    children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    for pid in children:
        if b"hybridlab.engine.recording" in Path(f"/proc/{pid}/cmdline").read_bytes():
            return int(pid)
    raise AssertionError(f"no writer among {children}")


def test_a_limit_trip_ramps_the_shaker_voltage_and_equals_the_virtual_run(
    tmp_path: Path,
) -> None:
    path = lab_test(tmp_path, "3 s", {"channels": {"slab_displacement": "0.3 cm"}})
    out = tmp_path / "trip.h5"
    proc = run_cli("run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out))
    assert proc.returncode == 3
    assert "run stopped by a limit trip" in one_line(proc.stderr)
    real = Result.load(out)
    assert_ramped_to_rest(real, "limit_trip")
    # the trip message shows the excess: value and limit print differently, value > limit
    shown = re.findall(r"([\d.e+-]+) m exceeds the limit ([\d.e+-]+) m", real.events[0].message)
    assert shown and float(shown[0][0]) > float(shown[0][1]) == pytest.approx(0.003)
    virtual = run_virtual(prepare(tomllib.loads(path.read_text()), EXAMPLES).method)
    for name in virtual.signals:  # the same stop in a virtual run, sample for sample
        np.testing.assert_array_equal(real[name], virtual[name], err_msg=name)


def test_trip_values_print_with_the_digits_that_tell_them_apart() -> None:
    assert distinct_digits(0.0030000123, 0.003) == ("0.00300001", "0.003")
    assert distinct_digits(0.01, 0.008) == ("0.01", "0.008")


@pytest.mark.slow
def test_an_interrupt_ramps_the_shaker_voltage_to_rest(tmp_path: Path) -> None:
    path = lab_test(tmp_path, "60 s")
    out = tmp_path / "int.h5"
    proc = started(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out)]
    )
    time.sleep(1.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "run stopped by an interrupt" in one_line(err)
    assert_ramped_to_rest(Result.load(out), "interrupted")


@pytest.mark.slow
def test_an_overrun_abort_ramps_the_shaker_voltage_to_rest(tmp_path: Path) -> None:
    # at dt = 2 µs every tick overruns (the loop's own Python bookkeeping takes longer)
    path = lab_test(tmp_path, "0.4 s")
    out = tmp_path / "overrun.h5"
    proc = run_cli(
        "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out), "--dt", "2 us",
        "--overrun", "abort", "--max-overruns", "100000",
    )  # fmt: skip
    assert proc.returncode == 130
    assert "run stopped by too many consecutive overruns" in one_line(proc.stderr)
    assert_ramped_to_rest(Result.load(out), "overrun_abort")


@pytest.mark.slow
def test_a_killed_writer_stops_the_run_with_the_ramp_and_keeps_every_sample(
    tmp_path: Path,
) -> None:
    path = lab_test(tmp_path, "60 s")
    out = tmp_path / "writer.h5"
    proc = started(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out)]
    )
    time.sleep(1.0)
    os.kill(writer_of(proc), signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 6
    assert "run stopped by a failure of the recording" in one_line(err)
    result = Result.load(out)
    assert_ramped_to_rest(result, "recording_failed")
    assert "killed by signal 9" in event_of(result, "recording_failed").message
    assert np.all(np.isfinite(result["slab_displacement"]))  # every tick up to the stop
    assert run_cli("indices", str(out)).returncode == 0


@pytest.mark.slow
def test_a_recording_cut_off_with_its_run_opens_with_a_note(tmp_path: Path) -> None:
    path = lab_test(tmp_path, "60 s")
    out = tmp_path / "cut.h5"
    proc = started(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out)]
    )
    time.sleep(1.5)
    os.kill(writer_of(proc), signal.SIGKILL)  # nothing left to close the file
    proc.kill()
    proc.communicate(timeout=30)
    indices = run_cli("indices", str(out))
    assert indices.returncode == 0, indices.stderr
    result = Result.load(out)
    assert [e.kind for e in result.events] == ["cut_short"]
    n = result.n_steps
    assert n >= 1000 and f"cut short at tick {n}" in result.events[0].message


INJECT = """
import sys
from types import SimpleNamespace

import hybridlab.engine.realtime as realtime
from hybridlab.cli import main

prepare_run = realtime.prepare_run


def prepare_with_a_fault(*args, **kwargs):
    run = prepare_run(*args, **kwargs)
    loop = run.loop
    raised = []

    def side_tick(k, *rest):
        if k == {at} and not raised:
            raised.append(k)
            raise RuntimeError("injected fault in the exchange")
        return loop.side_tick(k, *rest)

    run.loop = SimpleNamespace(
        begin_tick=loop.begin_tick, side_tick=side_tick, end_tick=loop.end_tick
    )
    return run


realtime.prepare_run = prepare_with_a_fault
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_an_exception_in_the_loop_is_an_event_and_the_safe_stop(tmp_path: Path) -> None:
    path = lab_test(tmp_path, "10 s")
    out = tmp_path / "fault.h5"
    script = tmp_path / "inject.py"
    script.write_text(INJECT.replace("{at}", "1500"))
    proc = subprocess.run(
        [
            sys.executable,
            str(script),
            "run",
            str(path),
            "--realtime",
            "--allow-overruns",
            "-q",
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 6
    assert "run stopped by an exception in the real-time loop" in one_line(proc.stderr)
    result = Result.load(out)
    assert_ramped_to_rest(result, "loop_exception")
    event = event_of(result, "loop_exception")
    assert "RuntimeError: injected fault in the exchange" in event.message
    assert round(event.time / result.dt) == 1499  # the last tick the lab completed


def serve(tmp_path: Path, *args: str) -> tuple[subprocess.Popen[str], int]:
    """``hybridlab lab serve`` of the shaker lab, watchdog :data:`WATCHDOG`, ramp
    :data:`RAMP`."""
    proc = subprocess.Popen(
        [
            *HYBRIDLAB, "lab", "serve", str(EXAMPLES / "ifdl_sdof_sine_lab.toml"),
            "--port", "0", "--watchdog", f"{WATCHDOG} s", "--ramp-time", f"{RAMP} s", *args,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    assert proc.stdout is not None
    line = proc.stdout.readline()
    return proc, int(re.findall(r"127\.0\.0\.1:(\d+)", line)[-1])


def next_rest(proc: subprocess.Popen[str], timeout: float) -> dict:
    """The next rest the server reports (its JSON line), within ``timeout`` s."""
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, "the lab did not rest"
    return json.loads(proc.stdout.readline())["rest"]


def assert_lab_ramp(rest: dict) -> None:
    """The server's own record: the voltage ramps linearly over R ticks to exactly 0 V."""
    applied = np.array(rest["applied"])
    assert applied.shape == (R, 2)
    held = applied[0, 0] / (1.0 - 1.0 / R)
    assert held != 0.0  # the lab was driven when its test fell silent
    np.testing.assert_allclose(applied[:, 0], held * (1.0 - np.arange(1, R + 1) / R), atol=1e-12)
    assert np.all(applied[-1] == 0.0)


@pytest.mark.slow
def test_a_killed_client_leaves_the_lab_at_rest_within_watchdog_and_ramp(
    tmp_path: Path,
) -> None:
    server, port = serve(tmp_path)
    try:
        path = lab_test(tmp_path, "60 s", port=port, deadline="250 ms")
        out = str(tmp_path / "killed.h5")
        client = started(
            [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", out]
        )
        time.sleep(1.0)
        client.kill()
        killed = time.monotonic()
        client.communicate(timeout=30)
        rest = next_rest(server, 10.0)
        noticed = time.monotonic() - killed
        assert_lab_ramp(rest)
        assert rest["silent_for"] < WATCHDOG + 0.1  # the watchdog, polled every 50 ms
        assert rest["took"] < RAMP + 0.05  # the ramp on the lab's own clock
        assert noticed < WATCHDOG + RAMP + 1.0  # (the last part: this busy machine's slack)
    finally:
        server.send_signal(signal.SIGTERM)
        out, _ = server.communicate(timeout=10)
    assert json.loads(out.strip().splitlines()[-1])["rests"] == 1


@pytest.mark.slow
def test_a_trip_against_a_remote_lab_sends_the_ramp(tmp_path: Path) -> None:
    server, port = serve(tmp_path)
    try:
        limits = {"channels": {"slab_displacement": "0.3 cm"}}
        path = lab_test(tmp_path, "3 s", limits, port=port, deadline="250 ms")
        out = tmp_path / "remote_trip.h5"
        proc = run_cli("run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out))
        assert proc.returncode == 3
        assert "run stopped by a limit trip" in one_line(proc.stderr)
        # the client sends the ramp (STOP frames); the lab ramps the voltage it applied
        # last, after its D/A, as in process: the closed form to 1e-12
        assert_ramped_to_rest(Result.load(out), "limit_trip")
    finally:
        server.send_signal(signal.SIGTERM)
        server.communicate(timeout=10)


@pytest.mark.slow
def test_a_lost_link_stops_at_once_and_the_lab_rests_on_its_watchdog(tmp_path: Path) -> None:
    server, port = serve(tmp_path)
    try:
        path = lab_test(tmp_path, "60 s", port=port, deadline="10 ms", max_lost=3)
        out = tmp_path / "lost.h5"
        client = started(
            [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out)]
        )
        time.sleep(1.0)
        server.send_signal(signal.SIGSTOP)  # the link is dead: nothing answers
        stopped = time.monotonic()
        _, err = client.communicate(timeout=60)
        took = time.monotonic() - stopped
        assert client.returncode == 3
        assert "run stopped by the loss of the link to the physical side" in one_line(err)
        result = Result.load(out)
        kinds = [e.kind for e in result.events]
        assert "communication_loss" in kinds and "limit_trip" not in kinds
        k = round(next(e for e in result.events if e.kind == "communication_loss").time / 1e-3)
        assert result.n_steps == k + 1  # no ramp sent over the dead link
        assert took < 5.0  # three lost frames of 10 ms, then the result is saved
        server.send_signal(signal.SIGCONT)
        assert_lab_ramp(next_rest(server, 10.0))  # the lab's own record
    finally:
        server.send_signal(signal.SIGCONT)
        server.send_signal(signal.SIGTERM)
        server.communicate(timeout=10)


def in_mount_namespace(script: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    """``script`` (sh) in a private mount namespace, where it may mount a small tmpfs;
    skipped where this process may not make one (no root)."""
    if shutil.which("unshare") is None:
        pytest.skip("no unshare(1) to make a private mount namespace")
    probe = subprocess.run(
        ["unshare", "-m", "sh", "-c", f"mount -t tmpfs -o size=1m tmpfs {tmp_path}"],
        capture_output=True,
        check=False,
    )
    if probe.returncode != 0:
        pytest.skip("mounting a tmpfs needs root: " + probe.stderr.decode().strip())
    return subprocess.run(
        ["unshare", "-m", "sh", "-c", script],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@pytest.mark.slow
def test_a_disk_that_fills_during_the_run_stops_it_with_the_ramp(tmp_path: Path) -> None:
    path = lab_test(tmp_path, "10 s")
    disk = tmp_path / "disk"
    disk.mkdir()
    kept = tmp_path / "kept.h5"
    cli = " ".join(HYBRIDLAB)
    script = textwrap.dedent(f"""
        mount -t tmpfs -o size=4m tmpfs {disk} || exit 99
        (until grep -q "real time at" {tmp_path}/out.txt 2>/dev/null; do sleep 0.1; done
         sleep 1; cat /dev/zero > {disk}/filler 2>/dev/null) &
        {cli} run {path} --realtime -q -o {disk}/full.h5 > {tmp_path}/out.txt \
            2> {tmp_path}/err.txt
        echo $? > {tmp_path}/rc.txt
        wait
        rm -f {disk}/filler
        cp {disk}/full.h5 {kept}
        {cli} indices {disk}/full.h5 > /dev/null 2> {tmp_path}/indices.txt
        echo $? > {tmp_path}/indices_rc.txt
    """)
    in_mount_namespace(script, tmp_path)
    assert (tmp_path / "rc.txt").read_text().strip() == "6"
    line = one_line((tmp_path / "err.txt").read_text())
    assert line.startswith(f"hybridlab: error: cannot write {disk}/full.h5")
    assert "No space left on device" in line and "failure of the recording" in line
    assert (tmp_path / "indices_rc.txt").read_text().strip() == "0"
    streamed = Result.load(kept)  # what the writer flushed before the disk was full
    assert "cut_short" in [e.kind for e in streamed.events]
    assert streamed.n_steps > 1000


@pytest.mark.slow
def test_a_small_dev_shm_is_one_line_before_the_run(tmp_path: Path) -> None:
    path = lab_test(tmp_path, "10 s")
    out = tmp_path / "never.h5"
    cli = " ".join(HYBRIDLAB)
    script = (
        "mount -t tmpfs -o size=1m tmpfs /dev/shm || exit 99; "
        f"{cli} run {path} --realtime -q -o {out}"
    )
    proc = in_mount_namespace(script, tmp_path)
    assert proc.returncode == 2
    line = one_line(proc.stderr)
    assert "of shared memory and /dev/shm has 1.0 MiB free" in line
    assert not out.exists()


@pytest.mark.slow
def test_shared_memory_that_cannot_be_reserved_is_an_error_not_a_bus_error(
    tmp_path: Path,
) -> None:
    probe = (
        "from hybridlab.engine.recording import SharedBuffers\n"
        "from hybridlab.errors import HybridlabError\n"
        "try:\n    SharedBuffers()((4, 1 << 18))\n"
        "except HybridlabError as err:\n    print(err)\n"
    )
    script = f"mount -t tmpfs -o size=1m tmpfs /dev/shm || exit 99; {sys.executable} -c '{probe}'"
    proc = in_mount_namespace(script, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "cannot reserve 8.0 MiB of shared memory" in proc.stdout


def test_a_file_size_limit_below_the_recording_is_one_line_before_the_run(
    tmp_path: Path,
) -> None:
    path = lab_test(tmp_path, "10 s")
    out = tmp_path / "never.h5"
    limit = 300 * 1024  # `ulimit -f 300` in bash (1 KiB blocks)
    proc = subprocess.run(
        [*HYBRIDLAB, "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)),
    )
    assert proc.returncode == 2
    assert "the file-size limit of this process (ulimit -f) is 0.3 MiB" in one_line(proc.stderr)
    assert not out.exists()


@pytest.mark.parametrize(
    ("flag", "value", "said"),
    [
        ("--duration", "-1 s", "run.duration: got -1.0, expected a positive length"),
        ("--max-overruns", "-1", "--max-overruns: got -1, expected a count of 1 or more"),
        ("--max-overruns", "0", "--max-overruns: got 0, expected a count of 1 or more"),
        ("--rt-priority", "500", "--rt-priority: got 500, expected a SCHED_FIFO priority"),
        ("--cpu", "4096", "--cpu: got 4096, expected a CPU of this machine"),
    ],
)
def test_an_out_of_range_argument_is_one_line_and_status_2(
    tmp_path: Path, flag: str, value: str, said: str
) -> None:
    path = lab_test(tmp_path, "1 s")
    out = tmp_path / "never.h5"
    proc = run_cli(
        "run", str(path), "--realtime", "--allow-overruns", "-q", "-o", str(out), flag, value
    )
    assert proc.returncode == 2
    assert one_line(proc.stderr).startswith("hybridlab: error: " + said)
    assert not out.exists()
    assert "recording" not in proc.stdout  # refused before the test is built or compiled
