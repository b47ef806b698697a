"""Virtual labs: the physical side simulated in-process.

:class:`IdealIFDLLab` is the IFDL rig behind an *ideal* transfer system: the commanded
motor force reaches the slab unchanged, optionally after a pure delay ``δt`` (000 §3.5,
§5.4). It is what the dissertation's "estimated" simulations use.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hybridlab.engine.physical_side import Signals
from hybridlab.errors import ConfigError
from hybridlab.plants.ifdl import IFDLRig

IFDL_MEASUREMENTS: dict[str, str] = {
    "slab_displacement": "m",
    "slab_velocity": "m/s",
    "slab_acceleration": "m/s^2",
    "damper_force": "N",
    "damper_current": "A",
    "shaker_force": "N",
    "shaker_relative_velocity": "m/s",
    "shaker_relative_displacement": "m",
}


class ForceDelay:
    """Pure delay of a sampled force by ``δt`` (s), linearly interpolated between samples.

    ``f_out(t_k) = f_in(t_k − δt)``; zero before the first input arrives. ``δt = 0`` passes
    the input through.
    """

    def __init__(self, delay: float, dt: float) -> None:
        if not (math.isfinite(delay) and delay >= 0):
            raise ConfigError("lab.delay", delay, "a delay of 0 s or more")
        self.samples = delay / dt
        self.whole = math.floor(self.samples)
        self.fraction = self.samples - self.whole
        self.length = self.whole + 2
        self.reset(1)

    def reset(self, batch: int) -> None:
        """Empty the delay line."""
        self.buffer = np.zeros((self.length, batch))
        self.head = 0

    def step(self, value: np.ndarray) -> np.ndarray:
        """Push the input of this sample; return the delayed output."""
        if self.samples == 0:
            return value
        self.buffer[self.head] = value
        i0 = (self.head - self.whole) % self.length
        i1 = (self.head - self.whole - 1) % self.length
        self.head = (self.head + 1) % self.length
        return (1.0 - self.fraction) * self.buffer[i0] + self.fraction * self.buffer[i1]


class IdealIFDLLab:
    """The IFDL rig driven by an ideal (optionally delayed) force transfer system.

    Commands: ``shaker_force`` (N, the motor force of Eq. (3.5)/(3.6)) and
    ``damper_current`` (A). Measurements: :data:`IFDL_MEASUREMENTS`.

    Parameters
    ----------
    rig
        The slab, shaker mass and specimen.
    delay
        Force transmission delay ``δt`` (s), 000 §3.5 Eq. (3.11).
    """

    command_channels: ClassVar[dict[str, str]] = {"shaker_force": "N", "damper_current": "A"}
    measurement_channels: ClassVar[dict[str, str]] = IFDL_MEASUREMENTS

    def __init__(self, rig: IFDLRig, delay: float = 0.0) -> None:
        self.rig = rig
        self.delay = ForceDelay(delay, rig.dt)

    def _measure(self, current: np.ndarray) -> Signals:
        r = self.rig
        return {
            "slab_displacement": r.slab_displacement,
            "slab_velocity": r.slab_velocity,
            "slab_acceleration": r.slab_acceleration,
            "damper_force": r.damper_force,
            "damper_current": current,
            "shaker_force": r.shaker_force,
            "shaker_relative_velocity": r.shaker_relative_velocity,
            "shaker_relative_displacement": r.shaker_relative_displacement,
        }

    def reset(self, batch: int) -> Signals:
        self.rig.reset(batch)
        self.delay.reset(batch)
        return self._measure(np.zeros(batch))

    def exchange(self, k: int, command: Signals) -> Signals:
        current = command["damper_current"]
        self.rig.step_force(self.delay.step(command["shaker_force"]), current)
        return self._measure(current)
