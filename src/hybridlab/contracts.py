"""The contracts every part, method and executor share (DESIGN "Contracts").

This module imports nothing of the package. It defines

- :class:`Channel` — a named command or measurement with its SI unit and, optionally, a
  limit the executor's safety monitor checks every tick;
- :class:`Event` — something that happened during a run;
- :class:`Pack` — the flat ``float64`` parameter and state vectors a compiled part steps
  on. Every part's per-tick step is a pure function over such vectors (one row per batch
  member), compiled with numba; fields are found through a header of offsets written at
  the start of the parameter vector (a scalar's value, an array's offset);
- :class:`PhysicalSide` — what a method's commands go to and its measurements come from.

The safe stop
-------------
Every stop of a run — a limit trip, an interrupt, a lost link, an overrun abort, a failed
recording, an exception in the loop — hands the physical side the *ramp* ``r``: 1 while
the test runs, then ``1 − j/R`` at the ``j``-th tick of the stop (``R`` the ticks of the
ramp time), 0 at its end. From the first tick with ``r < 1`` the side drives each command
channel itself, ``u = rest + r (u_held − rest)`` with ``u_held`` the value it applied last
before the stop, whatever the method computes, and holds ``rest`` from then on. The method
is held meanwhile and its commands ramp the same way (:mod:`hybridlab.engine.safe_stop`),
but they no longer reach the transfer system.

Time and the clock
------------------
A run has one fixed ``dt``; tick ``k`` is time ``k*dt``. The executor owns the clock: every
part is built at the run's ``dt``, and a part holding another is refused when the run is
assembled (:mod:`hybridlab.engine.clock`). At tick ``k`` the method computes its command
from the measurement returned at tick ``k − 1``; ``exchange(k, command)`` applies it over
``[t_k, t_{k+1})`` and returns what the sensors read at ``t_{k+1}``, one sample after the
command — in a virtual run the plant is stepped over one sample; in real time the
measurement is the one sampled at the next deadline.
A value measured at tick ``k`` is therefore used at tick ``k + 1`` (000 §3.4.3), whichever
executor runs the method.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Channel:
    """A command or measurement channel of a part.

    Parameters
    ----------
    name
        Field name, e.g. ``"slab_displacement"``.
    unit
        SI unit, e.g. ``"m"``.
    rest
        Safe value of a command channel (SI): where the physical side ramps it on every
        stop and holds it (DESIGN "Real time, safely"); 0 unless the channel declares
        another.
    """

    name: str
    unit: str
    rest: float = 0.0


@dataclass(frozen=True)
class Limit:
    """A limit on the magnitude of one channel, or of its rate, checked every tick.

    Parameters
    ----------
    name
        The limit's name as the user writes it, e.g. ``"slab_stroke"``.
    channel
        The channel it bounds, e.g. ``"slab_displacement"``: a true (measured) channel of
        the physical side or one of its command channels.
    value
        ``|channel| ≤ value`` (SI); with ``rate``, ``|(x_k − x_{k−1})/dt| ≤ value``
        (SI per second).
    display_unit, display_scale
        How a trip message shows it: ``value * display_scale`` in ``display_unit``.
    rate
        Bound the channel's rate of change (backward difference over one tick) instead
        of its value.
    """

    name: str
    channel: str
    value: float
    display_unit: str
    display_scale: float
    rate: bool = False


def named_limits(
    known: Mapping[str, tuple[str, str, float]], given: Mapping[str, float | None]
) -> list[Limit]:
    """The limits a transfer system declares, for the names given a value.

    ``known`` maps each limit's name to ``(channel, display unit, display scale)``;
    ``given`` maps names to values (SI), ``None`` or absent for no limit.
    """
    return [
        Limit(name, channel, value, unit, scale)
        for name, (channel, unit, scale) in known.items()
        if (value := given.get(name)) is not None
    ]


@dataclass(frozen=True)
class Event:
    """Something that happened during a run (a limit trip, an overrun, a saturation)."""

    time: float
    """Time from the start of the run (s)."""
    kind: str
    """Short machine-readable kind, e.g. ``"limit_trip"``."""
    message: str
    """One line for the user."""


class Pack:
    """Flat per-member ``float64`` vectors of named fields, with a header.

    ``Pack(fields, batch)`` reserves one header slot per field name. :meth:`add` of a
    scalar field writes its value into its slot (a kernel reads ``p[FIELD]``); of an array
    field it appends the values and writes their offset into the slot (a kernel reads
    ``p[int(p[FIELD]) + i]``). Values are broadcast to the batch. The result of
    :meth:`array` is ``(B, P)``: row ``b`` is member ``b``'s vector. A sub-part is added
    as its own packed block (:meth:`add_block`), whose offsets are relative to its own
    start, so that its kernel steps on ``p[offset:]``.

    Parameters
    ----------
    fields
        Field names in header order; a kernel refers to field ``i`` by its position.
    batch
        Batch size ``B``.
    """

    def __init__(self, fields: tuple[str, ...], batch: int) -> None:
        self.fields = fields
        self.batch = batch
        self._columns: list[np.ndarray] = [
            np.zeros((batch, len(fields))) if fields else np.zeros((batch, 0))
        ]
        self._size = len(fields)

    def add(self, name: str, value: object, shape: tuple[int, ...] = ()) -> None:
        """Set field ``name``: a scalar, a ``shape`` array, or ``(B,) + shape`` values."""
        array = np.asarray(value, dtype=np.float64)
        if shape == ():
            self._columns[0][:, self._slot(name)] = np.broadcast_to(array, (self.batch,))
            return
        if array.shape == (self.batch, *shape):
            per_member = array
        else:
            per_member = np.broadcast_to(array, (self.batch, *shape))
        flat = np.ascontiguousarray(per_member).reshape(self.batch, -1)
        self._columns[0][:, self._slot(name)] = self._size
        self._columns.append(flat)
        self._size += flat.shape[1]

    def add_block(self, name: str, block: np.ndarray) -> None:
        """Append a packed sub-part ``(B, P_sub)`` (or ``(P_sub,)`` common to all members)."""
        self.add(name, block, shape=(np.shape(block)[-1],))

    def _slot(self, name: str) -> int:
        try:
            return self.fields.index(name)
        except ValueError:
            raise KeyError(f"{name!r} is not a field of this pack: {self.fields}") from None

    def array(self) -> np.ndarray:
        """The packed ``(B, P)`` vectors (C-contiguous)."""
        return np.ascontiguousarray(np.concatenate(self._columns, axis=1))


class PhysicalSide(Protocol):
    """What a test method's commands go to and its measurements come from.

    Commands and measurements are vectors whose slots are named by
    :attr:`command_channels` and :attr:`measurement_channels`. :attr:`truth_channels` are
    true values of a virtual lab (unmeasurable in a real one) kept for analysis; a method
    never reads them.
    """

    command_channels: tuple[Channel, ...]
    measurement_channels: tuple[Channel, ...]
    truth_channels: tuple[Channel, ...]

    def reset(self, batch: int) -> None:
        """Bring the side to rest for ``batch`` parallel runs."""
        ...

    def exchange(
        self, k: int, command: np.ndarray, ramp: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply ``command`` ``(B, n_cmd)`` at tick ``k`` — or, with ``ramp < 1``, the
        side's own ramp of its last applied command to the channels' ``rest`` values (the
        safe stop, module docstring); return the measurement and the true values one
        sample later, ``(B, n_meas)`` and ``(B, n_truth)``."""
        ...


def channel_index(channels: tuple[Channel, ...], name: str) -> int:
    """Position of channel ``name``; a ``KeyError`` listing the channels when absent."""
    for i, ch in enumerate(channels):
        if ch.name == name:
            return i
    known = ", ".join(ch.name for ch in channels)
    raise KeyError(f"no channel {name!r}; the channels are: {known}")
