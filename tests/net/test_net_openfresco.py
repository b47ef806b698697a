"""OpenFresco's predictor–corrector target protocol: ``[lab] type = "openfresco_target"``
against ``hybridlab lab serve --protocol openfresco`` and against a target written here from
``ECSpeedgoat::control()``/``acquire()`` (OpenFresco ``SRC/experimentalControl``), over
loopback TCP and UDP."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import threading
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.realtime import run_realtime
from hybridlab.errors import ConfigError
from hybridlab.net.openfresco import PredictorCorrector

Server = tuple[subprocess.Popen, int]
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TEST = EXAMPLES / "rths_sdof_openfresco.toml"
LAB = EXAMPLES / "openfresco_spring_lab.toml"
K = 2.0e6
"""The spring of both files (N/m)."""
N_DOUBLES = 256
"""``OF_Network_dataSize``, as the C++ declares it."""


def hybrid_test(port: int, transport: str = "tcp", duration: str = "0.5 s") -> dict:
    """The example's hybrid test against the target at ``port``, shortened."""
    config = tomllib.loads(TEST.read_text())
    config["lab"] |= {"port": port, "transport": transport, "deadline": "0.5 s"}
    config["excitation"]["duration"] = duration
    return config


def in_process(config: dict) -> dict[str, np.ndarray]:
    """The same test with the target's rig in this process (an ideal actuator)."""
    local = {**config, "lab": config["lab"]["rig"]}
    result = run_virtual(prepare(local, EXAMPLES).method)
    return {name: np.ravel(result[name]) for name in result.signals}


def hybrid_run(config: dict) -> tuple[dict[str, np.ndarray], object]:
    """Run the test in real time against its target; its signals and its side."""
    method = prepare(config, EXAMPLES).method
    side = method.side.sides[0]
    side.record_wire = True
    result = run_realtime(method)
    assert result.timing["frames_lost"] == 0
    return {name: np.ravel(result[name]) for name in result.signals}, side


class CppTarget:
    """A target written from the C++ control's expectations (independent of the package).

    It sends ``[switchPC, atTarget, d, k·d]`` once on connecting and once after every
    vector it receives: ``newTarget`` 0 → 1 takes the target (``switchPC = 1``,
    ``atTarget = 0``); 1 → 0 clears ``switchPC``; a second 0 reaches the target
    (``atTarget = 1``, the spring's force at it); −1 ends. It records every flag received
    and every frame sent.
    """

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(1)
        self.port = self.sock.getsockname()[1]
        self.received: list[float] = []
        self.sent: list[tuple[float, float]] = []
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        conn, _ = self.sock.accept()
        switch, at_target, flag = 0.0, 1.0, 0.0
        position, target = 0.0, 0.0

        def send() -> None:
            frame = np.zeros(N_DOUBLES)
            frame[:4] = switch, at_target, position, K * position
            conn.sendall(frame.astype("<f8").tobytes())
            self.sent.append((switch, at_target))

        with conn:
            send()
            data = b""
            while True:
                while len(data) < 8 * N_DOUBLES:
                    chunk = conn.recv(1 << 16)
                    if not chunk:
                        return
                    data += chunk
                vector = np.frombuffer(data[: 8 * N_DOUBLES], dtype="<f8")
                data = data[8 * N_DOUBLES :]
                new = float(vector[0])
                self.received.append(new)
                if new == -1.0:
                    continue
                if new == 1.0 and flag != 1.0:
                    switch, at_target, target = 1.0, 0.0, float(vector[1])
                elif new == 0.0 and flag == 1.0:
                    switch = 0.0
                elif new == 0.0 and at_target == 0.0:
                    position, at_target = target, 1.0
                flag = new
                send()


def expected_flags(n_ticks: int) -> list[float]:
    """What the C++ control sends: the offsets (0, twice), the start's and every tick's
    ``control()`` (1, 1, 0, 0) and the end (−1, twice)."""
    return [0.0, 0.0] + [1.0, 1.0, 0.0, 0.0] * (n_ticks + 1) + [-1.0, -1.0]


@pytest.mark.slow
def test_against_a_target_written_from_the_cpp_control() -> None:
    target = CppTarget()
    config = hybrid_test(target.port)
    signals, side = hybrid_run(config)
    target.thread.join(timeout=10)
    reference = in_process(config)
    n = signals["actuator_displacement"].size  # one exchange per tick
    assert n == 52  # ticks 0 … 51 of 10/1024 s
    # the same displacement history as the lab in process: the target returns the spring
    # at each target, which is what the in-process lab returns one sample after it
    for name in ("target_displacement_1", "floor_displacement_1", "specimen_force"):
        np.testing.assert_allclose(signals[name], reference[name], rtol=1e-12, atol=1e-18)
    d, f = signals["actuator_displacement"], signals["specimen_force"]
    np.testing.assert_allclose(f, K * d, rtol=1e-9, atol=0.0)
    assert np.max(np.abs(d)) > 1e-4
    # every flag on the wire, frame by frame: what the control sent, what the target got
    assert side.sent_flags == target.received == expected_flags(n)
    assert side.sent_flags[-2:] == [-1.0, -1.0]
    assert side.read_flags == target.sent  # every frame the target sent was read, in order
    per_step = side.read_flags[-4 * n :]
    assert per_step == [(1.0, 0.0), (1.0, 0.0), (0.0, 0.0), (0.0, 1.0)] * n


