"""A batch of test members run as one: every parameter may differ per member.

The configuration builds each batch member on its own (one value of every batch list,
:mod:`hybridlab.registry`); :class:`Batch` joins them for the executor. Each compiled part
steps on one parameter row per member, so a batch is the members' rows stacked: the
structure, the slab, the shaker, the sensors, the controller gains, the specimen, the
excitation and the limits may all differ, and a batched run equals its members run one
by one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.errors import ConfigError


def _stack(rows: Sequence[np.ndarray]) -> np.ndarray:
    """Rows of possibly different lengths, zero-padded into one ``(B, P)`` array."""
    width = max(r.shape[1] for r in rows)
    out = np.zeros((sum(r.shape[0] for r in rows), width))
    i = 0
    for r in rows:
        out[i : i + r.shape[0], : r.shape[1]] = r
        i += r.shape[0]
    return out


class BatchSide:
    """The physical sides of the members, stacked (same channels, any parameters)."""

    def __init__(self, sides: Sequence[Any]) -> None:
        first = sides[0]
        for side in sides:
            if (
                side.truth_channels != first.truth_channels
                or side.command_channels != first.command_channels
                or side.sensed != first.sensed
            ):
                raise ConfigError("lab", type(side).__name__, "the same lab in every member")
        self.sides = list(sides)
        self.title = getattr(first, "title", "")
        self.command_channels: tuple[Channel, ...] = first.command_channels
        self.truth_channels: tuple[Channel, ...] = first.truth_channels
        self.measurement_channels: tuple[Channel, ...] = first.measurement_channels
        self.sensed: tuple[Channel, ...] = first.sensed

    def __getattr__(self, name: str) -> Any:
        """Attributes of the first member's side that the batch does not set (e.g. the
        kernel and the link of a remote side)."""
        if name == "sides":
            raise AttributeError(name)
        return getattr(self.sides[0], name)

    def compiled(self, batch: int) -> tuple[np.ndarray, int]:
        """Each member's parameter row, stacked; the largest state size (one side serves
        a whole batch of ``batch`` members)."""
        if len(self.sides) == 1:
            return self.sides[0].compiled(batch)
        parts = [side.compiled(1) for side in self.sides]
        return _stack([p for p, _ in parts]), max(s for _, s in parts)

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Each member's events (named by member when there are several)."""
        events = []
        for b, side in enumerate(self.sides):
            for e in side.events(state[b : b + 1], n_ticks):
                text = e.message + (f" (batch member {b})" if len(self.sides) > 1 else "")
                events.append(Event(e.time, e.kind, text))
        return events


class Batch:
    """Test members (each ``B = 1``) joined into one batched run of the same method."""

    def __init__(self, members: Sequence[Any]) -> None:
        first = members[0]
        for m in members:
            same = (
                m.kernel == first.kernel
                and m.dt == first.dt
                and m.n_steps == first.n_steps
                and m.output_channels == first.output_channels
                and [lim.channel for lim in m.limits] == [lim.channel for lim in first.limits]
            )
            if not same:
                raise ConfigError(
                    "batch", m.name, "members of one method, dt, duration and limits"
                )
        if len(members) > 1 and getattr(first, "stepped_in_python", False):
            raise ConfigError(
                "batch",
                len(members),
                "one member for a method stepped in Python (an OpenSees model: one domain "
                "per process)",
            )
        self.members = list(members)
        self.name, self.title, self.dt = first.name, first.title, first.dt
        self.n_steps, self.kernel = first.n_steps, first.kernel
        self.output_channels = first.output_channels
        self.limits: list[Limit] = first.limits
        self.member_limits = [m.limits for m in members]
        self.ramp_time = first.ramp_time
        self.command_outputs = first.command_outputs
        self.attributes = dict(first.attributes)
        self.batch = len(members)
        self.integrators = [i for m in members for i in m.integrators]
        self.side = BatchSide([m.side for m in members])
        rows = [m.excitation for m in members]
        same_x = all(r is rows[0] or np.array_equal(r, rows[0]) for r in rows)
        self.excitation = rows[0] if same_x else np.ascontiguousarray(np.vstack(rows))

    def __getattr__(self, name: str) -> Any:
        """Attributes of the first member that the batch does not set (its parts)."""
        if name == "members":
            raise AttributeError(name)
        return getattr(self.members[0], name)

    def compiled(self) -> tuple[np.ndarray, int]:
        """Each member's parameter row, stacked; the largest state size."""
        parts = [m.compiled() for m in self.members]
        return _stack([p for p, _ in parts]), max(s for _, s in parts)
