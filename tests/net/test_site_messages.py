"""The compiled message loop of ``site serve``: every answer of the protocol, for one and
two basic DOFs, against the ``OneActuator`` setup written out here from its equations
(module docstring of :mod:`hybridlab.net.site_server`), and a stop seen while an element
keeps asking.

The site is ``examples/site_linear_spring.toml``: an ideal actuator (``x_k = d_k``,
``v_k = (d_k − x_{k−1}) / dt``, dt = 10 ms) on a spring of k = 2.0e6 N/m. With
``a = [1]`` (n = 1) or ``a = [−1, 1]`` (n = 2): ``d = aᵀu``, a displacement or velocity
``x`` is read back as ``a x / aᵀa``, the force as ``q = a k d``, a stiffness as ``k a aᵀ``.
"""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hybridlab.net.lab_server import read_toml
from hybridlab.net.site_server import SIZES, SiteServer, build_site

SITE = Path(__file__).resolve().parents[2] / "examples" / "site_linear_spring.toml"
K = 2.0e6
"""The spring (N/m)."""
DT = 0.01
"""The lab's sample (s)."""
DATA_SIZE = 16
"""float64 per message: room for the largest answer (getDaq, 4n + 1) and a trial."""


def message(action: float, *values: float) -> bytes:
    out = np.zeros(DATA_SIZE, dtype="<f8")
    out[0] = action
    out[1 : 1 + len(values)] = values
    return out.tobytes()


def answer(conn: socket.socket) -> np.ndarray:
    data = b""
    while len(data) < 8 * DATA_SIZE:
        chunk = conn.recv(8 * DATA_SIZE - len(data))
        assert chunk, "the site closed the connection"
        data += chunk
    return np.frombuffer(data, dtype="<f8")


def ask(conn: socket.socket, action: int) -> np.ndarray:
    conn.sendall(message(action))
    return answer(conn)


@pytest.fixture
def server() -> SiteServer:
    site = build_site(read_toml(SITE, "site"), SITE.parent)
    server = SiteServer(site, port=0)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    yield server
    server.stop()
    thread.join(timeout=5)


def expected(n: int, d: float, previous: float, t: float) -> dict[int, np.ndarray]:
    """The values of each answer (action → numbers) after a trial ``d`` from a lab whose
    actuator was at ``previous``, with time ``t`` (the setup's equations)."""
    a = np.array([1.0]) if n == 1 else np.array([-1.0, 1.0])
    back = a / (a @ a)
    x, v, f = d, (d - previous) / DT, K * d
    stiffness = K * np.outer(a, a).ravel(order="F")
    zeros = np.zeros(n)
    return {
        6: np.concatenate([back * x, back * v, zeros, a * f, [t]]),
        7: back * x,
        8: back * v,
        9: zeros,
        10: a * f,
        11: np.array([t]),
        12: stiffness,
        13: stiffness,
        14: np.zeros(n * n),
        15: np.zeros(n * n),
    }


def trial(n: int, d: float, t: float) -> bytes:
    """setTrialResponse of ``d = aᵀu`` (the end nodes at 3 mm and 3 mm + d for n = 2),
    zero velocity and acceleration, time ``t``."""
    u = [d] if n == 1 else [0.003, 0.003 + d]
    return message(3, *u, *[0.0] * (2 * n), t)


def check(conn: socket.socket, n: int, want: dict[int, np.ndarray], tangent: bool) -> None:
    for action, values in want.items():
        got = ask(conn, action)
        if action in (12, 13):
            # a linear spring's central difference: exact but for rounding
            np.testing.assert_allclose(got[: values.size], values, rtol=1e-9, err_msg=action)
        else:
            np.testing.assert_allclose(got[: values.size], values, rtol=1e-12, err_msg=action)
        assert not got[values.size :].any(), f"action {action}: zeros after the values"
        if not tangent:
            break


@pytest.mark.parametrize("n", [1, 2])
def test_every_answer_follows_the_setup_from_the_committed_state(
    server: SiteServer, n: int
) -> None:
    header = SIZES.pack(n, n, n, 0, 1, n, n, n, n, 1, DATA_SIZE)
    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
        conn.sendall(header + message(1) + message(2) + trial(n, 0.004, 0.01))
        check(conn, n, expected(n, 0.004, 0.0, 0.01), tangent=True)
        # a second trial of the same step starts from the committed lab (at rest), not
        # from the first trial: its velocity is from 0
        conn.sendall(trial(n, 0.002, 0.01) + message(4))
        check(conn, n, expected(n, 0.002, 0.0, 0.01), tangent=True)
        # committed: the next step's trial starts from 2 mm
        conn.sendall(message(5) + trial(n, -0.001, 0.02))
        check(conn, n, expected(n, -0.001, 0.002, 0.02), tangent=True)
        conn.sendall(message(99))
        assert conn.recv(1) == b""  # the site has let it go
    assert server.counters["commits"] == 1
    assert server.counters["messages"] == 3 + 10 + 2 + 10 + 2 + 10 + 1


def test_a_stop_ends_a_connection_that_keeps_asking(server: SiteServer) -> None:
    """The element never falls silent, so only the loop's own look at the stop flag (before
    each receive and each send) can end the connection: the request after the stop is not
    answered."""
    header = SIZES.pack(1, 0, 0, 0, 0, 1, 0, 0, 1, 0, DATA_SIZE)
    answers = 0
    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
        conn.sendall(header + message(3, 0.001))
        assert ask(conn, 10)[0] == pytest.approx(K * 0.001, rel=1e-12)
        while True:
            if answers == 100:
                server.stopped.set()
                began = time.monotonic()
            try:
                conn.sendall(message(14))
                got = conn.recv(8 * DATA_SIZE, socket.MSG_WAITALL)
            except ConnectionResetError:
                break
            if len(got) < 8 * DATA_SIZE:
                break
            answers += 1
        took = time.monotonic() - began
    assert answers == 100 and took < 1.0
    assert server.counters["stopped"] == 1
