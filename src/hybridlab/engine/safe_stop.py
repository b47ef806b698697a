"""The safe stop of a method: one rule for every method, applied by the executor.

Every stop of a run (a limit trip, an interrupt, a lost link to a controller, an overrun
abort, a failed recording, an exception in the loop) starts at a tick ``k_s``, the last
tick the method is stepped. From tick ``k_s + 1`` the ramp is

    r_k = max(0, 1 − (k − k_s) / R),        R = max(1, round(ramp_time / dt))

(dimensionless, ``1 − 1/R`` at the first tick of the stop, 0 at tick ``k_s + R``, where
the run ends). For every method, whatever it is:

- **the model is held.** The method is no longer stepped: its numerical substructure,
  compensators, filters and every output it records keep their values of tick ``k_s``;
  no measurement enters it any more;
- **every command ramps from its last value to rest**, linearly,

      u_j(k) = rest_j + r_k (u_j(k_s) − rest_j)            (SI unit of channel j)

  with ``u_j(k_s)`` the method's command of tick ``k_s`` and ``rest_j`` the channel's rest
  value (:class:`hybridlab.contracts.Channel`). The outputs that record a command (the
  method's ``command_outputs``) follow it.

This is the ramp the physical side applies on its own from the first tick with ``r < 1``
(:mod:`hybridlab.contracts`, "The safe stop"), so the method's record of its commands is
what reached the transfer system (before the D/A converter). The rule is written here
once: no method kernel sees the ramp (DESIGN "Real time, safely").

The executor keeps one *stop vector* per batch member,
``[R, rest (n_cmd), output slot of each command (n_cmd, −1: none), held (n_cmd)]``; the
held commands are latched at the first tick of the stop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, channel_index
from hybridlab.errors import ConfigError


def stop_vectors(
    batch: int,
    ramp_time: float,
    dt: float,
    commands: Sequence[Channel],
    outputs: Sequence[Channel],
    command_outputs: Sequence[str | None],
) -> np.ndarray:
    """The stop vector of each of ``batch`` members (module docstring), ``(B, 1 + 3 n_cmd)``.

    Parameters
    ----------
    batch
        Members of the run.
    ramp_time, dt
        Ramp-down time and sample time (s); ``R = max(1, round(ramp_time / dt))`` ticks.
    commands
        The physical side's command channels, with their rest values.
    outputs
        The method's output channels.
    command_outputs
        For each command channel in turn, the name of the output that records it, or
        ``None``; a shorter sequence leaves the remaining commands unrecorded.
    """
    n = len(commands)
    if len(command_outputs) > n:
        raise ConfigError(
            "command_outputs", list(command_outputs), f"at most {n} names, one per command"
        )
    slots = np.full(n, -1.0)
    for j, name in enumerate(command_outputs):
        if name is not None:
            slots[j] = channel_index(tuple(outputs), name)
    row = np.concatenate(
        ([max(1, round(ramp_time / dt))], [c.rest for c in commands], slots, np.zeros(n))
    )
    return np.tile(row, (batch, 1))


@njit(cache=True)
def stop_ramp(k: int, stop_tick: float, stop: np.ndarray) -> float:
    """``r_k`` of the module docstring: 1 while no stop runs (``stop_tick < 0``)."""
    if stop_tick < 0.0:
        return 1.0
    return max(0.0, 1.0 - (k - stop_tick) / stop[0])


@njit(cache=True)
def hold_method(
    k: int, stop_tick: float, r: float, stop: np.ndarray, command: np.ndarray, out: np.ndarray
) -> None:
    """Tick ``k`` of a stop (``r < 1``): the commands ``rest + r (held − rest)`` and their
    recorded outputs; everything else of the method held (module docstring)."""
    n = command.size
    if k - stop_tick == 1.0:  # the first tick of the stop: latch the last commands
        stop[1 + 2 * n : 1 + 3 * n] = command
    for j in range(n):
        rest = stop[1 + j]
        command[j] = rest + r * (stop[1 + 2 * n + j] - rest)
        slot = int(stop[1 + n + j])
        if slot >= 0:
            out[slot] = command[j]
