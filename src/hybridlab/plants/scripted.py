"""A scripted physical side: it returns pre-set measurements, whatever it is commanded.

For tests of a method's timing: row ``k`` of the script is what the side returns from
``exchange(k, ·)``, so a method that uses it at tick ``k + 1`` shows exactly one sample of
lag (DESIGN "Time and the clock").
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.parts import offsets
from hybridlab.plants.transfer_kind import transfer

SCRIPTED_FIELDS = (("rows", "1"), ("channels", "1"), ("script", "1", "rows × channels"))
"""The row of :func:`scripted_step`: the script's shape, then its ``rows × channels``
values (SI) row by row."""
P = offsets(SCRIPTED_FIELDS)


@njit(cache=True)
def scripted_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """Row ``k`` of the script (the last row once it runs out); the command is ignored."""
    rows, n = int(p[P.rows]), int(p[P.channels])
    r = min(k, rows - 1)
    for i in range(n):
        truth[i] = p[P.script + r * n + i]


@transfer("scripted", SCRIPTED_FIELDS, state_size=0, step=scripted_step)
class ScriptedSide:
    """Transfer system whose measurements are a table ``(N, n)``, one row per tick.

    Parameters
    ----------
    channels
        The measured channels (one column each).
    script
        ``(N, n)`` values (SI); common to every member.
    commands
        The command channels it accepts (and ignores).
    """

    limit_kinds: ClassVar[dict[str, str]] = {}
    controller_default: dict | None = None
    """The ``[controller]`` a drive needs when none is given (``None``: it takes none)."""
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    title = "scripted physical side"

    def __init__(
        self, channels: tuple[Channel, ...], script: np.ndarray, commands: tuple[Channel, ...]
    ) -> None:
        table = np.asarray(script, dtype=float)
        if table.ndim != 2 or table.shape[1] != len(channels):
            raise ValueError(f"script of shape {table.shape}: expected (N, {len(channels)})")
        self.script = table
        self.truth_channels = channels
        self.command_channels = commands

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """A script has no limits."""
        return []

    def parameters(self, batch: int) -> np.ndarray:
        """``[N, n, table…]`` for every member."""
        row = np.concatenate((self.script.shape, self.script.ravel()))
        return np.broadcast_to(row, (batch, row.size)).copy()

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """A script reports nothing."""
        return []
