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

Every physical side applies the same rule to what it applied last: the virtual lab in its
kernel, a served lab from the ramp ``r_k`` the client sends it, a controller's link and an
OpenFresco target from the executor's ramped commands (:mod:`hybridlab.net`). The pieces
they share are here: :func:`ramp_ticks` (``R``), :func:`ramp_commands` (the blend) and
:func:`rest_of_ramp`, the ramps that remain when a side must finish a ramp on its own (a
session that ends before its ramp did: the same line on to 0, ``r − i/R``).
"""

from __future__ import annotations

import math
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
        ([ramp_ticks(ramp_time, dt)], [c.rest for c in commands], slots, np.zeros(n))
    )
    return np.tile(row, (batch, 1))


def ramp_ticks(ramp_time: float, dt: float) -> int:
    """``R = max(1, round(ramp_time / dt))``: the ticks of a ramp of ``ramp_time`` (s) at
    the sample time ``dt`` (s)."""
    return max(1, round(ramp_time / dt))


def rest_of_ramp(ramp: float, ticks: int) -> np.ndarray:
    """The ramps that remain after a tick at ``ramp``, on the same line to rest:
    ``r_i = max(0, ramp − i/R)`` for ``i = 1, 2, …`` up to the first that is 0 (exactly 0).

    ``ramp = 1`` (no stop under way) gives the whole ramp ``1 − i/R``, ``i = 1 … R``;
    ``ramp = 0`` (at rest) none. ``R`` is ``ticks``.
    """
    n = math.ceil(ramp * ticks - 1e-9)
    out = np.maximum(ramp - np.arange(1, n + 1) / ticks, 0.0)
    if n:
        out[-1] = 0.0
    return out


@njit(cache=True)
def ramp_commands(r: float, held: np.ndarray, rest: np.ndarray, command: np.ndarray) -> None:
    """``command_j = rest_j + r (held_j − rest_j)`` (module docstring), in place."""
    for j in range(command.size):
        command[j] = rest[j] + r * (held[j] - rest[j])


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
    ramp_commands(r, stop[1 + 2 * n : 1 + 3 * n], stop[1 : 1 + n], command)
    for j in range(n):
        slot = int(stop[1 + n + j])
        if slot >= 0:
            out[slot] = command[j]


class SentRamp:
    """The safe stop of a side that sends its commands across a link to a rig with no ramp
    of its own (a controller's raw frames, an OpenFresco target): from the first tick with
    ``r < 1`` it sends ``rest + r (held − rest)`` (:func:`ramp_commands`), ``held`` being
    what it sent last before the stop — what reached the rig, after any clipping.

    Parameters
    ----------
    rest
        The command channels' rest values, ``(n_cmd,)``, in the units sent.
    """

    def __init__(self, rest: np.ndarray) -> None:
        self.rest = np.array(rest, dtype=float)
        self.sent = self.rest.copy()
        """What was sent last, per channel: the side writes it as it sends."""
        self.held = self.rest.copy()
        self.stopping = False
        self._ramped = self.rest.copy()

    def command(self, command: np.ndarray, ramp: float) -> np.ndarray:
        """What to send at ramp ``ramp``: ``command`` while the test runs (``ramp = 1``),
        the ramp of the commands held at the stop's first tick after it."""
        if ramp >= 1.0:
            return command
        if not self.stopping:
            self.held[:] = self.sent
            self.stopping = True
        ramp_commands(ramp, self.held, self.rest, self._ramped)
        return self._ramped
