"""The attacks on ``lab serve``, ``site serve`` and the remote lab, each with real loopback
sockets and, where the fault needs a restart or a signal, real subprocesses."""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hybridlab.cli import main
from hybridlab.config import prepare
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.net.frames import (
    CHALLENGE,
    COMMAND,
    HELLO,
    MAX_FRAME,
    REFUSED,
    pack,
    parse,
)
from hybridlab.net.lab_server import (
    HELLO_RATE,
    MAX_CHALLENGES,
    MAX_SOURCES,
    LabServer,
    build_lab,
    command_ranges,
    read_toml,
)
from hybridlab.net.remote import RemoteLab, secret_from_file
from hybridlab.net.site_server import BUSY_LINE, SIZES, Site, SiteServer, build_site
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab, lab_reset

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SITE = EXAMPLES / "site_linear_spring.toml"  # an ideal actuator on a 2.0e6 N/m spring, 10 ms
LAB_TEST = EXAMPLES / "ifdl_sdof_sine_lab.toml"
DT = 0.01
STROKE = 0.25  # m, [limits] actuator_stroke of SITE
Server = tuple[subprocess.Popen, int]


def spring_client(port: int, secret: bytes | None = None, deadline: float = 0.5) -> RemoteLab:
    """A numerical side of SITE's lab (one command, three channels, 10 ms)."""
    return RemoteLab(VirtualLab(IdealActuator(DT)), "127.0.0.1", port, DT, deadline, 3, secret)


def open_client(lab: RemoteLab) -> tuple[np.ndarray, np.ndarray]:
    measured, truth = np.zeros(3), np.zeros(3)
    lab.open(1000, measured, truth)
    return measured, truth


@pytest.fixture
def spring_server() -> Iterator[LabServer]:
    """SITE's lab served in this process (a thread), with a short watchdog."""
    config = read_toml(SITE, "site")
    lab, dt = build_lab(config, SITE.parent)
    server = LabServer(lab, dt, command_ranges(config, SITE.parent, lab), watchdog=0.3)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    yield server
    server.stop()
    thread.join(timeout=5)


def counters(proc: subprocess.Popen) -> tuple[dict[str, int], str]:
    """Stop a server; its counters (the JSON line it prints at the end) and its stderr."""
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1]), err


def key_file(tmp_path: Path, mode: int = 0o600) -> Path:
    path = tmp_path / "key"
    path.write_text("0123456789abcdef0123456789abcdef\n")
    path.chmod(mode)
    return path


class Proxy:
    """A loopback UDP relay between one client and a server: it records what the client
    sends; ``reflect`` sends the client's COMMAND frames back to it instead."""

    def __init__(self, server_port: int, reflect: bool = False) -> None:
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.connect(("127.0.0.1", server_port))
        self.port = self.front.getsockname()[1]
        self.reflect = reflect
        self.recorded: list[bytes] = []
        self.client: tuple[str, int] | None = None
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._relay, daemon=True)
        self.thread.start()

    def _relay(self) -> None:
        while not self.done.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            if self.front in ready:
                data, self.client = self.front.recvfrom(MAX_FRAME + 1)
                self.recorded.append(data)
                if self.reflect and data[5] == COMMAND:
                    self.front.sendto(data, self.client)
                else:
                    self.back.send(data)
            if self.back in ready and self.client is not None:
                try:
                    self.front.sendto(self.back.recv(MAX_FRAME + 1), self.client)
                except ConnectionRefusedError:
                    pass

    def close(self) -> None:
        self.done.set()
        self.thread.join(timeout=5)
        self.front.close()
        self.back.close()


