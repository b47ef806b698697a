"""The two sources of the monitor page: a run's shared memory, and a result file.

:class:`LiveFeed` attaches to the shared memory of a real-time run
(:mod:`hybridlab.engine.recording`): the recording, the status the loop updates every
tick, and the lateness and compute time of every tick. It reads them and never writes:
the loop does no work for the monitor. The events are those the status says (a limit
trip, a stop asked for, a non-finite state), as the executor words them when the run
ends (:func:`hybridlab.engine.loop._result`).

:class:`ReplayFeed` plays a result file back at ``speed`` times its own pace: the samples
of the first ``speed · t_wall`` seconds are "recorded", the events up to then have
happened.
"""

from __future__ import annotations

import json
import math
import time
from multiprocessing import resource_tracker
from multiprocessing.shared_memory import SharedMemory
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.contracts import Event
from hybridlab.engine.loop import (
    NON_FINITE,
    ST_DONE,
    ST_LIMIT,
    ST_REASON,
    ST_STOP,
    ST_TRIP_TICK,
    STOPS,
)
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.monitor.scopes import LimitBar


def _attach(name: str, shape: tuple[int, ...]) -> tuple[SharedMemory, np.ndarray]:
    """A read view of shared block ``name`` (the run's process owns and removes it)."""
    block = SharedMemory(name=name)
    resource_tracker.unregister(block._name, "shared_memory")  # type: ignore[attr-defined]
    view = np.ndarray(shape, dtype=np.float64, buffer=block.buf)
    return block, view


class LiveFeed:
    """The shared memory of a running real-time run (module docstring).

    Parameters
    ----------
    job
        What :class:`hybridlab.monitor.process.LiveMonitor` sends: the blocks'
        ``[name, shape]`` (``recording``, ``status``, ``lateness``, ``compute``),
        ``channels``, ``dt`` (the loop's), ``every``, ``n_steps``, ``limits`` (the value
        limits shown) and ``limit_names`` (every limit, in the order of the status).
    """

    def __init__(self, job: dict[str, Any]) -> None:
        self.blocks = []
        views = {}
        for key in ("recording", "status", "lateness", "compute"):
            name, shape = job[key]
            block, views[key] = _attach(name, tuple(shape))
            self.blocks.append(block)
        self.recording = views["recording"][:, 0, :]
        self.status = views["status"]
        self.lateness: np.ndarray | None = views["lateness"]
        self.compute: np.ndarray | None = views["compute"]
        self.channels = [(name, unit) for name, unit in job["channels"]]
        self.tick_dt = float(job["dt"])
        self.every = int(job["every"])
        self.dt = self.tick_dt * self.every
        self.n_steps = int(job["n_steps"])
        self.duration = self.n_steps * self.tick_dt
        self.limits = [LimitBar(*lim) for lim in job["limits"]]
        self.limit_names = list(job["limit_names"])
        self.over = False
        self.stopped_here = False  # the stop button asked for the stop

    def _done(self) -> int:
        """Ticks recorded: those completed, or where the run stopped once it has (as the
        executor counts them for the result)."""
        stop = self.status[0, ST_STOP]
        return int(stop) if stop >= 0 else int(max(0.0, self.status[0, ST_DONE]))

    def recorded(self) -> int:
        return min(self.recording.shape[1], -(-self._done() // self.every))

    def ticks(self) -> int:
        """Ticks timed: the loop stores a tick's lateness and compute time after the tick
        has counted itself done, so the last one is complete only once the run is over."""
        assert self.lateness is not None
        done = self._done() if self.over else self._done() - 1
        return max(0, min(done, self.lateness.size))

    def finished(self) -> bool:
        return self.over

    def events(self) -> list[Event]:
        st = self.status[0]
        trip = st[ST_TRIP_TICK]
        if trip < 0:
            if st[ST_REASON] == NON_FINITE:
                return [
                    Event(
                        st[ST_STOP] * self.tick_dt,
                        "numerical_instability",
                        "the state became non-finite",
                    )
                ]
            return []
        why = int(st[ST_LIMIT])
        t = trip * self.tick_dt
        if why < 0 and why in STOPS:
            kind, text = STOPS[why]
            if kind == "interrupted" and self.stopped_here:
                text = text.replace("by the user", "by the user from the monitor page")
            return [Event(t, kind, text)]
        if 0 <= why < len(self.limit_names):
            name = self.limit_names[why].replace("_", " ")
            return [Event(t, "limit_trip", f"{name} exceeds its limit")]
        return []

    def close(self) -> None:
        """Detach from the blocks (the run's process removes them)."""
        self.recording = self.status = None  # type: ignore[assignment]
        self.lateness = self.compute = None
        for block in self.blocks:
            block.close()


def _limits_of(result: Result) -> list[LimitBar]:
    """The value limits of a result, as :func:`hybridlab.analysis.capacity.limit_use`
    stored them."""
    use = result.attributes.get("limit_use") or {}
    if isinstance(use, str):
        use = json.loads(use)
    return [
        LimitBar(
            name, u["channel"], float(u["limit"][0]), u["display_unit"], float(u["display_scale"])
        )
        for name, u in use.items()
    ]


class ReplayFeed:
    """A result file played back at ``speed`` × its own pace (module docstring).

    Raises
    ------
    ConfigError
        When ``speed`` is not a positive number.
    DataFileError
        When the file cannot be read as a result.
    """

    def __init__(self, path: Path, speed: float, clock: Any = time.monotonic) -> None:
        if not speed > 0.0 or math.isnan(speed):
            raise ConfigError("--speed", speed, "a positive factor of the run's own pace")
        result = Result.load(path)
        if result.n_steps == 0:
            raise DataFileError(f"{path}: the result holds no samples")
        self.channels = [(name, result.units.get(name, "")) for name in result.signals]
        self.recording = np.stack([np.asarray(result[name][0]) for name, _ in self.channels])
        self.every = int(result.timing.get("record_every", 1) or 1)
        self.dt = float(result.dt)
        self.tick_dt = self.dt / self.every
        self.duration = self.recording.shape[1] * self.dt
        self.limits = _limits_of(result)
        timing = result.tick_timing
        self.lateness = np.asarray(timing["lateness"]) if "lateness" in timing else None
        self.compute = np.asarray(timing["compute"]) if "compute" in timing else None
        self.all_events = sorted(result.events, key=lambda e: e.time)
        self.speed = speed
        self.clock = clock
        self.started = clock()

    def _now(self) -> float:
        """Test time replayed so far (s)."""
        return (self.clock() - self.started) * self.speed

    def recorded(self) -> int:
        n = self.recording.shape[1]
        return n if self.speed == math.inf else min(n, int(self._now() / self.dt) + 1)

    def ticks(self) -> int:
        assert self.lateness is not None
        return min(self.lateness.size, self.recorded() * self.every)

    def finished(self) -> bool:
        return self.recorded() == self.recording.shape[1]

    def events(self) -> list[Event]:
        if self.finished():
            return list(self.all_events)
        last = (self.recorded() - 1) * self.dt  # the time of the last sample replayed
        return [e for e in self.all_events if e.time <= last + 0.5 * self.dt]
