"""Several physical sides in one test: ``[lab] type = "multi_site"``.

A test whose experimental DOFs sit in different labs — UI-SimCor's two-site frame, one
experimental column in each lab — has one physical side per lab, each in process (a
virtual lab of :mod:`hybridlab.plants`) or behind ``hybridlab lab serve``
(:mod:`hybridlab.net.remote`). :class:`MultiSite` joins them into the one side a method
steps:

- its command and measurement channels are each side's, in the order of the sides, named
  ``NAME_channel`` (``west_specimen_force``); each side has one command per device, so
  the sides' order is the order of the structure's devices;
- every tick of the test's one clock it sends each side its commands and takes each
  side's measurement of the same tick (an in-process side is stepped by its compiled
  kernel, a remote one exchanges frames), so every side is exchanged every tick;
- the limits of each side are its own (``[limits]`` keys apply to every side that
  declares them, ``channels`` bound any side's channel by its prefixed name);
- **the safe stop is common**: a stop of the test — a limit trip on any side's channel,
  an interrupt, an exception — hands the ramp ``r`` to every side, which ramps its own
  commands from what it applied last to their rest values (:mod:`hybridlab.engine.safe_stop`;
  a served side gets it in STOP frames, :mod:`hybridlab.net.frames`), exactly as the same
  sides in one process. A remote side whose link is lost stops the run at once and rests
  on its own watchdog; when the session ends — a lost link, a refused frame, or the run's
  end — every in-process side that is not at rest yet goes on down the line of the test's
  ramp, ``r − i/R`` from the last ``r`` (1 when no stop had begun) with ``R`` the ticks of
  the test's ``[limits] ramp_time`` (:func:`~hybridlab.engine.safe_stop.rest_of_ramp`), as
  ``lab serve`` rests its lab when a session ends (the ramp of a virtual lab is simulated,
  so it is not paced).

It is stepped by the executor's tick-by-tick loop (a remote side), in real time
(``hybridlab run --realtime``) or on a virtual clock (a virtual run: each tick waits for
every side, so a remote side's ``deadline`` should then exceed its slowest round trip).
"""

from __future__ import annotations

import importlib
import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np

from hybridlab.contracts import Channel, Event, Limit, linked
from hybridlab.engine.safe_stop import ramp_ticks, rest_of_ramp
from hybridlab.errors import ConfigError


def _renamed(name: str, channels: tuple[Channel, ...]) -> tuple[Channel, ...]:
    return tuple(Channel(f"{name}_{c.name}", c.unit, c.rest) for c in channels)


