"""A stop over the network brings the rig to rest exactly as in process.

The rule is :mod:`hybridlab.engine.safe_stop`: after a stop at tick ``k_s`` the method is
held and every command ramps linearly to rest, ``rest + (1 − i/R)(u(k_s) − rest)`` for
``i = 1 … R``. Each networked side — ``lab serve`` (a remote lab, alone or in a multi-site
test), a controller's raw frames (``udp_frames`` against ``lab emulate``) and an
OpenFresco target — is run here over loopback sockets up to a limit trip, and its record
after the trip is compared with the run of the same test with the same rig in this
process (to 1e-12): the same trip tick, the same ramp length and shape, the method held,
the last command at rest. The served lab's own rests (a session that ends before its ramp
did) are checked against the closed form ``r − i/R`` of the line the ramp was on.

The servers are the classes ``lab serve``, ``lab emulate`` and ``lab serve --protocol
openfresco`` run (:class:`LabServer`, :class:`ControllerEmulator`,
:class:`TargetEmulator`), each answering from a thread of this process on a loopback
socket, so that the file needs no interpreter started per server.
"""

from __future__ import annotations

import copy
import threading
import time
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hybridlab.config import load_test, prepare
from hybridlab.engine.executor import EXIT_TRIP, exit_status, run_virtual
from hybridlab.engine.realtime import run_realtime
from hybridlab.engine.result import Result
from hybridlab.net.controller_emulator import ControllerEmulator, emulated_lab
from hybridlab.net.frames import STOP, pack
from hybridlab.net.lab_server import LabServer, build_lab, command_ranges, read_toml
from hybridlab.net.openfresco import TargetEmulator
from hybridlab.net.remote import RemoteLab
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHAKER_LAB = EXAMPLES / "ifdl_sdof_sine_lab.toml"  # IFDL, the shaker's 16-bit D/A, 1 ms
SPRING_TEST = EXAMPLES / "rths_sdof_openfresco.toml"  # RTHS of a spring, 10/1024 s
SPRING_LAB = EXAMPLES / "openfresco_spring_lab.toml"
SITE = EXAMPLES / "site_linear_spring.toml"  # an ideal actuator on a spring, 10 ms
MULTI_SITE = EXAMPLES / "multi_site_two_columns.toml"  # R = 100 ticks of 1 ms
EAST_LAB = EXAMPLES / "multi_site_lab_east.toml"


def trip_tick(result: Result) -> int:
    """The tick of the run's one limit trip."""
    (trip,) = [e for e in result.events if e.kind == "limit_trip"]
    return round(trip.time / result.dt)


def assert_same_stop(networked: Result, local: Result, names: list[str] | None = None) -> int:
    """Both runs trip at the same tick and record the same samples (to 1e-12 of each
    signal's largest value), the ramp after the trip included; the trip tick."""
    assert exit_status(networked) == exit_status(local) == EXIT_TRIP
    k = trip_tick(local)
    assert trip_tick(networked) == k and networked.n_steps == local.n_steps
    for name in names or list(local.signals):
        x, y = np.ravel(networked[name]), np.ravel(local[name])
        scale = max(np.abs(y).max(), 1e-300)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * scale, err_msg=name)
    return k


def assert_ramp(command: np.ndarray, k: int, ticks: int) -> None:
    """``command`` (rest 0) is driven at the trip tick ``k``, then ``u_k (1 − i/R)`` for
    ``i = 1 … R`` (written here from the rule), and exactly 0 at the end of the record."""
    u = np.ravel(command)
    assert abs(u[k]) > 0.0
    expected = u[k] * (1.0 - np.arange(1, ticks + 1) / ticks)
    np.testing.assert_allclose(u[k + 1 : k + ticks + 1], expected, rtol=0, atol=1e-15)
    assert u[-1] == 0.0 and u.size == k + ticks + 1


@contextmanager
def served_in_a_thread(path: Path, ramp_time: float = 0.2) -> Iterator[LabServer]:
    """The lab of ``path`` served in this process (a thread), over loopback UDP."""
    config = read_toml(path, "lab")
    lab, dt = build_lab(config, path.parent)
    ranges = command_ranges(config, path.parent, lab)
    server = LabServer(lab, dt, ranges, watchdog=0.3, ramp_time=ramp_time)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.stop()
        thread.join(timeout=5)