def answers(port: int, datagrams: list[bytes], secret: bytes | None) -> list[int]:
    """Send ``datagrams`` to ``port`` from a fresh socket; the kinds of every answer."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.connect(("127.0.0.1", port))
        for data in datagrams:
            sock.send(data)
            time.sleep(0.002)
        kinds = []
        sock.settimeout(1.0)
        try:
            while True:
                kinds.append(parse(sock.recv(MAX_FRAME + 1), secret).kind)
        except TimeoutError:
            return kinds


# --- 1. replay after a restart -------------------------------------------------------


def test_a_session_replayed_to_a_restarted_server_opens_nothing_and_moves_nothing(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    key = key_file(tmp_path)
    secret = secret_from_file(key)
    proc, port = serve("lab", "serve", str(SITE), "--secret-file", str(key))
    proxy = Proxy(port)
    client = spring_client(proxy.port, secret)
    measured, truth = open_client(client)
    for k in range(20):
        assert client.exchange(k, np.array([0.001 * (k + 1)]), measured, truth)
    assert truth[0] == pytest.approx(0.020)  # the lab moved to 20 mm
    client.close()
    time.sleep(0.1)
    proxy.close()
    captured, captured_at = proxy.recorded, time.time()
    assert [d[5] for d in captured] == [HELLO, HELLO] + [COMMAND] * 20 + [7]  # and the BYE
    # the same server, after the session: the capture opens nothing
    kinds = answers(port, captured, secret)
    assert kinds.count(CHALLENGE) == 1 and set(kinds) == {CHALLENGE}
    first, _ = counters(proc)
    assert first["steps"] == 20 and first["sessions"] == 1
    # a restarted server with the same key, within the HELLO window: nothing but a fresh
    # challenge
    proc, port = serve("lab", "serve", str(SITE), "--secret-file", str(key))
    kinds = answers(port, captured, secret)
    assert set(kinds) == {CHALLENGE} and len(kinds) == 1  # no READY, no MEASUREMENT
    seen, _ = counters(proc)
    assert seen.get("steps", 0) == 0 and seen.get("sessions", 0) == 0  # no lab motion
    assert seen["replayed"] == 22  # the second HELLO, the 20 commands and the BYE
    # restarted again, past the HELLO window of the capture: no answer at all
    proc, port = serve(
        "lab", "serve", str(SITE), "--secret-file", str(key), "--hello-window", "1 s"
    )
    time.sleep(max(0.0, captured_at + 1.2 - time.time()))
    assert answers(port, captured, secret) == []
    seen, _ = counters(proc)
    assert seen.get("steps", 0) == 0 and seen.get("sessions", 0) == 0  # no lab motion
    assert seen["stale"] == 2 and seen["replayed"] == 21  # the HELLOs; commands and BYE


# --- 2. takeover ---------------------------------------------------------------------


def remote_test(tmp_path: Path, port: int, duration: str, **link: object) -> Path:
    """The shaker-lab IFDL test against the lab at ``port``."""
    config = tomllib.loads(LAB_TEST.read_text())
    config["excitation"]["duration"] = duration
    config["lab"] = {"type": "remote", "port": port, "rig": config["lab"], **link}
    path = tmp_path / "remote.toml"
    path.write_bytes(tomli_w.dumps(config).encode())
    return path


def run_cli(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "hybridlab.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_line(stream: object, text: str, timeout: float) -> str:
    """The first line of ``stream`` (a pipe) holding ``text``, within ``timeout`` s."""
    until = time.monotonic() + timeout
    while time.monotonic() < until:
        ready, _, _ = select.select([stream], [], [], 0.1)
        if ready:
            line = stream.readline()  # type: ignore[attr-defined]
            if text in line:
                return line
    raise AssertionError(f"no line with {text!r} within {timeout} s")


@pytest.mark.slow
def test_a_second_hello_is_refused_and_the_first_session_completes(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    proc, port = serve("lab", "serve", str(LAB_TEST))
    test = remote_test(tmp_path, port, "3 s", deadline="250 ms")
    first = run_cli(
        "run", str(test), "--realtime", "--allow-overruns", "-q", "-o", str(tmp_path / "first.h5")
    )
    wait_for_line(proc.stderr, "opened by", timeout=120)
    second = prepare(tomllib.loads(test.read_text()), tmp_path).method.side
    n_ch = len(second.truth_channels)
    with pytest.raises(HybridlabError) as err:
        second.open(10, np.zeros(n_ch), np.zeros(n_ch))
    assert "serving another test" in str(err.value) and "\n" not in str(err.value)
    _, errors = first.communicate(timeout=120)
    assert first.returncode == 0, errors
    result = Result.load(tmp_path / "first.h5")
    assert result.n_steps == 3001 and result.timing["frames_lost"] == 0
    seen, log = counters(proc)
    assert seen["busy"] == 1 and seen["sessions"] == 1 and seen["steps"] == 3001
    assert "refused: session" in log and "is live" in log


# --- 3. reflection -------------------------------------------------------------------


@pytest.mark.slow
def test_a_reflected_command_stops_the_run_with_an_event_and_exit_3(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    _, port = serve("lab", "serve", str(LAB_TEST))
    proxy = Proxy(port, reflect=True)
    test = remote_test(tmp_path, proxy.port, "2 s", deadline="250 ms")
    out = tmp_path / "reflected.h5"
    run = run_cli("run", str(test), "--realtime", "--allow-overruns", "-q", "-o", str(out))
    _, errors = run.communicate(timeout=300)
    proxy.close()
    assert run.returncode == 3, errors
    assert "Traceback" not in errors
    result = Result.load(out)
    kinds = [e.kind for e in result.events]
    assert "frame_refused" in kinds and "communication_loss" in kinds
    refused = next(e for e in result.events if e.kind == "frame_refused")
    assert refused.time == 0.0 and "a COMMAND frame came from" in refused.message
    assert result.n_steps < 2001  # stopped at tick 0 and ramped down, not run to the end


def test_the_client_refuses_an_answer_of_the_wrong_kind(spring_server: LabServer) -> None:
    proxy = Proxy(spring_server.port, reflect=True)
    client = spring_client(proxy.port, deadline=0.2)
    measured, truth = open_client(client)
    assert not client.exchange(0, np.array([0.001]), measured, truth)
    assert client.refused is not None and "COMMAND frame" in client.refused
    assert np.all(measured == 0.0)  # nothing of the reflected frame was taken
    client.close()
    proxy.close()


# --- 7. the site server cannot be blocked --------------------------------------------

GOOD_HEADER = SIZES.pack(2, 2, 2, 0, 1, 0, 0, 0, 2, 0, 8)


def message(action: float, *values: float) -> bytes:
    out = np.zeros(8, dtype="<f8")
    out[0] = action
    out[1 : 1 + len(values)] = values
    return out.tobytes()


def receive(conn: socket.socket, size: int) -> bytes:
    """Up to ``size`` bytes, fewer when the site closes the connection."""
    data = b""
    while len(data) < size:
        try:
            chunk = conn.recv(size - len(data))
        except ConnectionResetError:  # closed with our request unread
            break
        if not chunk:
            break
        data += chunk
    return data


def force_of_trial(port: int, d: float) -> np.ndarray:
    """One valid element: trial ``u = [0, d]``, its force ``q = [−f, f]``; ``[]`` when
    the site says it is busy."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as conn:
        conn.sendall(GOOD_HEADER + message(3, 0.0, d) + message(10))
        reply = receive(conn, 64)
        if reply == BUSY_LINE[:64]:
            return np.zeros(0)
        conn.sendall(message(99))
        assert receive(conn, 1) == b""  # the site has let it go
    return np.frombuffer(reply, dtype="<f8")


