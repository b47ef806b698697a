"""A live line on the terminal while numba compiles the kernels of a first run.

A run on an empty or outdated kernel cache spends tens of seconds compiling before its
first tick (:mod:`hybridlab._kernel_cache`). On a terminal, :func:`install` shows that
time as it passes — how many of the run's kernels the cache lacks, how many of them have
been compiled so far — and removes the line when the compilation is over; a run whose
kernels load from the cache shows nothing. The count comes from the run loop before its
first call (:func:`hybridlab._kernel_cache.announce`); the progress from numba's
``numba:compile`` events, so it sees every real compilation and no cache load.
"""

from __future__ import annotations

import time
from typing import Any

from numba.core import event


class CompileNotice(event.Listener):
    """A transient rich status line, up while a top-level compilation runs.

    Parameters
    ----------
    console
        The ``rich.console.Console`` to draw on (the terminal's standard error).
    """

    def __init__(self, console: Any) -> None:
        self.console = console
        self.depth = 0
        self.compiled = 0
        self.expected = 0
        self.first: float | None = None
        self.status: Any = None

    def expect(self, count: int) -> None:
        """The run about to start compiles ``count`` kernels (the ones its cache lacks)."""
        self.expected = count
        self.compiled = 0

    def _text(self) -> str:
        elapsed = 0.0 if self.first is None else time.perf_counter() - self.first
        if self.expected:
            done = min(self.compiled, self.expected)
            return (
                f"compiling {self.expected} kernels (first run only): {done}/{self.expected}"
                f" done, {elapsed:.0f} s"
            )
        return f"compiling kernels (first run only): {self.compiled} done, {elapsed:.0f} s"

    def on_start(self, ev: event.Event) -> None:
        if self.depth == 0:
            if self.first is None:
                self.first = time.perf_counter()
            self.status = self.console.status(self._text())
            self.status.start()
        self.depth += 1

    def on_end(self, ev: event.Event) -> None:
        self.depth -= 1
        module = getattr(ev.data["dispatcher"].py_func, "__module__", "") or ""
        if module.startswith("hybridlab"):
            self.compiled += 1
        if self.status is None:
            return
        if self.depth == 0:
            self.status.stop()
            self.status = None
        else:
            self.status.update(self._text())


def install() -> CompileNotice:
    """Show the live line on standard error for every compilation of this process."""
    import sys

    from rich.console import Console

    from hybridlab._kernel_cache import COMPILING

    notice = CompileNotice(Console(file=sys.stderr))
    event.register("numba:compile", notice)
    COMPILING.append(notice.expect)
    return notice