def rests_of(server: LabServer, n: int = 1) -> list[dict]:
    """The server's rests once it has made ``n`` (within 5 s: it rests on the BYE)."""
    deadline = time.monotonic() + 5.0
    while len(server.rests) < n and time.monotonic() < deadline:
        time.sleep(0.01)
    return server.rests


# --- lab serve -------------------------------------------------------------------------


def test_a_trip_against_lab_serve_ramps_the_shaker_as_the_lab_in_process() -> None:
    """The served shaker lab gets the ramp itself (STOP frames) and ramps the voltage it
    applied last, after its D/A, as the lab in process does; a ramp of the voltages sent
    as commands would be quantised by the D/A (one step is 0.3 mV)."""
    config = tomllib.loads(SHAKER_LAB.read_text())
    config["excitation"]["duration"] = "1 s"
    config["limits"] = {
        "preset": "table_5_1",
        "channels": {"slab_displacement": "0.05 cm"},
        "ramp_time": "50 ms",
    }
    local = run_virtual(prepare(config, EXAMPLES).method)
    remote = copy.deepcopy(config)
    with served_in_a_thread(SHAKER_LAB, ramp_time=0.05) as lab:
        remote["lab"] = {"type": "remote", "port": lab.port, "deadline": "1 s",
                         "rig": config["lab"]}  # fmt: skip
        served = run_virtual(prepare(remote, EXAMPLES).method)
        rests = rests_of(lab)
    assert served.timing["frames_lost"] == 0
    k = assert_same_stop(served, local)
    assert_ramp(local["shaker_command_voltage"], k, 50)
    # the method is held: its structure keeps the state of the trip tick
    x = np.ravel(served["structure_displacement"])
    assert np.all(x[k + 1 :] == x[k])
    # the client took the ramp to 0: the lab's own rest on the BYE has nothing left to do
    assert [len(rest["applied"]) for rest in rests] == [0]
    assert lab.counters["malformed"] == 0


@pytest.fixture
def spring_server() -> Iterator[LabServer]:
    """SITE's lab, ramp time 0.2 s (20 ticks)."""
    with served_in_a_thread(SITE) as server:
        yield server


def test_a_session_ended_in_its_ramp_rests_on_the_same_line(spring_server: LabServer) -> None:
    """Two ticks of the ramp (R = 20), then BYE: the lab goes on from ``1 − 2/R`` down the
    same line, ``u (1 − (2 + i)/R)`` for ``i = 1 … R − 2``, to exactly 0."""
    assert spring_server.ramp_ticks == 20
    client = RemoteLab(VirtualLab(IdealActuator(0.01)), "127.0.0.1", spring_server.port,
                       0.01, 0.5, 3)  # fmt: skip
    measured, truth = np.zeros(3), np.zeros(3)
    client.open(100, measured, truth)
    for k in range(3):
        assert client.exchange(k, np.array([0.01]), measured, truth)
    for k, ramp in ((3, 1.0 - 1 / 20), (4, 1.0 - 2 / 20)):  # the command is not what is sent
        assert client.exchange(k, np.array([0.05]), measured, truth, ramp)
        assert truth[0] == pytest.approx(0.01 * ramp, rel=1e-15)  # the ideal actuator's x
    client.close()
    (rest,) = rests_of(spring_server)
    expected = 0.01 * (1.0 - (2 + np.arange(1, 19)) / 20)
    np.testing.assert_allclose(rest["applied"][:, 0], expected, rtol=0, atol=1e-15)
    assert rest["applied"][-1, 0] == 0.0