@pytest.mark.slow
def test_an_idle_or_deaf_element_does_not_block_the_site(serve: Callable[..., Server]) -> None:
    proc, port = serve("site", "serve", str(SITE))
    idle = socket.create_connection(("127.0.0.1", port), timeout=10)
    time.sleep(0.2)
    with socket.create_connection(("127.0.0.1", port), timeout=2) as second:
        told = receive(second, 1000)
    assert told == BUSY_LINE and told.count(b"\n") == 1
    assert idle.recv(16) == b""  # the idle one is let go after its header timeout (5 s)
    idle.close()
    np.testing.assert_allclose(force_of_trial(port, 0.001)[:2], [-2.0e3, 2.0e3])
    # an element that asks and never reads its answers is let go too. It sends whole
    # questions without end, from a thread that blocks as long as the site does not read.
    # Whatever the kernel's socket buffers hold, the site's answers fill them, the site is
    # stuck sending until its send timeout (5 s), and then the thread's send fails. (A send
    # that gave up inside a question would leave the site waiting for the rest of it, the
    # element-silence timeout of 60 s, not the send timeout.)
    deaf = socket.create_connection(("127.0.0.1", port))
    deaf.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    questions = message(7) * 10_000
    let_go = threading.Event()

    def ask_and_never_read() -> None:
        try:
            deaf.sendall(GOOD_HEADER + message(3, 0.0, 0.001))
            while True:
                deaf.sendall(questions)
        except OSError:
            let_go.set()  # the site let the connection go

    asking = threading.Thread(target=ask_and_never_read, daemon=True)
    asking.start()
    assert let_go.wait(30), "the site still serves an element that does not read its answers"
    for _ in range(10):  # the site may be just closing the deaf one's connection
        q = force_of_trial(port, 0.002)
        if q.size:
            break
        time.sleep(0.5)
    asking.join(timeout=10)
    deaf.close()
    np.testing.assert_allclose(q[:2], [-4.0e3, 4.0e3])
    seen, log = counters(proc)
    assert seen["timeout"] == 2 and seen["connections"] == 4
    assert "told the site is busy" in log