@pytest.mark.slow
@pytest.mark.parametrize("transport", ["tcp", "udp"])
def test_against_lab_serve_protocol_openfresco(
    transport: str, tmp_path: Path, serve: Callable[..., Server]
) -> None:
    proc, port = serve(
        "lab", "serve", str(LAB), "--protocol", "openfresco", "--transport", transport,
        "--daq", "actuator_displacement,specimen_force", "--substeps", "10",
    )  # fmt: skip
    config = hybrid_test(port, transport)
    signals, side = hybrid_run(config)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    counters = json.loads(out.strip().splitlines()[-1])
    reference = in_process(config)
    n = signals["actuator_displacement"].size
    for name in ("target_displacement_1", "floor_displacement_1", "specimen_force"):
        np.testing.assert_allclose(signals[name], reference[name], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(
        signals["specimen_force"], K * signals["actuator_displacement"], rtol=1e-9, atol=0.0
    )
    assert side.sent_flags == expected_flags(n)
    assert counters["targets"] == n + 1 and counters["ends"] == 1
    assert counters["frames_in"] == len(expected_flags(n)) - 1  # the session ends at the first −1
    # each tick's control() read until switchPC = 1, then 0, and acquire() until
    # atTarget = 1: the target streams a frame every sample, so skipped frames are stale
    assert side.read_flags[-1] == (0.0, 1.0)
    switch = [f[0] for f in side.read_flags]
    rises = sum(1 for a, b in zip([0.0, *switch], switch, strict=False) if (a, b) == (0.0, 1.0))
    assert rises == n + 1  # switchPC rose once per target, as the control saw it


def test_the_predictor_and_corrector_are_the_lagrange_polynomials() -> None:
    # second order: a quadratic path is predicted exactly, and the corrector ends on the
    # target, continuous where it took it (OpenFresco's predictP2 written out)
    def path(t: float) -> float:
        return 0.3 + 0.2 * t - 0.05 * t * t

    n = 8
    pc = PredictorCorrector(n, 2, np.array([path(-2.0)]))
    pc.take(np.array([path(-1.0)]))
    for _ in range(n):
        pc.step()
    pc.take(np.array([path(0.0)]))
    for _ in range(n):
        reached = pc.step()
    assert reached and pc.command[0] == path(0.0)
    d1, d2, d3 = path(0.0), path(-1.0), path(-2.0)
    for i in range(1, n):
        pc.step()
        x = i / n
        predicted = d1 * (1 + x) * (2 + x) / 2 - d2 * x * (2 + x) + d3 * x * (1 + x) / 2
        assert pc.command[0] == pytest.approx(predicted, rel=1e-13)
        assert pc.command[0] == pytest.approx(path(x), rel=1e-13)
    at_xi = pc.command.copy()
    pc.take(np.array([0.5]))  # a target off the path, taken at ξ = (n − 1)/n
    assert pc.xi == (n - 1) / n
    assert pc.step() and pc.command[0] == 0.5  # one sample left: at the target
    pc2 = PredictorCorrector(n, 2, np.array([0.0]))
    pc2.take(np.array([1.0]))
    for _ in range(3):
        pc2.step()  # ξ = 0 here: the corrector from the rest to 1 over n samples
    # through d_new at 1, d_ξ at ξ = 0 and d_3 at −1: (x + 1) x / 2 of the way (quadratic)
    assert pc2.command[0] == pytest.approx((3 / n) * (3 / n + 1) / 2, rel=1e-13)
    assert at_xi.shape == (1,)


def test_output_channels_and_limits_must_be_the_rigs() -> None:
    config = hybrid_test(8095)
    config["lab"]["output"] = ["actuator_displacement", "damper_force"]
    with pytest.raises(ConfigError, match="damper_force"):
        prepare(config, EXAMPLES)
    config = hybrid_test(8095)
    config["lab"]["output"] = ["actuator_displacement", "specimen_force"]
    config["lab"]["relative_daq"] = ["actuator_velocity"]
    with pytest.raises(ConfigError, match="actuator_velocity"):
        prepare(config, EXAMPLES)