def test_in_a_stop_only_a_falling_ramp_moves_the_served_lab(spring_server: LabServer) -> None:
    """A STOP whose ramp rises, or lies outside [0, 1), and a COMMAND once the stop has
    begun are dropped (malformed) and not answered: nothing else moves the lab."""
    client = RemoteLab(VirtualLab(IdealActuator(0.01)), "127.0.0.1", spring_server.port,
                       0.01, 0.1, 3)  # fmt: skip
    measured, truth = np.zeros(3), np.zeros(3)
    client.open(100, measured, truth)
    assert client.exchange(0, np.array([0.01]), measured, truth)
    assert client.exchange(1, np.array([0.01]), measured, truth, 0.5)
    applied = spring_server.s[0].copy()
    assert not client.exchange(2, np.array([0.01]), measured, truth, 0.75)  # rises
    assert not client.exchange(3, np.array([0.02]), measured, truth)  # a command
    assert spring_server.counters["malformed"] == 2
    np.testing.assert_array_equal(spring_server.s[0], applied)
    for bad in (1.0, -0.25):  # outside [0, 1), sent as the client would
        client.seq += 1
        client.sock.send(pack(STOP, client.session, client.seq, 4, client.nonce, 0, (bad,)))
    assert client.exchange(5, np.array([0.0]), measured, truth, 0.25)  # still served
    assert spring_server.counters["malformed"] == 4
    assert truth[0] == pytest.approx(0.01 * 0.25, rel=1e-15)
    client.close()


# --- several sites ----------------------------------------------------------------------

WEST_TRIP = '\n[limits.channels]\nwest_actuator_displacement = "2 mm"\n'


def multi_site_test(tmp_path: Path, port: int | None, duration: str) -> Path:
    """The two-column example tripping on the west column, its east column at ``port``
    (``None``: in this process, the served lab's own table)."""
    text = MULTI_SITE.read_text().replace('duration = "4 s"', f'duration = "{duration}"')
    if port is None:
        head, tail = text.split("[lab.sides.east]")
        east = '[lab.sides.east]\ntype = "actuator"\n'
        east += 'specimen = { type = "linear_spring", stiffness = "8.0e5 N/m" }\n\n'
        text = head + east + tail[tail.index("[excitation]") :]
    else:
        text = text.replace("port = 47801", f"port = {port}")
    path = tmp_path / f"multi_site_{port}.toml"
    path.write_text(text + WEST_TRIP)
    return path


def test_a_trip_of_a_multi_site_test_ramps_every_side_as_in_one_process(tmp_path: Path) -> None:
    with served_in_a_thread(EAST_LAB, ramp_time=0.1) as east:
        served = run_virtual(load_test(multi_site_test(tmp_path, east.port, "1 s")).method)
        rests = rests_of(east)
    assert east.counters["malformed"] == 0 and [len(r["applied"]) for r in rests] == [0]
    local = run_virtual(load_test(multi_site_test(tmp_path, None, "1 s")).method)
    k = assert_same_stop(served, local, [n for n in local.signals if "round_trip" not in n])
    for side in ("west", "east"):
        assert_ramp(local[f"{side}_actuator_displacement"], k, 100)
        assert_ramp(served[f"displacement_command_{1 if side == 'west' else 2}"], k, 100)


def test_a_ramp_cut_by_the_end_of_the_record_goes_on_down_the_same_line(
    tmp_path: Path,
) -> None:
    """A ramp of 1 s (R = 1000) from the trip at 0.38 s: the record ends 620 ticks into
    it; when the session closes, each in-process side goes on from ``1 − 620/R`` at the
    same slope, to exactly 0 in the 380 ticks left."""
    path = multi_site_test(tmp_path, None, "1 s")
    path.write_text(path.read_text().replace('ramp_time = "0.1 s"', 'ramp_time = "1 s"'))
    test = load_test(path).method
    cut = run_virtual(test)
    k = int(np.flatnonzero(np.abs(np.ravel(cut["west_actuator_displacement"])) > 2e-3)[0])
    done = cut.n_steps - 1 - k
    assert (k, done) == (380, 620)
    rests = {rest["side"]: rest["truth"] for rest in test.side.rests}
    assert set(rests) == {"west", "east"}
    for side, truth in rests.items():
        x = np.ravel(cut[f"{side}_actuator_displacement"])
        np.testing.assert_allclose(x[k + 1 :], x[k] * (1.0 - np.arange(1, done + 1) / 1000),
                                   rtol=0, atol=1e-15)  # fmt: skip
        expected = x[k] * (1.0 - (done + np.arange(1, 1000 - done + 1)) / 1000)
        np.testing.assert_allclose(truth[:, 0], expected, rtol=0, atol=1e-15, err_msg=side)
        assert truth[-1, 0] == 0.0