def test_sigterm_stops_a_site_with_an_idle_element_within_a_second(
    serve: Callable[..., Server],
) -> None:
    proc, port = serve("site", "serve", str(SITE))
    idle = socket.create_connection(("127.0.0.1", port), timeout=5)
    idle.sendall(GOOD_HEADER)  # a session, then silence
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=1.0)  # raises TimeoutExpired if the site is still blocked
    assert proc.returncode == 0
    idle.close()


# --- 9. absurd values ----------------------------------------------------------------


def test_a_command_outside_the_range_is_refused_counted_and_not_applied(
    spring_server: LabServer,
) -> None:
    client = spring_client(spring_server.port)
    measured, truth = open_client(client)
    assert client.exchange(0, np.array([0.1]), measured, truth)
    assert truth[0] == pytest.approx(0.1)
    assert not client.exchange(1, np.array([1e308]), measured, truth)
    assert (
        client.refused is not None and "actuator_displacement_command = 1e+308" in client.refused
    )
    assert "±0.25" in client.refused
    assert not client.exchange(2, np.array([-STROKE * 1.01]), measured, truth)  # 1 % beyond
    assert client.exchange(3, np.array([-STROKE]), measured, truth)  # the bound itself
    assert truth[0] == pytest.approx(-STROKE)
    client.close()
    assert spring_server.counters["out_of_range"] == 2 and spring_server.counters["steps"] == 2


def test_the_command_range_comes_from_the_lab_file() -> None:
    config, base = _site()
    stroke = command_ranges(config, base, build_lab(config, base)[0])
    assert stroke.tolist() == [0.25]  # [limits] actuator_stroke on the commanded quantity
    config = read_toml(LAB_TEST, "lab")
    lab, _ = build_lab(config, LAB_TEST.parent)
    # the shaker's servo voltage: its D/A's ±10 V; the damper current: [limits] channels
    assert [c.name for c in lab.command_channels] == ["shaker_command_voltage", "damper_current"]
    assert command_ranges(config, LAB_TEST.parent, lab).tolist() == [10.0, 2.0]
    config["limits"]["channels"] = {"damper_current": "1.5 A", "shaker_command_voltage": "4 V"}
    assert command_ranges(config, LAB_TEST.parent, lab).tolist() == [4.0, 1.5]  # the smallest
    del config["limits"]["channels"]
    with pytest.raises(ConfigError, match=r"limits\.channels\.damper_current"):
        command_ranges(config, LAB_TEST.parent, lab)


def _site() -> tuple[dict, Path]:
    return read_toml(SITE, "site"), SITE.parent


