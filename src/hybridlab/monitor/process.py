"""The live monitor beside a real-time run: its process, its URL and its stop token.

:class:`LiveMonitor` is created by the command before the run and started by
:func:`hybridlab.engine.realtime.run_realtime` once the recording is in shared memory:
it starts the monitor process (:mod:`hybridlab.monitor.server`) with the names of the
shared blocks, waits until it listens, and ends it when the run is over. The process
reads the blocks and never writes them; the loop does no work for it. The stop token is
drawn here (``secrets.token_urlsafe``), given to the process on its standard input and
shown to the operator in the terminal only.
"""

from __future__ import annotations

import json
import os
import secrets
import select
import subprocess
import sys
from typing import Any

from hybridlab.errors import HybridlabError

START_TIMEOUT = 60.0
"""Seconds the monitor process may take to listen."""


class LiveMonitor:
    """The monitor of one real-time run (module docstring).

    Parameters
    ----------
    host, port
        Where the page is served (loopback by default; port 0: any free port).
    title
        The page's title (the test file's name).
    """

    def __init__(self, host: str, port: int, title: str) -> None:
        self.host = host
        self.port = port
        self.title = title
        self.token = secrets.token_urlsafe(12)
        self.url = ""
        self.process: subprocess.Popen[bytes] | None = None

    def start(self, job: dict[str, Any]) -> None:
        """Start the monitor process on the run's shared blocks and wait until it listens.

        Parameters
        ----------
        job
            ``recording``, ``status``, ``lateness``, ``compute`` (``[name, shape]`` of
            each block), ``channels``, ``dt``, ``every``, ``n_steps``, ``limits``
            (:class:`hybridlab.monitor.feeds.LiveFeed`).

        Raises
        ------
        HybridlabError
            When the process cannot listen (the port is taken) or does not start.
        """
        job = job | {
            "host": self.host,
            "port": self.port,
            "title": self.title,
            "token": self.token,
            "pid": os.getpid(),
        }
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hybridlab.monitor.server"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write(json.dumps(job).encode() + b"\n")
        self.process.stdin.flush()
        ready, _, _ = select.select([self.process.stdout], [], [], START_TIMEOUT)
        line = self.process.stdout.readline().decode().strip() if ready else ""
        if line.startswith("listening "):
            self.url = line.removeprefix("listening ")
            return
        self.close()
        if line.startswith("error "):
            raise HybridlabError(line.removeprefix("error "))
        raise HybridlabError(f"the monitor did not start within {START_TIMEOUT:g} s")

    def close(self, timeout: float = 10.0) -> None:
        """Tell the process the run is over; let it send the last update and end."""
        if self.process is None:
            return
        assert self.process.stdin is not None
        try:
            self.process.stdin.close()
        except BrokenPipeError:
            pass
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process = None


def parse_address(text: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """``PORT`` or ``HOST:PORT`` → ``(host, port)``; the host is loopback unless named.

    Raises
    ------
    HybridlabError
        When the port is not a number from 0 to 65535 (0: any free port).
    """
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not 0 <= number <= 65535:
        raise HybridlabError(
            f"monitor address {text!r}: expected PORT or HOST:PORT with a port from 0 to "
            "65535 (0: any free port)"
        )
    return host.strip("[]") or default_host, number