# --- a controller's frames and an OpenFresco target -------------------------------------


def spring_test(tmp_path: Path, lab: dict) -> Path:
    """The RTHS of a spring behind ``lab``, tripping on its stroke at 1.5 mm, 1 s, ramp
    0.1 s (10 ticks of 10/1024 s)."""
    config = tomllib.loads(SPRING_TEST.read_text())
    config["lab"] = lab
    config["excitation"]["duration"] = "1 s"
    config["limits"] = {
        "actuator_stroke": "250 mm",
        "channels": {"actuator_displacement": "1.5 mm"},
        "ramp_time": "0.1 s",
    }
    path = tmp_path / f"spring_{lab['type']}.toml"
    path.write_text(tomli_w.dumps(config))
    return path


SPRING_FRAMES = {
    "name": "spring_test",
    "command": [
        {"name": "sequence", "type": "u32", "role": "sequence"},
        {"name": "status", "type": "u32", "role": "status"},
        {"name": "actuator_displacement_command", "type": "f64", "unit": "m",
         "range": ["-250 mm", "250 mm"]},
    ],
    "measurement": [
        {"name": "sequence", "type": "u32", "role": "sequence"},
        {"name": "actuator_displacement", "type": "f64", "unit": "m"},
        {"name": "actuator_velocity", "type": "f64", "unit": "m/s"},
        {"name": "specimen_force", "type": "f64", "unit": "N"},
    ],
}  # fmt: skip


@contextmanager
def in_a_thread(server: ControllerEmulator | TargetEmulator) -> Iterator[int]:
    """``server`` answering on loopback from a thread of this process; its port."""
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    try:
        yield server.port
    finally:
        if isinstance(server, ControllerEmulator):
            server.stopped = True
            thread.join(timeout=5)
            server.close()
        else:
            server.stop()
            thread.join(timeout=5)


def test_a_trip_through_a_controllers_frames_ramps_as_in_process(tmp_path: Path) -> None:
    """The controller of ``run --emulate`` (``lab emulate``) gets the ramp as its commands,
    frame by frame (status STOPPING), and its rig follows it as the rig in process."""
    rig = {"type": "actuator"}
    path = spring_test(tmp_path, {"type": "udp_frames", "rig": rig, "frames": SPRING_FRAMES,
                                  "port": 1})  # fmt: skip
    local = run_virtual(load_test(spring_test(tmp_path, rig)).method)
    lab, layout, _, _ = emulated_lab(tomllib.loads(path.read_text()), path.parent)
    emulator = ControllerEmulator(lab, layout)
    with in_a_thread(emulator) as port:
        test = load_test(path, {"lab": {"host": "127.0.0.1", "port": port, "local_port": 0}})
        framed = run_realtime(test.method, test.n_steps, paced=False)
    assert framed.timing["frames_lost"] == 0
    k = assert_same_stop(framed, local)
    assert_ramp(local["actuator_displacement"], k, 10)
    assert_ramp(framed["displacement_command_1"], k, 10)
    assert emulator.counters["steps"] == framed.n_steps


def test_a_trip_against_an_openfresco_target_ramps_as_in_process(tmp_path: Path) -> None:
    """The FE side sends the ramp as its targets; the ideal actuator of the target reaches
    each one, so what it reads at the target is the in-process lab's sample."""
    rig, dt = build_lab(read_toml(SPRING_LAB, "lab"), SPRING_LAB.parent)
    daq = ("actuator_displacement", "specimen_force")
    with in_a_thread(TargetEmulator(rig, dt, daq, substeps=10)) as port:
        lab = tomllib.loads(SPRING_TEST.read_text())["lab"] | {"port": port, "deadline": "0.5 s"}
        target = run_virtual(load_test(spring_test(tmp_path, lab)).method)
    local = run_virtual(load_test(spring_test(tmp_path, lab["rig"])).method)
    names = ["displacement_command_1", "target_displacement_1", "floor_displacement_1",
             "actuator_displacement", "specimen_force"]  # fmt: skip
    k = assert_same_stop(target, local, names)
    assert_ramp(target["displacement_command_1"], k, 10)
    assert_ramp(target["actuator_displacement"], k, 10)
