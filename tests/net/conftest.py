"""``hybridlab`` servers in their own processes."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator

import pytest

Server = tuple[subprocess.Popen, int]


@pytest.fixture
def serve() -> Iterator[Callable[..., Server]]:
    """``serve("lab", "serve", FILE, …)``: a ``hybridlab`` server on any free port (the
    port it prints); every server still running at the end is stopped."""
    started: list[subprocess.Popen] = []

    def start(*args: str) -> Server:
        proc = subprocess.Popen(
            [sys.executable, "-m", "hybridlab.cli", *args, "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        started.append(proc)
        assert proc.stdout is not None
        line = proc.stdout.readline()
        found = re.findall(r"127\.0\.0\.1:(\d+)", line)  # its own address comes last
        if not found:
            _, err = proc.communicate(timeout=10)
            raise AssertionError(f"the server did not start: {line}{err}")
        return proc, int(found[-1])

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=10)
