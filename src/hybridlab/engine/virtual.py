"""The virtual executor: a test method run as fast as the CPU allows, for a whole batch."""

from __future__ import annotations

import time
from collections.abc import Callable

from hybridlab.engine.recorder import Recorder
from hybridlab.engine.result import Event, Result
from hybridlab.engine.safety import LimitTrip
from hybridlab.methods.base import TestMethod

Progress = Callable[[int, int], None]


def run_virtual(
    method: TestMethod,
    n_steps: int,
    *,
    config: str = "",
    progress: Progress | None = None,
    progress_every: int = 0,
    record_every: int = 1,
) -> Result:
    """Run ``method`` for ``n_steps`` ticks and return its :class:`Result`.

    Parameters
    ----------
    method
        The test method (already built with its structure, excitation and physical side).
    n_steps
        Number of ticks ``N``; sample ``k`` is time ``k*dt``.
    config
        Resolved configuration text stored with the result.
    progress
        Called as ``progress(k, n_steps)`` every ``progress_every`` ticks.
    progress_every
        Tick interval between progress calls (0: never).
    record_every
        Record every ``record_every``-th tick only; the result's ``dt`` is then
        ``record_every * method.dt``.

    A :class:`~hybridlab.engine.safety.LimitTrip` raised inside a tick ends the run; every
    sample recorded up to then is kept and the trip becomes an event.
    """
    method.reset()
    recorder = Recorder(method.signal_units, method.batch, n_steps, every=record_every)
    events: list[Event] = []
    start = time.perf_counter()
    k = -1
    try:
        for k in range(n_steps):
            method.step(k, recorder)
            if progress is not None and progress_every and (k + 1) % progress_every == 0:
                progress(k + 1, n_steps)
    except LimitTrip as trip:
        events.append(Event(time=trip.time, kind="limit_trip", message=str(trip)))
    events.extend(getattr(method, "events", []))
    events.sort(key=lambda e: e.time)
    wall = time.perf_counter() - start
    return Result(
        dt=method.dt * record_every,
        signals=recorder.signals(),
        units=dict(method.signal_units),
        config=config,
        method=method.name,
        events=events,
        timing={"wall_time": wall, "ticks": float(k + 1), "record_every": float(record_every)},
        attributes=dict(method.attributes),
    )
