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
from hybridlab.parts import offsets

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

    def row(self) -> tuple[float, float, float, float]:
        """``(sensitivity, noise_rms, full_scale, bits)`` for :func:`sensor_read`."""
        return (self.sensitivity, self.noise_rms, self.full_scale, float(self.bits))


SENSOR_FIELDS = (
    ("sensitivity", "V/unit"), ("noise_rms", "unit"), ("full_scale", "V"), ("bits", "1"),
)  # fmt: skip
"""The row of one channel for :func:`sensor_read` (:meth:`SensorChannel.row`); ``unit`` is
the measured quantity's SI unit."""
Q = offsets(SENSOR_FIELDS)


@njit(cache=True)
def _splitmix64(x: np.uint64) -> np.uint64:
    """SplitMix64 finaliser (Steele, Lea & Flood 2014): a 64-bit hash with full avalanche."""
    x = x + np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True)
def standard_normal(seed: int, counter: int) -> float:
    """The ``counter``-th draw of a standard normal sequence ``seed`` (counter-based).

    Two uniforms from SplitMix64 hashes of ``(seed, counter)``, then Box–Muller:
    ``z = √(−2 ln u₁) cos(2π u₂)``. The draw depends only on ``(seed, counter)``, so a run
    gives the same noise on any thread, in chunks or in a batch.
    """
    h1 = _splitmix64(_splitmix64(np.uint64(seed)) ^ np.uint64(counter))
    h2 = _splitmix64(h1)
    u1 = (float(h1 >> np.uint64(11)) + 1.0) * 2.0**-53
    u2 = float(h2 >> np.uint64(11)) * 2.0**-53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def sensor_read(p: np.ndarray, value: float, seed: int, counter: int) -> float:
    """What the DSP reads of ``value`` (SI in, SI out), the three stages of the module
    docstring; ``p`` the row :data:`SENSOR_FIELDS`.

    The noise is draw ``counter`` of the normal sequence ``seed`` (:func:`standard_normal`).
    """
    gain, full_scale, bits = p[Q.sensitivity], p[Q.full_scale], p[Q.bits]
    if p[Q.noise_rms] > 0.0:
        value = value + p[Q.noise_rms] * standard_normal(seed, counter)
    volts = min(max(value * gain, -full_scale), full_scale)
    if bits > 0.0:
        lsb = 2.0 * full_scale / 2.0**bits
        volts = lsb * np.round(volts / lsb)
    return volts / gain
