"""The transfer-system family: its kernel slot, and the decorator a transfer system
declares itself with.

A transfer system (DESIGN "PhysicalSide") applies the D/A-converted command over one
sample, loads the specimen and writes its true state at the end of the sample into
``truth`` (DESIGN "Time and the clock"). Its one kernel, with parameters ``p`` and
internal state ``s`` of one batch member:

- ``step(k, p, s, specimen, sp, ss, command, truth)``: tick ``k``; ``specimen`` is the
  specimen's kind code with its parameters ``sp`` and state ``ss``, which the kernel
  loads through ``specimen_force``/``specimen_commit`` (:mod:`hybridlab.devices.specimen`).

A class declares itself with :func:`transfer` (:mod:`hybridlab.parts`): its TOML-facing
name, its parameter fields with units (read as whole rows from its
``parameters(batch)``), its state size and its ``step`` kernel; the dispatch over every
declared kind is generated in :mod:`hybridlab.plants.transfer`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.parts import Family, FieldSpec, Slot

TRANSFERS = Family(
    "transfer",
    (Slot("step", "k, p, s, specimen, sp, ss, command, truth", None),),
    __name__,
)
"""The declared transfer-system kinds."""


class TransferSystem(Protocol):
    """What a virtual lab asks of the model of a transfer system beside its declaration:
    its channels, title, limits and events, and its packed rows."""

    @property
    def command_channels(self) -> tuple[Channel, ...]:
        """The commands it takes, in slot order."""

    @property
    def truth_channels(self) -> tuple[Channel, ...]:
        """Its state at the end of each sample, in slot order."""

    @property
    def title(self) -> str:
        """What it is, in a few words."""

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Its trip limits from ``{name: value}``."""

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """What it reports after a run, from its final states ``(B, S)``."""

    def parameters(self, batch: int) -> np.ndarray:
        """The ``(B, P)`` rows of its declared fields."""


def _rows(model: Any, batch: int) -> np.ndarray:
    """A transfer system's ``(B, P)`` rows: its ``parameters(batch)``."""
    return np.asarray(model.parameters(batch))


def transfer(
    name: str,
    parameters: Sequence[FieldSpec],
    *,
    state_size: int | Callable[[Any], int],
    step: Any,
) -> Callable[[type], type]:
    """Declare a class as the transfer-system kind ``name``.

    Parameters
    ----------
    name
        The kind's name.
    parameters
        ``(field, unit)`` or ``(field, unit, size)`` of the row ``parameters(batch)``
        gives, in the kernel's order; the last field's size may be set by the model (a
        string saying what it depends on: the block of a script, of matrices).
    state_size
        Length of the internal state ``s``, or its function of the instance.
    step
        The compiled ``step`` kernel (module docstring).
    """
    return TRANSFERS.declare(name, parameters, state_size=state_size, rows=_rows, step=step)