class MultiSite:
    """Physical sides joined into one (module docstring).

    Parameters
    ----------
    sides
        ``{name: side}`` in device order: virtual labs or :class:`RemoteLab`\\ s, each
        with one command channel per device it carries.
    dt
        The test's sample time (s).
    ramp_time
        The test's ramp time (s, ``[limits] ramp_time``): the in-process sides' rest at the
        session's end goes on down its line.
    """

    remote = True
    kernel = ("hybridlab.net.remote", "remote_exchange", "remote_reset")
    """Compiled pieces of the generated loop: the sides are stepped here, in Python."""
    ramps_on_loss = False

    def __init__(self, sides: Mapping[str, Any], dt: float, ramp_time: float) -> None:
        if len(sides) < 2:
            raise ConfigError("lab.sides", list(sides), "two sides or more")
        self.names = list(sides)
        self.sides = list(sides.values())
        self.dt = dt
        self.ramp_ticks = ramp_ticks(ramp_time, dt)
        for name, side in sides.items():
            if side.measurement_channels != side.truth_channels:
                raise ConfigError(f"lab.sides.{name}", side.title, "a side measuring its channels")
        self.command_channels = sum(
            (_renamed(n, s.command_channels) for n, s in sides.items()), ()
        )
        self.truth_channels = sum((_renamed(n, s.truth_channels) for n, s in sides.items()), ())
        self.measurement_channels = self.truth_channels
        self.sensed = sum((_renamed(n, s.sensed) for n, s in sides.items()), ())
        self.commands = self._slices([len(s.command_channels) for s in self.sides])
        self.channels = self._slices([len(s.truth_channels) for s in self.sides])
        self.remotes = [s for s in self.sides if linked(s)]
        self.plant = self.sides[0].plant
        names = {c.name for c in self.truth_channels}
        self.force_channels = tuple(
            f"{n}_specimen_force"
            for n, s in sides.items()
            for _ in s.command_channels
            if f"{n}_specimen_force" in names
        )
        self.displacement_channels = tuple(
            f"{n}_actuator_displacement"
            for n, s in sides.items()
            if f"{n}_actuator_displacement" in names
        )
        self.steppers: list[Any] = []
        self.states: list[np.ndarray] = []
        self.parameters: list[np.ndarray] = []
        self.last_ramp, self.last_tick, self.n_ticks = 1.0, -1, 0
        self.rests: list[dict[str, Any]] = []

    @staticmethod
    def _slices(sizes: list[int]) -> list[slice]:
        edges = np.concatenate(([0], np.cumsum(sizes))).astype(int)
        return [slice(int(a), int(b)) for a, b in itertools.pairwise(edges)]

    @property
    def title(self) -> str:
        """The sides, by name."""
        return ", ".join(f"{n}: {s.title}" for n, s in zip(self.names, self.sides, strict=True))

    @property
    def max_lost(self) -> int:
        """Consecutive lost frames of any remote side that trip the test."""
        return min(r.max_lost for r in self.remotes) if self.remotes else 1 << 62

    @property
    def refused(self) -> str | None:
        """The first answer a remote side refused (:class:`RemoteLab`), if any."""
        return next((r.refused for r in self.remotes if r.refused is not None), None)

    def with_specimen(self, specimen: object) -> MultiSite:
        """The same sides: each loads the specimen of its own table (or its server's)."""
        return self

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Each side's limits for ``given``, named and bound by its prefixed channel."""
        out = []
        for name, side in zip(self.names, self.sides, strict=True):
            for lim in side.limits(given):
                out.append(
                    Limit(
                        f"{name}_{lim.name}",
                        f"{name}_{lim.channel}",
                        lim.value,
                        lim.display_unit,
                        lim.display_scale,
                        lim.rate,
                    )
                )
        return out

    def compiled(self, batch: int) -> tuple[np.ndarray, int]:
        """No parameters and no state in the executor's arrays: each side keeps its own."""
        return np.zeros((batch, 1)), 0

    def open(self, n_ticks: int, measured: np.ndarray, truth: np.ndarray) -> None:
        """Bring every in-process side to rest and open every remote side's session."""
        self.steppers, self.states, self.parameters = [], [], []
        self.last_ramp, self.last_tick, self.n_ticks = 1.0, -1, n_ticks
        opened = []
        try:
            for side, ch in zip(self.sides, self.channels, strict=True):
                if linked(side):
                    side.open(n_ticks, measured[ch], truth[ch])
                    opened.append(side)
                    self.steppers.append(None)
                    self.parameters.append(np.zeros(1))
                    self.states.append(np.zeros((1, 1)))
                    continue
                module, exchange, reset = side.kernel
                kernels = importlib.import_module(module)
                p, size = side.compiled(1)
                s = np.zeros((1, size))
                getattr(kernels, reset)(p[0], s[0], measured[ch], truth[ch])
                self.steppers.append(getattr(kernels, exchange))
                self.parameters.append(p)
                self.states.append(s)
        except BaseException:
            for side in opened:
                side.close()
            # nothing has run: the sides brought to rest so far are still at rest, and
            # :meth:`close` has nothing to ramp
            self.steppers, self.states, self.parameters = [], [], []
            raise

    def exchange(
        self,
        k: int,
        command: np.ndarray,
        measured: np.ndarray,
        truth: np.ndarray,
        ramp: float = 1.0,
    ) -> bool:
        """Tick ``k`` on every side, with the test's ramp (module docstring); ``False``
        when a remote side's measurement was lost (the others are exchanged all the same)."""
        self.last_ramp, self.last_tick = ramp, k
        answered = True
        for side, step, p, s, cmd, ch in zip(
            self.sides,
            self.steppers,
            self.parameters,
            self.states,
            self.commands,
            self.channels,
            strict=True,
        ):
            if step is None:
                answered = (
                    side.exchange(k, command[cmd], measured[ch], truth[ch], ramp) and answered
                )
            else:
                step(k, p[0], s[0], command[cmd], measured[ch], truth[ch], ramp)
        return answered

    def close(self) -> None:
        """End every remote session (their labs rest) and ramp every in-process side that
        is not at rest yet to rest on the line of the test's ramp (module docstring)."""
        for side in self.remotes:
            side.close()
        ramps = rest_of_ramp(min(self.last_ramp, 1.0), self.ramp_ticks)
        if ramps.size == 0 or not self.steppers:
            return
        width = sum(len(s.truth_channels) for s in self.sides)
        measured, truth = np.zeros(width), np.zeros(width)
        command = np.zeros(len(self.command_channels))
        for name, step, p, s, cmd, ch in zip(
            self.names,
            self.steppers,
            self.parameters,
            self.states,
            self.commands,
            self.channels,
            strict=True,
        ):
            if step is None:
                continue
            applied = []
            for j, ramp in enumerate(ramps, start=1):
                k = self.last_tick + j
                step(k, p[0], s[0], command[cmd], measured[ch], truth[ch], ramp)
                applied.append(truth[ch].copy())
            self.rests.append({"side": name, "truth": np.array(applied)})
        self.last_ramp = 0.0

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Each side's events, named by side."""
        out = []
        for i, (name, side) in enumerate(zip(self.names, self.sides, strict=True)):
            own = self.states[i] if i < len(self.states) else np.zeros((1, 1))
            for e in side.events(own, n_ticks):
                out.append(Event(e.time, e.kind, f"{name}: {e.message}"))
        return out

    def link(self) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """The remote sides' link counts, summed, and per tick the longest round trip and
        whether any frame was lost."""
        counts: dict[str, float] = {}
        if not self.remotes:  # no link: nothing lost
            return counts, {
                "round_trip": np.full(self.n_ticks, np.nan),
                "lost": np.zeros(self.n_ticks),
            }
        trips, lost = [], []
        for side in self.remotes:
            c, series = side.link()
            for key, value in c.items():
                counts[key] = counts.get(key, 0.0) + value
            trips.append(series["round_trip"])
            lost.append(series["lost"])
        return counts, {"round_trip": np.fmax.reduce(trips), "lost": np.max(lost, axis=0)}
