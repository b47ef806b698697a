"""A transfer system added outside the package: an actuator with a first-order lag.

The actuator follows its displacement command through ``τ ẋ + x = u``, discretised
exactly for the command held over the sample (ZOH)::

    x_{k+1} = a x_k + (1 − a) u_k,   a = exp(−dt/τ),   ẋ_{k+1} = (x_{k+1} − x_k)/dt

and the load cell reads the specimen's force at ``(x_{k+1}, ẋ_{k+1})``. The whole
addition is this file — the class with its declaration and kernel, and its TOML builder —
named in ``HYBRIDLAB_PARTS`` (``docs/engine.md``, "Adding a part").
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.transfer_kind import transfer
from hybridlab.registry import Context, Field, part

LAGGED_FIELDS = (("dt", "s"), ("pole", "1"))
"""The kernel's row: the sample time and ``a = exp(−dt/τ)``."""
P = offsets(LAGGED_FIELDS)


@njit(cache=True)
def lagged_actuator_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the lag (module docstring); ``s = [x]``."""
    dt, a = p[P.dt], p[P.pole]
    x = a * s[0] + (1.0 - a) * command[0]
    v = (x - s[0]) / dt
    s[0] = x
    truth[0], truth[1] = x, v
    truth[2] = specimen_force(kind, sp, ss, x, v, 0.0)
    specimen_commit(kind, sp, ss, x, v, 0.0, dt)


@transfer("lagged_actuator", LAGGED_FIELDS, state_size=1, step=lagged_actuator_step)
class LaggedActuator(IdealActuator):
    """An actuator with a first-order lag of time constant ``τ`` (s); the ideal
    actuator's channels and limits."""

    title = "actuator with a first-order lag"

    def __init__(self, dt: float, time_constant: float) -> None:
        if not time_constant > 0:
            raise ConfigError("lab.time_constant", time_constant, "a positive time")
        super().__init__(dt)
        self.time_constant = time_constant

    def parameters(self, batch: int) -> np.ndarray:
        """``[dt, exp(−dt/τ)]`` for every member."""
        return np.tile([self.dt, math.exp(-self.dt / self.time_constant)], (batch, 1))


@part("lab", "lagged_actuator", {"time_constant": Field("time")}, pure=False)
def _lagged_actuator(v: dict[str, Any], ctx: Context) -> Any:
    # imported when a lab is built: the virtual lab's module imports the transfer
    # dispatch, which this module is part of
    from hybridlab.plants.virtual_lab import VirtualLab

    return VirtualLab(LaggedActuator(ctx.dt, v["time_constant"]))
