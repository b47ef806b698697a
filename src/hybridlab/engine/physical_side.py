"""The contract between a test method and the physical side of a test.

A test method talks to its physical substructure only through a :class:`PhysicalSide`:
``reset(batch)``, then once per tick ``exchange(k, command) -> measurement``. Commands and
measurements are dictionaries of named ``(B,)`` arrays in SI units. A virtual lab (plant +
specimen + sensors in-process), a remote lab over the network and a hardware backend all
implement it; a method does not know which one it talks to (DESIGN "PhysicalSide").

Timing: ``exchange(k, command)`` applies the command for tick ``k`` and returns what the
sensors read once the transfer system has acted on it for one sample. The method uses
that measurement at tick ``k + 1`` at the earliest, which is the one-step force lag of
000 §3.4.3.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

Signals = dict[str, np.ndarray]


class PhysicalSide(Protocol):
    """What a test method needs from the physical substructure."""

    command_channels: dict[str, str]
    """Command name → SI unit, for every command the side acts on."""
    measurement_channels: dict[str, str]
    """Measurement name → SI unit, for every value it returns."""

    def reset(self, batch: int) -> Signals:
        """Bring the side to rest for ``batch`` parallel runs; return the first measurement."""
        ...

    def exchange(self, k: int, command: Signals) -> Signals:
        """Apply ``command`` at tick ``k``; return the measurement one sample later."""
        ...
