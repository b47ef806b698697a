"""Physical-substructure models: dampers and the current driver of an MR damper.

Common interface (all signals ``(B,)`` arrays in SI, parameters floats or ``(B,)``):

- memoryless devices (:class:`GavinMRDamper`, :class:`BinghamMRDamper`,
  :class:`LinearViscousDamper`): ``force(x, v, current) -> f`` with stroke ``x`` (m),
  stroke velocity ``v`` (m/s), current (A) and force (N); ``reset(batch)`` does nothing
  but check the batch size;
- devices with internal dynamics (:class:`FrequencyDependentMRDamper`): built with the
  run's ``dt``; ``reset(batch)`` then ``step(x, v, current) -> f`` once per sample;
- :class:`FirstOrderCurrentDriver`: ``reset(batch)``, ``step(current_command) -> current``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.devices import config_types as config_types  # registers the TOML types
from hybridlab.devices import mr_config_types as mr_config_types  # MR specimens
from hybridlab.devices.current_driver import POLE_EQ_6_18, FirstOrderCurrentDriver
from hybridlab.devices.mr_damper import (
    BinghamMRDamper,
    FrequencyDependentMRDamper,
    GavinMRDamper,
)
from hybridlab.devices.viscous import LinearViscousDamper


class MemorylessDevice(Protocol):
    """A device whose force depends only on the present stroke, velocity and current."""

    def reset(self, batch: int) -> None:
        """Prepare for ``batch`` parallel runs (no state to clear)."""

    def force(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Force (N) for stroke (m), stroke velocity (m/s) and current (A), all ``(B,)``."""
        ...


class DynamicDevice(Protocol):
    """A device with internal state advanced once per sample of the run's ``dt``."""

    dt: float

    def reset(self, batch: int) -> None:
        """Clear the state for ``batch`` parallel runs."""

    def step(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Force (N) at the present sample; then advance the state by ``dt``."""
        ...


__all__ = [
    "POLE_EQ_6_18",
    "BinghamMRDamper",
    "DynamicDevice",
    "FirstOrderCurrentDriver",
    "FrequencyDependentMRDamper",
    "GavinMRDamper",
    "LinearViscousDamper",
    "MemorylessDevice",
]
