"""Safety limits checked every tick, 000 §3.6.1 and Table 5.1.

A limit trip does what a lab operator expects: the command is ramped down to a safe state
over a short time, the loop stops, the trip is recorded as an event, and every sample up
to (and during) the ramp-down is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from hybridlab.errors import ConfigError, HybridlabError


class LimitTrip(HybridlabError):
    """A physical limit was exceeded; the run stops and keeps its samples.

    Parameters
    ----------
    message
        Which limit, by how much.
    time
        When the limit was exceeded (s from the start of the run).
    """

    def __init__(self, message: str, time: float) -> None:
        super().__init__(message)
        self.time = time


@dataclass(frozen=True)
class SafetyLimits:
    """Limits on measured channels (SI); ``None`` leaves a channel unchecked.

    Parameters
    ----------
    slab_stroke
        ``|x_s|`` limit (m); Table 5.1: 10 cm.
    shaker_stroke
        ``|x_e|`` limit (m); Table 5.1: 50 cm.
    shaker_velocity
        ``|ẋ_e|`` limit (m/s); Table 5.1: 150 kine.
    motor_force
        ``|f|`` limit (N); Table 5.1: 15.68 kN. A lab with a real shaker saturates the motor
        force at this value instead of tripping; an ideal lab trips.
    ramp_time
        Time over which the command is ramped to zero after a trip (s).
    """

    slab_stroke: float | None = None
    shaker_stroke: float | None = None
    shaker_velocity: float | None = None
    motor_force: float | None = None
    ramp_time: float = 0.2

    def __post_init__(self) -> None:
        for name in ("slab_stroke", "shaker_stroke", "shaker_velocity", "motor_force"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ConfigError(f"limits.{name}", value, "a positive limit")
        if not (math.isfinite(self.ramp_time) and self.ramp_time >= 0):
            raise ConfigError("limits.ramp_time", self.ramp_time, "a time of 0 s or more")

    @classmethod
    def table_5_1(cls) -> SafetyLimits:
        """000 Table 5.1: slab 10 cm, shaker 50 cm and 150 kine, motor 15.68 kN."""
        return cls(slab_stroke=0.10, shaker_stroke=0.50, shaker_velocity=1.50, motor_force=15.68e3)

    def trip_channels(self, motor_force_trips: bool) -> dict[str, tuple[str, float]]:
        """Measured signal → (limit name, value) of every checked channel."""
        channels = {
            "slab_displacement": ("slab_stroke", self.slab_stroke),
            "shaker_relative_displacement": ("shaker_stroke", self.shaker_stroke),
            "shaker_relative_velocity": ("shaker_velocity", self.shaker_velocity),
        }
        if motor_force_trips:
            channels["shaker_force"] = ("motor_force", self.motor_force)
        return {k: (n, v) for k, (n, v) in channels.items() if v is not None}


class SafetyMonitor:
    """Checks measurements against :class:`SafetyLimits` every tick."""

    _UNITS: ClassVar[dict[str, tuple[float, str]]] = {
        "slab_stroke": (1e2, "cm"),
        "shaker_stroke": (1e2, "cm"),
        "shaker_velocity": (1e2, "kine"),
        "motor_force": (1e-3, "kN"),
    }

    def __init__(self, limits: SafetyLimits, motor_force_trips: bool) -> None:
        self.limits = limits
        self.channels = limits.trip_channels(motor_force_trips)

    def check(self, measurement: dict[str, np.ndarray]) -> str | None:
        """The trip message of the first exceeded limit, or ``None`` when all hold."""
        for signal, (name, limit) in self.channels.items():
            values = np.abs(measurement[signal])
            worst = int(np.argmax(values))
            if values[worst] > limit:
                scale, unit = self._UNITS[name]
                member = f" (batch member {worst})" if values.size > 1 else ""
                return (
                    f"{name.replace('_', ' ')} {values[worst] * scale:.3f} {unit} exceeds the "
                    f"limit {limit * scale:.3f} {unit}{member}"
                )
        return None
