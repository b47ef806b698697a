"""What the monitor page shows, computed from a run's recording as it grows.

A :class:`Feed` gives the recorded samples of member 0 (``(channels, N)``, of which the
first :meth:`Feed.recorded` are written), the loop's lateness and compute time of every
tick done, and the events so far. :class:`Scopes` turns what is new since its last call
into one JSON-ready update, decimated to about :data:`POINTS_PER_SECOND` points per second
of test time (every ``step``-th recorded sample, taken as it is: the page's points are
samples of the recording, never averages):

- the **key channels** of the method (target, command, measured; :data:`TRACKED`);
- the **tracking error** ``e_i = x_m(t_i) − r_i`` (``r`` the target, else the command;
  ``x_m(t_i)`` the measurement read at ``t_i``, which the loop records at sample
  ``i − 1``: docs/engine.md "The clock") and its **running RMS**
  ``√(Σ_{j≤i} e_j² / (i + 1))`` over every recorded sample, not only the points shown;
- the **synchronisation subspace plot**, ``x_m(t_i)`` against ``r_i`` (Mercan & Ricles
  2007);
- the **running delay estimate** and the **frequency evaluation index** (Guo et al. 2014,
  :func:`hybridlab.analysis.tracking.frequency_evaluation_index`) of the last
  :data:`FEI_WINDOW` seconds: amplitude ratio ``A₀``, delay ``δ`` and the dominant
  (power-weighted) frequency ``f_eq``, now and every :data:`FEI_STEP` s of test time;
- each value limit's **margin** ``|x| / limit`` now and its peak so far;
- the **lateness histogram** (bins of ``dt / 20`` from 0 to ``dt``, one more beyond) and
  the **overrun counter** (ticks with ``lateness + compute > dt``,
  :func:`hybridlab.engine.realtime.timing_summary`);
- the **events**.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from hybridlab.analysis.tracking import frequency_evaluation_index
from hybridlab.contracts import Event
from hybridlab.errors import HybridlabError

POINTS_PER_SECOND = 100.0
"""Points of each series sent per second of test time."""
FEI_WINDOW = 4.0
"""Seconds of recording the running delay estimate and the FEI are computed over (s)."""
FEI_STEP = 0.25
"""Test time between two points of the running delay estimate (s): the same history at
any replay speed."""
HISTOGRAM_BINS = 20
"""Lateness bins between 0 and ``dt`` (one more holds the ticks later than ``dt``)."""


@dataclass(frozen=True)
class Tracked:
    """The channels a test method tracks: ``target`` (what the structure asks for, or
    ``""``), ``command`` (what is sent) and the first of ``measured`` the run recorded."""

    target: str
    command: str
    measured: tuple[str, ...]


TRACKED = (
    Tracked(
        "target_displacement_1",
        "displacement_command_1",
        ("measured_actuator_displacement", "actuator_displacement"),
    ),
    Tracked(
        "",
        "shaker_velocity_command",
        ("measured_shaker_relative_velocity", "shaker_relative_velocity"),
    ),
    Tracked("", "effective_force_command", ("applied_force",)),
    Tracked("", "desired_force", ("measured_damper_force", "damper_force")),
    Tracked(
        "", "prescribed_displacement", ("measured_cylinder_displacement", "cylinder_displacement")
    ),
)
"""The tracked channels of each method family, in order of preference: actuator RTHS,
IFDL (the shaker's velocity loop), EFT (the force loop), the semi-active damper tests of
a shake table or a component test (the control law's desired force against the damper's),
force feedback (the prescribed displacement against the cylinder's)."""


@dataclass(frozen=True)
class LimitBar:
    """One value limit of the run: ``|channel| ≤ limit`` (SI); shown as
    ``value * display_scale`` in ``display_unit``."""

    name: str
    channel: str
    limit: float
    display_unit: str
    display_scale: float


class Feed(Protocol):
    """A growing (live) or replayed recording of member 0 of a run."""

    channels: list[tuple[str, str]]
    dt: float
    """Time between recorded samples (s)."""
    tick_dt: float
    """The loop's sample time (s)."""
    every: int
    duration: float
    limits: list[LimitBar]
    recording: np.ndarray
    """``(channels, N)`` samples, of which the first :meth:`recorded` are written."""
    lateness: np.ndarray | None
    compute: np.ndarray | None

    def recorded(self) -> int:
        """Samples written so far."""
        ...

    def ticks(self) -> int:
        """Ticks whose lateness and compute time are written."""
        ...

    def events(self) -> list[Event]:
        """The events so far."""
        ...

    def finished(self) -> bool:
        """Whether the recording will not grow any more."""
        ...


def _json(values: np.ndarray) -> list[float | None]:
    """A list for JSON: a non-finite value is ``null``."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


class Scopes:
    """The page's data, updated from a :class:`Feed` (module docstring).

    Raises
    ------
    HybridlabError
        When the recording holds none of the tracked channels of :data:`TRACKED`.
    """

    def __init__(self, feed: Feed) -> None:
        self.feed = feed
        names = [name for name, _ in feed.channels]
        self.units = dict(feed.channels)
        self.index = {name: j for j, name in enumerate(names)}
        tracked = next((t for t in TRACKED if t.command in self.index), None)
        measured = next((m for m in tracked.measured if m in self.index), "") if tracked else ""
        if tracked is None or not measured:
            known = ", ".join(t.command for t in TRACKED)
            raise HybridlabError(
                f"the monitor shows a tracked command ({known}) against its measurement; "
                f"this run records none: {', '.join(names)}"
            )
        self.target, self.command, self.measured = tracked.target, tracked.command, measured
        self.reference = self.target or self.command
        self.key = [c for c in (self.target, self.command, self.measured) if c]
        self.shift = 1 if feed.every == 1 else 0  # the reading at t_i is recorded at i − 1
        self.step = max(1, round(1.0 / (POINTS_PER_SECOND * feed.dt)))
        self.limits = [lim for lim in feed.limits if lim.channel in self.index]
        self.sent = 0  # next sample index a point is taken at (a multiple of step)
        self.summed = 0  # samples whose squared error is in sum_e2
        self.sum_e2 = 0.0
        self.peaks = np.zeros(len(self.limits))
        self.ticks_seen = 0
        self.overruns = 0
        self.counts = np.zeros(HISTOGRAM_BINS + 1, dtype=np.int64)
        self.last_index = -1
        self.peaked_to = 0  # samples whose magnitudes are in peaks
        self.fei_step = max(1, round(FEI_STEP / feed.dt))
        self.fei_next = self.fei_step  # samples the next delay point is computed over

    def header(self) -> dict[str, Any]:
        """What the page needs before the first update: names, units, limits, bins."""
        f = self.feed
        return {
            "duration": f.duration,
            "dt": f.dt,
            "step": self.step,
            "decimation_time": self.step * f.dt,
            "key": [
                {"name": c, "unit": self.units[c], "role": role}
                for c, role in (
                    (self.target, "target"),
                    (self.command, "command"),
                    (self.measured, "measured"),
                )
                if c
            ],
            "reference": self.reference,
            "measured": self.measured,
            "unit": self.units[self.reference],
            "limits": [
                {
                    "name": lim.name,
                    "channel": lim.channel,
                    "unit": lim.display_unit,
                    "limit": lim.limit * lim.display_scale,
                }
                for lim in self.limits
            ],
            "histogram_edges_us": _json(np.linspace(0.0, f.tick_dt, HISTOGRAM_BINS + 1) * 1e6),
            "fei_window": FEI_WINDOW,
            "timed": f.lateness is not None,
        }

    def _aligned(self, i: np.ndarray) -> np.ndarray:
        """``x_m(t_i)``: the measurement read at the instants of samples ``i``."""
        rec = self.feed.recording[self.index[self.measured]]
        j = i - self.shift
        return np.where(j >= 0, rec[np.maximum(j, 0)], 0.0)

    def update(self) -> dict[str, Any]:
        """Everything new since the last call (the first call: since the start)."""
        f = self.feed
        finished = f.finished()
        n = f.recorded()
        rec = f.recording
        points = np.arange(self.sent, n, self.step)
        if (
            finished
            and n > 0
            and (points.size == 0 or points[-1] != n - 1)
            and (self.last_index != n - 1)
        ):
            points = np.append(points, n - 1)  # the last sample, whatever the step
        if points.size:
            self.sent = int(points[-1]) - int(points[-1]) % self.step + self.step
            self.last_index = int(points[-1])
        out: dict[str, Any] = {
            "t": _json(points * f.dt),
            "series": {c: _json(rec[self.index[c], points]) for c in self.key},
            "finished": finished,
            "time": max(n - 1, 0) * f.dt,
            "samples": n,
        }
        ref = rec[self.index[self.reference]]
        measured = self._aligned(points)
        out["subspace"] = {"x": _json(ref[points]), "y": _json(measured)}
        # running RMS over every sample, read at the points (each at or after the last
        # sample of the previous update: the cumulative sum there is sum_e2)
        new = np.arange(self.summed, n)
        cum = np.concatenate(
            ([self.sum_e2], self.sum_e2 + np.cumsum((self._aligned(new) - ref[new]) ** 2))
        )
        rms = np.sqrt(cum[points - self.summed + 1] / (points + 1))
        self.sum_e2, self.summed = float(cum[-1]), n
        out["error"] = _json(measured - ref[points])
        out["rms"] = _json(rms)
        out["fei"] = self._fei(n)
        out["delays"] = []
        while self.fei_next <= n:
            if (point := self._fei(self.fei_next)) is not None:
                out["delays"].append(point)
            self.fei_next += self.fei_step
        out["limits"] = self._margins(n)
        out |= self._timing()
        out["events"] = [
            {"time": e.time, "kind": e.kind, "message": e.message} for e in f.events()
        ]
        return out

    def _fei(self, n: int) -> dict[str, float] | None:
        """FEI of the last :data:`FEI_WINDOW` seconds (``None``: too short or constant)."""
        start = max(0, n - round(FEI_WINDOW / self.feed.dt))
        if n - start < 16:
            return None
        i = np.arange(start, n)
        ref = self.feed.recording[self.index[self.reference], start:n]
        try:
            amplitude, delay, f_eq = frequency_evaluation_index(
                ref, self._aligned(i), self.feed.dt
            )
        except HybridlabError:  # the reference is constant (at rest)
            return None
        if not all(math.isfinite(v) for v in (amplitude, delay, f_eq)):
            return None
        return {
            "time": (n - 1) * self.feed.dt,
            "A": amplitude,
            "delay_ms": delay * 1e3,
            "f_eq": f_eq,
        }

    def _margins(self, n: int) -> list[dict[str, float]]:
        """``|x| / limit`` of each limit at the last sample, and the peak so far."""
        out = []
        rec = self.feed.recording
        for j, lim in enumerate(self.limits):
            row = rec[self.index[lim.channel]]
            fresh = np.abs(row[self.peaked_to : n])
            self.peaks[j] = max(self.peaks[j], float(np.nanmax(fresh, initial=0.0)))
            now = abs(float(row[n - 1])) if n else 0.0
            out.append(
                {
                    "name": lim.name,
                    "margin": now / lim.limit,
                    "peak": self.peaks[j] / lim.limit,
                    "value": now * lim.display_scale,
                }
            )
        self.peaked_to = n
        return out

    def _timing(self) -> dict[str, Any]:
        """New ticks into the lateness histogram and the overrun counter."""
        f = self.feed
        if f.lateness is None or f.compute is None:
            return {"histogram": None, "overruns": None, "ticks": None}
        k = f.ticks()
        late = f.lateness[self.ticks_seen : k]
        comp = f.compute[self.ticks_seen : k]
        self.overruns += int(np.count_nonzero(late + comp > f.tick_dt))
        bins = np.clip((late / f.tick_dt * HISTOGRAM_BINS).astype(int), 0, HISTOGRAM_BINS)
        self.counts += np.bincount(bins, minlength=HISTOGRAM_BINS + 1)
        self.ticks_seen = k
        return {"histogram": self.counts.tolist(), "overruns": self.overruns, "ticks": k}
