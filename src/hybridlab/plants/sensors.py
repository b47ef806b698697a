"""Sensors and A/D conversion of the IFDL lab, 000 §2.3–2.6.

A measured channel goes through three stages, each optional::

    volts = sensitivity · (true value + noise)
    volts = clip(volts, ±full scale)                 (the amplifier / board saturates)
    volts = LSB · round(volts / LSB),  LSB = 2·full_scale / 2^bits   (A/D quantisation)
    measured = volts / sensitivity

Defaults follow the seed's hardware: 12-bit A/D and D/A boards (Table 2.8) over ±10 V (the
DSP's range, Table 2.9); the sensitivities are those of Tables 2.2–2.5 as set out in
:data:`IFDL_SENSOR_SENSITIVITY`. The seed gives no specification of the shaker's own sensors
(an accelerometer in the mass and an LVDT, 000 §2.4.2); their ranges are chosen to cover
the Table 5.1 limits with margin (±200 kine, ±60 cm over ±10 V).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.errors import ConfigError

IFDL_SENSOR_SENSITIVITY: dict[str, float] = {
    # force transducer LUK-A-100KNSA1 + amplifier DA-16A: 100 kN rated ↔ 5 V (Tables 2.2–2.3)
    "damper_force": 5.0 / 100e3,  # V/N
    # laser displacement sensor LB-300: ±100 mm ↔ ±5 V (Table 2.4)
    "slab_displacement": 5.0 / 0.100,  # V/m
    # velocity sensor VSE-15A: 0.1 V/kine, 5 mV/gal (Table 2.5)
    "slab_velocity": 0.1 / 0.01,  # V/(m/s)
    "slab_acceleration": 5e-3 / 0.01,  # V/(m/s²)
    # shaker sensors (not specified by the seed): ±10 V over ±200 kine and ±60 cm
    "shaker_relative_velocity": 10.0 / 2.00,  # V/(m/s)
    "shaker_relative_displacement": 10.0 / 0.60,  # V/m
}
"""Sensor sensitivity of each measured IFDL channel (V per SI unit)."""


@dataclass(frozen=True)
class SensorChannel:
    """One measured channel: sensitivity, additive noise, saturation and A/D quantisation.

    Parameters
    ----------
    sensitivity
        Volts per SI unit of the measured quantity.
    noise_rms
        Standard deviation of additive Gaussian noise, in the quantity's SI unit (0: none).
    full_scale
        A/D input range ``±full_scale`` (V), 000 Table 2.9: ±10 V.
    bits
        A/D resolution (bits), 000 Table 2.8: 12; 0 disables quantisation.
    """

    sensitivity: float
    noise_rms: float = 0.0
    full_scale: float = 10.0
    bits: int = 12

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sensitivity) and self.sensitivity > 0):
            raise ConfigError("sensors.sensitivity", self.sensitivity, "a positive V/unit")
        if not self.noise_rms >= 0:
            raise ConfigError("sensors.noise", self.noise_rms, "a noise level of 0 or more")
        if not self.full_scale > 0:
            raise ConfigError("sensors.full_scale", self.full_scale, "a positive voltage")
        if self.bits < 0 or self.bits > 32:
            raise ConfigError("sensors.bits", self.bits, "a resolution of 0 to 32 bits")

    @property
    def resolution(self) -> float:
        """One A/D step in the quantity's SI unit (0 when quantisation is off)."""
        if self.bits == 0:
            return 0.0
        return 2.0 * self.full_scale / 2**self.bits / self.sensitivity

    def measure(self, value: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """What the DSP reads of ``value`` (SI in, SI out); ``rng`` is needed for noise."""
        if self.noise_rms and rng is not None:
            value = value + rng.normal(0.0, self.noise_rms, size=np.shape(value))
        volts = np.clip(value * self.sensitivity, -self.full_scale, self.full_scale)
        if self.bits:
            lsb = 2.0 * self.full_scale / 2**self.bits
            volts = lsb * np.round(volts / lsb)
        return volts / self.sensitivity

    def row(self) -> tuple[float, float, float, float]:
        """``(sensitivity, noise_rms, full_scale, bits)`` for :func:`sensor_read`."""
        return (self.sensitivity, self.noise_rms, self.full_scale, float(self.bits))


SENSOR_FIELDS = 4
"""Parameters of one channel for :func:`sensor_read`: sensitivity, noise, range, bits."""


@njit(cache=True)
def sensor_read(p: np.ndarray, value: float) -> float:
    """What the DSP reads of ``value`` (SI in, SI out), the three stages of the module
    docstring; ``p = [sensitivity (V/unit), noise_rms (unit), full_scale (V), bits]``.

    The noise is drawn from numba's generator, seeded once per batch member at reset.
    """
    if p[1] > 0.0:
        value = value + np.random.normal(0.0, p[1])  # noqa: NPY002 - numba's API
    volts = min(max(value * p[0], -p[2]), p[2])
    if p[3] > 0.0:
        lsb = 2.0 * p[2] / 2.0 ** p[3]
        volts = lsb * np.round(volts / lsb)
    return volts / p[0]


class SensorSet:
    """The measured channels of a lab, read together once per tick.

    Parameters
    ----------
    channels
        Measurement name → channel model.
    seed
        Seed of the noise generator (reproducible runs).
    """

    def __init__(self, channels: dict[str, SensorChannel], seed: int = 0) -> None:
        self.channels = dict(channels)
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """Restart the noise sequence."""
        self.rng = np.random.default_rng(self.seed)

    def read(self, truth: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``measured_<name>`` for every channel, from the true values."""
        return {
            f"measured_{name}": ch.measure(truth[name], self.rng)
            for name, ch in self.channels.items()
        }


def ifdl_sensors(
    bits: int = 12, full_scale: float = 10.0, noise: dict[str, float] | None = None, seed: int = 0
) -> SensorSet:
    """The IFDL sensors of 000 §2.3 with the A/D of Table 2.8 (noise in SI per channel)."""
    noise = noise or {}
    unknown = sorted(set(noise) - set(IFDL_SENSOR_SENSITIVITY))
    if unknown:
        raise ConfigError(
            f"sensors.noise.{unknown[0]}",
            noise[unknown[0]],
            "one of the channels " + ", ".join(IFDL_SENSOR_SENSITIVITY),
        )
    return SensorSet(
        {
            name: SensorChannel(sens, noise.get(name, 0.0), full_scale, bits)
            for name, sens in IFDL_SENSOR_SENSITIVITY.items()
        },
        seed=seed,
    )