def test_a_lab_without_a_command_range_is_not_served(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lab = tmp_path / "lab.toml"
    lab.write_text(SITE.read_text().split("[limits]")[0])
    assert main(["lab", "serve", str(lab), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "limits.channels.actuator_displacement_command" in err[0]


def test_a_reading_that_is_not_finite_never_leaves_the_lab_server() -> None:
    config, base = _site()
    lab, dt = build_lab(config, base)
    server = LabServer(lab, dt, np.array([1.7e308]))  # a range too wide to protect it
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    client = spring_client(server.port, deadline=0.3)
    measured, truth = open_client(client)
    # 1e308 m in one 10 ms sample: a velocity of 1e310 m/s, a force of 2e314 N: not finite
    assert not client.exchange(0, np.array([1e308]), measured, truth)
    assert client.refused is None and np.all(np.isfinite(measured))
    assert server.counters["non_finite_reply"] == 1
    assert server.counters["steps"] == 1
    p, size = lab.compiled(1)
    rest = np.zeros(size)
    lab_reset(p[0], rest, np.zeros(3), np.zeros(3))
    np.testing.assert_array_equal(server.s[0], rest)  # the session ended at rest
    client.close()
    server.stop()
    thread.join(timeout=5)


def site_server(site: Site) -> Iterator[SiteServer]:
    server = SiteServer(site, port=0)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    yield server
    server.stop()
    thread.join(timeout=5)


def test_the_site_checks_d_as_well_as_u_and_never_sends_a_non_finite_answer() -> None:
    site = build_site(*_site())
    assert isinstance(site, Site) and site.stroke == STROKE
    for server in site_server(site):
        # finite u, infinite d = u2 − u1: the connection ends, the lab is untouched
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
            conn.sendall(GOOD_HEADER + message(3, -1e308, 1e308) + message(8))
            assert receive(conn, 64) == b""
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
            conn.sendall(GOOD_HEADER + message(3, 0.0, STROKE * 1.01) + message(8))
            assert receive(conn, 64) == b""
        # the next element sees a lab at rest, a finite velocity
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
            conn.sendall(GOOD_HEADER + message(3, 0.0, 0.001) + message(8))
            velocity = np.frombuffer(receive(conn, 64), dtype="<f8")[:2]
            conn.sendall(message(99))
        np.testing.assert_allclose(velocity, [-0.05, 0.05])  # 1 mm in 10 ms, u = a v / aᵀa
        assert server.counters["non_finite"] == 1 and server.counters["out_of_range"] == 1
    wide = Site(site.lab, "actuator_displacement", "actuator_velocity", "specimen_force", np.inf)
    for server in site_server(wide):  # no stroke: the force 2e6 N/m × 1e303 m is not finite
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
            conn.sendall(GOOD_HEADER + message(3, 0.0, 1e303) + message(10))
            assert receive(conn, 64) == b""
        assert server.counters["non_finite_reply"] == 1


# --- 10. HELLO flood -----------------------------------------------------------------


def test_hellos_from_a_flood_are_bounded_in_memory_and_refused_ones_not_stored() -> None:
    config, base = _site()
    lab, dt = build_lab(config, base)
    server = LabServer(lab, dt, np.array([STROKE]))
    try:
        for i in range(20_000):
            hello = pack(HELLO, i, 1, -1, 0, 0, (1.0, 3.0, dt))
            server.handle(hello, (f"10.{i // 65536 % 256}.{i // 256 % 256}.{i % 256}", 4000))
        assert len(server._challenges) == MAX_CHALLENGES
        assert len(server._budgets) == MAX_SOURCES
        # one source: HELLO_RATE at once, then dropped
        for i in range(100):
            server.handle(pack(HELLO, i, 1, -1, 0, 0, (1.0, 3.0, dt)), ("127.0.0.2", 4000))
        assert server.counters["rate_limited"] == 100 - HELLO_RATE
        # a refused HELLO (another dt) uses up its challenge and leaves nothing behind
        reply = parse(server.handle(pack(HELLO, 7, 1, -1, 0, 0, (1.0, 3.0, dt)), ("::1", 1)))
        assert reply.kind == CHALLENGE
        refused = server.handle(
            pack(HELLO, 7, 2, -1, reply.nonce, 0, (1.0, 3.0, 2 * dt)), ("::1", 1)
        )
        assert parse(refused).kind == REFUSED
        assert reply.nonce not in server._challenges and server._session is None
        again = server.handle(pack(HELLO, 7, 3, -1, reply.nonce, 0, (1.0, 3.0, dt)), ("::1", 1))
        assert again is None and server.counters["replayed"] == 1
    finally:
        server.stop()


FLOOD = """
import socket, sys, time
from hybridlab.net.frames import HELLO, pack
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
port, until = int(sys.argv[1]), time.monotonic() + float(sys.argv[2])
i = 0
while time.monotonic() < until:
    for _ in range(100):
        i += 1
        try:
            sock.sendto(pack(HELLO, i, 1, -1, 0, 0, (1.0, 3.0, 0.01)), ("127.0.0.1", port))
        except OSError:
            pass
print(i)
"""


@pytest.mark.slow
def test_a_hello_flood_does_not_starve_the_live_session(serve: Callable[..., Server]) -> None:
    proc, port = serve("lab", "serve", str(SITE))
    client = spring_client(port, deadline=0.5)
    measured, truth = open_client(client)
    flood = subprocess.Popen(
        [sys.executable, "-c", FLOOD, str(port), "4"], stdout=subprocess.PIPE, text=True,
        env={**os.environ},
    )  # fmt: skip
    time.sleep(0.5)
    answered = 0
    for k in range(200):
        answered += client.exchange(k, np.array([1e-4 * k]), measured, truth)
        time.sleep(0.01)
    client.close()
    sent = int(flood.communicate(timeout=30)[0])
    seen, _ = counters(proc)
    assert sent > 10_000 and seen["rate_limited"] > 0
    assert seen["sessions"] == 1 and seen.get("busy", 0) == 0  # nobody got in
    assert answered >= 198, answered  # served first: at most 1 % lost to the flood


# --- 8. keys kept secret -------------------------------------------------------------


def test_a_key_file_others_may_read_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    key = key_file(tmp_path, 0o644)
    assert main(["lab", "serve", str(SITE), "--port", "0", "--secret-file", str(key)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--secret-file" in err[0] and "chmod 600" in err[0], err
    with pytest.raises(ConfigError, match=r"lab\.secret_file.*chmod 600"):
        secret_from_file(key)
    key.chmod(0o600)
    assert secret_from_file(key) == b"0123456789abcdef0123456789abcdef"


def test_the_client_reads_its_key_from_a_file_of_the_test(
    tmp_path: Path, spring_server: LabServer
) -> None:
    test = remote_test(tmp_path, spring_server.port, "1 s", secret_file="key")
    key = key_file(tmp_path, 0o640)
    with pytest.raises(ConfigError, match=r"lab\.secret_file"):
        prepare(tomllib.loads(test.read_text()), tmp_path)
    key.chmod(0o600)
    side = prepare(tomllib.loads(test.read_text()), tmp_path).method.side
    assert side.secret == secret_from_file(key)


def test_a_secret_on_the_command_line_warns_once_and_a_file_does_not(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    proc, _ = serve("lab", "serve", str(SITE), "--secret", "visible")
    _, err = counters(proc)
    assert err.count("warning: --secret is visible") == 1
    proc, _ = serve("lab", "serve", str(SITE), "--secret-file", str(key_file(tmp_path)))
    _, err = counters(proc)
    assert "warning" not in err


# --- 11. ports and hosts -------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["lab", "serve", "SITE", "--port", "70000"], "--port: got 70000, expected a port"),
        (["lab", "serve", "SITE", "--port", "-1"], "--port: got -1, expected a port"),
        (["site", "serve", "SITE", "--port", "65536"], "--port: got 65536, expected a port"),
        (["run", "PORT", "--realtime"], "lab.port: got 70000, expected a UDP port"),
        (["run", "HOST", "--realtime"], "lab.host: got 'no.such.host.invalid', expected"),
    ],
)
def test_ports_and_hosts_are_checked_in_one_line(
    args: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    port = remote_test(tmp_path, 70000, "1 s")
    host = (tmp_path / "host.toml").resolve()
    host.write_text(
        port.read_text().replace("port = 70000", 'port = 47999\nhost = "no.such.host.invalid"')
    )
    names = {"SITE": str(SITE), "PORT": str(port), "HOST": str(host)}
    argv = [names.get(a, a) for a in args] + (
        ["-o", str(tmp_path / "r.h5")] if "run" in args else []
    )
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hybridlab: error: ") and says in err[0], err
    assert not (tmp_path / "r.h5").exists()


# --- 13. the server's watchdog -------------------------------------------------------


def test_a_silent_client_loses_its_session_and_the_lab_comes_to_rest(
    spring_server: LabServer,
) -> None:
    dead = spring_client(spring_server.port)
    measured, truth = open_client(dead)
    for k in range(3):
        assert dead.exchange(k, np.array([0.01]), measured, truth)
    assert spring_server.s[0].any()  # the lab is away from rest
    dead.live = False  # it dies: no BYE
    dead.close()
    time.sleep(spring_server.watchdog + 0.3)
    assert spring_server.counters["watchdog"] == 1 and spring_server._session is None
    # the lab ramped its command from the last one applied (10 mm) to rest, and holds it
    (rest,) = spring_server.rests
    ramp = 1.0 - np.arange(1, spring_server.ramp_ticks + 1) / spring_server.ramp_ticks
    np.testing.assert_allclose(rest["applied"][:, 0], 0.01 * ramp, rtol=0, atol=1e-12)
    p, size = spring_server.lab.compiled(1)
    at_rest = np.zeros(size)
    lab_reset(p[0], at_rest, np.zeros(3), np.zeros(3))
    n_cmd = spring_server.n_commands  # the state ends [held, latched, applied]
    keep = np.r_[0 : size - 2 * n_cmd - 1, size - n_cmd : size]
    np.testing.assert_array_equal(spring_server.s[0][keep], at_rest[keep])
    successor = spring_client(spring_server.port)
    open_client(successor)  # the next test gets the lab
    successor.close()
    assert spring_server.counters["sessions"] == 2


def test_a_live_session_is_not_ended_by_the_watchdog(spring_server: LabServer) -> None:
    client = spring_client(spring_server.port)
    measured, truth = open_client(client)
    for k in range(10):  # commands every 0.1 s, a third of the 0.3 s watchdog
        assert client.exchange(k, np.array([0.001]), measured, truth)
        time.sleep(0.1)
    client.close()
    assert spring_server.counters["watchdog"] == 0 and spring_server.counters["steps"] == 10


def test_no_frame_of_another_session_reaches_the_lab_after_a_takeover_attempt(
    spring_server: LabServer,
) -> None:
    owner = spring_client(spring_server.port)
    measured, truth = open_client(owner)
    assert owner.exchange(0, np.array([0.01]), measured, truth)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as thief:  # a HELLO by hand
        thief.connect(("127.0.0.1", spring_server.port))
        thief.settimeout(2)
        thief.send(pack(HELLO, 99, 1, -1, 0, 0, (1.0, 3.0, DT)))
        nonce = parse(thief.recv(MAX_FRAME)).nonce
        thief.send(pack(HELLO, 99, 2, -1, nonce, 0, (1.0, 3.0, DT)))
        assert parse(thief.recv(MAX_FRAME)).kind == REFUSED
        thief.send(pack(COMMAND, 99, 3, 1, nonce, 0, (0.2,)))  # its command: dropped
    assert owner.exchange(1, np.array([0.02]), measured, truth)
    assert truth[0] == pytest.approx(0.02)  # the owner's lab, not reset, not moved by 99
    owner.close()
    assert spring_server.counters["busy"] == 1 and spring_server.counters["steps"] == 2
