"""SIGINT (Ctrl-C) and SIGTERM ask a run to stop; the loop stops at its next check.

A run's loop installs :class:`StopSignals` for its duration: a signal then only records
that a stop was asked (``asked`` holds the signal numbers), and the loop tests it between
ticks (the real-time loop) or between compiled chunks of ticks (a virtual run), to end in
its safe stop with every sample so far kept. Nothing is raised inside the loop, so no
library between the signal and the loop can swallow it, and SIGTERM (a job scheduler's or
a service manager's stop) ends a run as Ctrl-C does instead of killing it unsaved. The
handlers in place before are restored when the loop ends.

Python delivers signals to the main thread only, so a loop in another thread installs
nothing (``asked`` stays empty).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

_Handler = Callable[[int, FrameType | None], Any] | int | None
"""A signal's handler as :func:`signal.signal` takes and returns it."""

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that ask a run to stop."""


class StopSignals:
    """The stop requests of one loop: :meth:`install` before it, :meth:`restore` after it
    (in a ``finally``); meanwhile each of :data:`STOP_SIGNALS` appends its number to
    :attr:`asked` (main thread only)."""

    def __init__(self) -> None:
        self.asked: list[int] = []
        self._previous: dict[int, _Handler] = {}

    def _ask(self, signum: int, frame: FrameType | None) -> None:
        self.asked.append(signum)

    def install(self) -> None:
        """Catch the stop signals (in the main thread; elsewhere nothing is installed)."""
        if threading.current_thread() is threading.main_thread():
            self._previous = {sig: signal.signal(sig, self._ask) for sig in STOP_SIGNALS}

    def restore(self) -> None:
        """Put back the handlers that were in place before :meth:`install`."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}
