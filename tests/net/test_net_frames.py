"""The frame layout byte by byte, and what the numerical side does with bad answers."""

from __future__ import annotations

import hashlib
import hmac
import socket
import struct
import threading
import time

import numpy as np
import pytest

from hybridlab.net.frames import (
    CHALLENGE,
    COMMAND,
    MEASUREMENT,
    READY,
    FrameBuffer,
    FrameError,
    pack,
    parse,
    unpack_from,
)
from hybridlab.net.remote import RemoteLab
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab


def test_the_layout_is_the_documented_one() -> None:
    data = pack(COMMAND, 0x0102030405060708, 9, -1, 0xA1B2C3D4E5F60718, 123456789, (1.5, -2.0),
                b"key")  # fmt: skip
    assert data[:4] == b"HLab" and data[4] == 2 and data[5] == COMMAND
    assert int.from_bytes(data[6:8], "big") == 2
    assert int.from_bytes(data[8:16], "big") == 0x0102030405060708
    assert int.from_bytes(data[16:24], "big") == 9
    assert int.from_bytes(data[24:32], "big", signed=True) == -1
    assert int.from_bytes(data[32:40], "big") == 0xA1B2C3D4E5F60718
    assert int.from_bytes(data[40:48], "big", signed=True) == 123456789
    assert struct.unpack(">2d", data[48:64]) == (1.5, -2.0)
    assert data[64:] == hmac.new(b"key", data[:64], hashlib.sha256).digest()
    frame = parse(data, b"key")
    assert (frame.kind, frame.seq, frame.step, frame.nonce) == (COMMAND, 9, -1, 0xA1B2C3D4E5F60718)
    np.testing.assert_array_equal(frame.values, [1.5, -2.0])
    with pytest.raises(FrameError, match="unauthenticated"):
        parse(data, b"other key")
    with pytest.raises(FrameError, match="unauthenticated"):  # the tag covers the nonce
        parse(data[:32] + bytes([data[32] ^ 1]) + data[33:], b"key")
    with pytest.raises(FrameError, match="malformed"):
        parse(data)  # a tagged frame where none is expected is too long for its n


@pytest.mark.parametrize("secret", [None, b"key"])
def test_a_frame_built_in_place_is_the_documented_one_and_is_read_in_place(
    secret: bytes | None,
) -> None:
    """``FrameBuffer`` (the per-tick frame of both ends) against the layout packed here with
    ``struct`` from the module docstring's table; ``unpack_from`` reads only the datagram's
    ``size`` bytes of a larger receive buffer."""
    frame = FrameBuffer(3)
    rng = np.random.default_rng(5)
    for seq in range(1, 50):  # the same buffer, frame after frame
        x = rng.normal(size=3) * 10.0 ** rng.integers(-300, 300, size=3)
        frame.values[:] = x
        sent = bytes(frame.seal(MEASUREMENT, 77, seq, seq - 1, 0xABC, -5, secret))
        body = struct.pack(">4sBBHQQqQq3d", b"HLab", 2, MEASUREMENT, 3, 77, seq, seq - 1,
                           0xABC, -5, *x.tolist())  # fmt: skip
        tag = hmac.new(secret, body, hashlib.sha256).digest() if secret else b""
        assert sent == body + tag
        received = bytearray(sent) + bytes(range(200))  # what follows is not the frame's
        head = unpack_from(received, len(sent), secret)
        assert head[:6] == (MEASUREMENT, 77, seq, seq - 1, 0xABC, -5)
        assert head[6] == tuple(x.tolist())  # bit for bit
    with pytest.raises(FrameError, match="malformed"):
        unpack_from(received, len(sent) + 1, secret)  # a size its n does not announce


def test_the_remote_side_skips_stale_forged_and_replayed_answers() -> None:
    lab = RemoteLab(VirtualLab(IdealActuator(1e-3)), "127.0.0.1", 1, 1e-3, 0.5, 3, b"key")
    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", 0))
    lab.peer = ("127.0.0.1", server.getsockname()[1])

    def answer() -> None:
        hello, peer = server.recvfrom(2048)
        session = parse(hello, b"key").session
        n = 0xC0FFEE
        server.sendto(pack(CHALLENGE, session, 1, -1, n, 0, (), b"key"), peer)
        hello = parse(server.recvfrom(2048)[0], b"key")
        assert hello.nonce == n and hello.session == session
        rest = np.zeros(6)
        server.sendto(pack(READY, session, 2, -1, n, 0, rest, b"key"), peer)
        command, peer = server.recvfrom(2048)
        assert parse(command, b"key").nonce == n
        x = parse(command, b"key").values[0]
        good = np.array([x, 0, 0, x, 0, 0])
        server.sendto(pack(MEASUREMENT, session, 3, 7, n, 0, good + 1, b"key"), peer)  # stale
        server.sendto(pack(MEASUREMENT, session, 4, 0, n, 0, good + 2, b"forged"), peer)
        server.sendto(pack(MEASUREMENT, session, 1, 0, n, 0, good + 3, b"key"), peer)  # old seq
        server.sendto(pack(MEASUREMENT, session, 5, 0, n + 1, 0, good + 4, b"key"), peer)  # nonce
        server.sendto(pack(MEASUREMENT, session, 6, 0, n, 0, good, b"key"), peer)
        server.recvfrom(2048)  # the next command goes unanswered: lost

    thread = threading.Thread(target=answer, daemon=True)
    thread.start()
    measured, truth = np.full(3, np.nan), np.full(3, np.nan)
    lab.open(2, measured, truth)
    assert np.all(measured == 0.0)
    assert lab.exchange(0, np.array([0.004]), measured, truth)
    np.testing.assert_array_equal(measured, [0.004, 0, 0])
    t0 = time.perf_counter()
    assert not lab.exchange(1, np.array([0.005]), measured, truth)
    assert time.perf_counter() - t0 >= 0.5  # waited out the deadline, then held
    np.testing.assert_array_equal(measured, [0.004, 0, 0])
    lab.close()
    thread.join(timeout=5)
    counts, series = lab.link()
    assert counts == {"frames_lost": 1.0, "frames_dropped": 3.0}  # forged, old seq, old nonce
    assert series["lost"].tolist() == [0.0, 1.0] and np.isnan(series["round_trip"][1])
    server.close()
