"""The executor of a virtual run: :func:`run_virtual` steps the compiled loop of
:mod:`hybridlab.engine.loop` (the tick, its stops and the events of a run, written once)
over every batch member.

A part that is Python — a remote side, or a method that takes its step in Python (an
OpenSees substructure) — is stepped by the tick-by-tick loop of
:func:`hybridlab.engine.realtime.run_realtime`, unpaced. :func:`exit_status` and
:func:`stop_cause` are the exit status and the words of ``hybridlab run`` for a result.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext

import numba
import numpy as np

from hybridlab.contracts import linked
from hybridlab.engine.loop import (
    ST_STOP,
    CompiledMethod,
    Prepared,
    _result,
    prepare_run,
    stepped_in_python,
)
from hybridlab.engine.result import Result
from hybridlab.engine.stop_signals import StopSignals

STOP_CAUSES = {
    "limit_trip": "a limit trip",
    "numerical_instability": "a numerical instability",
    "interrupted": "an interrupt",
    "overrun_abort": "too many consecutive overruns",
    "communication_loss": "the loss of the link to the physical side",
    "link_fault": "a fault of the link to the controller",
    "loop_exception": "an exception in the real-time loop",
    "recording_failed": "a failure of the recording",
}
"""What stopped a run, by event kind, as the command line says it."""

EXIT_TRIP = 3
"""Exit status of ``hybridlab run`` when a limit trip stopped the run."""
EXIT_INSTABILITY = 4
"""Exit status of ``hybridlab run`` when the run went non-finite."""
EXIT_INTERRUPTED = 130
"""Exit status of ``hybridlab run`` stopped by Ctrl-C (128 + SIGINT, the shell's rule)."""
EXIT_FAULT = 6
"""Exit status of ``hybridlab run`` when the run's own machinery failed (an exception in the
real-time loop, the recording writer, the disk)."""

Progress = Callable[[int, int], None]

CHUNK = 1 << 14
"""Ticks per compiled call: Ctrl-C is noticed between calls (a few ms apart)."""


def run_virtual(
    method: CompiledMethod,
    n_steps: int | None = None,
    *,
    config: str = "",
    progress: Progress | None = None,
    record_every: int = 1,
    chunk: int = 0,
    ready: Callable[[], None] | None = None,
) -> Result:
    """Run ``method`` on its side as fast as the CPU allows; return its :class:`Result`.

    Parameters
    ----------
    method
        The test method (built with its structure, excitation and physical side).
    n_steps
        Ticks to run; default the method's own ``n_steps``.
    config
        Resolved configuration text stored with the result.
    progress
        Called as ``progress(k, n_steps)`` after each chunk of ticks.
    record_every
        Record every ``record_every``-th tick; the result's ``dt`` is then
        ``record_every * method.dt``.
    chunk
        Ticks per compiled call (0: all at once unless ``progress`` asks for updates).
        Ctrl-C (SIGINT) or SIGTERM stops the run at the end of the chunk under way, with an
        ``interrupted`` event and every sample so far (:mod:`hybridlab.engine.stop_signals`).
    ready
        Called once the loop is compiled (or loaded) and its first tick is next: a
        Ctrl-C before it stops the command with no result, since no sample exists yet.
    """
    n = method.n_steps if n_steps is None else n_steps
    if stepped_in_python(method) or linked(method.side):
        from hybridlab.engine.realtime import run_realtime

        return run_realtime(method, n, config=config, record_every=record_every, paced=False)
    run = prepare_run(method, record_every)
    step = chunk or (max(1, n // 50) if progress is not None else CHUNK)
    threads = min(numba.get_num_threads(), method.batch)
    with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
        advance = _members(run, record_every, threads, pool)
        advance(0, 0)  # compile or load the loop before the clock starts
        if ready is not None:
            ready()
        start = time.perf_counter()
        interrupted_at = None
        k = 0
        stops = StopSignals()
        stops.install()
        try:
            while k < n:
                k1 = min(n, k + step)
                advance(k, k1)
                k = k1
                if progress is not None:
                    progress(k, n)
                if stops.asked:
                    interrupted_at = k
                    break
                if np.all(run.status[:, ST_STOP] >= 0):
                    break
        except KeyboardInterrupt:  # raised by a callback (``progress``) in the loop
            interrupted_at = k
        finally:
            stops.restore()
    wall = time.perf_counter() - start
    return _result(method, run, wall, config, interrupted_at)


def _members(
    run: Prepared, every: int, threads: int, pool: ThreadPoolExecutor | None
) -> Callable[[int, int], None]:
    """``advance(k0, k1)``: ticks ``k0 … k1 − 1`` of every member still running.

    Each member is one call of the loop's compiled ``run_member``, which releases the GIL;
    with ``threads > 1`` the members are split into ``threads`` contiguous shares, one
    thread each, so that the cores step them side by side.
    """
    member = run.loop.run_member
    arrays = run.arrays
    status = run.status
    shares = np.array_split(np.arange(status.shape[0]), max(1, threads))

    def share(k0: int, k1: int, members: np.ndarray) -> None:
        for b in members:
            if status[b, ST_STOP] < 0.0:
                member(int(b), k0, k1, every, *arrays)

    def advance(k0: int, k1: int) -> None:
        if pool is None:
            share(k0, k1, shares[0])
            return
        for done in [pool.submit(share, k0, k1, members) for members in shares]:
            done.result()

    return advance


def exit_status(result: Result) -> int:
    """0; :data:`EXIT_FAULT` after an exception in the loop or a failed recording;
    :data:`EXIT_INTERRUPTED` after Ctrl-C or an overrun abort; :data:`EXIT_INSTABILITY`
    after a non-finite state; :data:`EXIT_TRIP` after a limit trip or the communication
    watchdog's trip or a fault of a controller's link (in that order of precedence)."""
    kinds = {e.kind for e in result.events}
    if "loop_exception" in kinds or "recording_failed" in kinds:
        return EXIT_FAULT
    if "interrupted" in kinds or "overrun_abort" in kinds:
        return EXIT_INTERRUPTED
    if "numerical_instability" in kinds:
        return EXIT_INSTABILITY
    if kinds & {"limit_trip", "communication_loss", "link_fault"}:
        return EXIT_TRIP
    return 0


def stop_cause(result: Result) -> str:
    """What stopped ``result`` before its end, in words (:data:`STOP_CAUSES`), the first
    such event — for a link fault with what the controller's frame was refused for (its
    ``frame_refused`` event); ``""`` for a run that reached its end."""
    for event in result.events:
        if event.kind in STOP_CAUSES:
            refused = [e.message for e in result.events if e.kind == "frame_refused"]
            if event.kind == "link_fault" and refused:
                return f"{STOP_CAUSES[event.kind]} ({refused[0]})"
            return STOP_CAUSES[event.kind]
    return ""
