"""The shake table carrying the frame: the reference test of EFT (003 "Experimental program").

003 compares EFT with a test of the same frame on the University of Illinois shake table,
whose controller turned the acceleration record into a displacement command by double
integration and did not follow it perfectly. Here the table's tracking is a second-order
servo acting on the acceleration record (for a linear servo the same as filtering the
displacement command)::

    a_t(s)/a_cmd(s) = ω_t² / (s² + 2 ζ_t ω_t s + ω_t²)

and the frame on the table moves relative to it::

    m ẍ + F_frame(x, ẋ) = −m a_t

The table is taken as heavy and stiffly controlled, so the frame does not load it back.
Within one sample the command is held and ``substeps`` RK4 steps integrate both.

Truth at the end of the sample: the frame's ``frame_displacement``, ``frame_velocity``,
``frame_acceleration`` (relative to the table), the ``table_acceleration``, the
``effective_force`` ``−m_est a_t`` — what 003's figures label "Shake table test", the
measured table acceleration times the estimated mass — and the ``base_shear``
``F_frame``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.plants.transfer_kind import transfer
from hybridlab.runge_kutta import rk4_point, rk4_sum

TABLE_TRUTH: tuple[Channel, ...] = (
    Channel("frame_displacement", "m"),
    Channel("frame_velocity", "m/s"),
    Channel("frame_acceleration", "m/s^2"),
    Channel("table_acceleration", "m/s^2"),
    Channel("effective_force", "N"),
    Channel("base_shear", "N"),
)
EFT_TABLE_FIELDS = (
    ("dt", "s"), ("substeps", "1"), ("mass", "kg"), ("mass_estimate", "kg"),
    ("omega", "rad/s"), ("damping_ratio", "1"),
)  # fmt: skip
"""The row of :func:`eft_table_step`: the sample, ``m``, ``m_est``, ``ω_t`` and ``ζ_t``."""
T = offsets(EFT_TABLE_FIELDS)


@njit(cache=True)
def _rates(p: np.ndarray, y: np.ndarray, a_cmd: float, kind: int,
           sp: np.ndarray, ss: np.ndarray) -> tuple[float, float, float, float]:  # fmt: skip
    x, v, at, adt = y[0], y[1], y[2], y[3]
    acc = -at - specimen_force(kind, sp, ss, x, v, 0.0) / p[T.mass]
    wt, zt = p[T.omega], p[T.damping_ratio]
    return v, acc, adt, wt * wt * (a_cmd - at) - 2.0 * zt * wt * adt


@njit(cache=True)
def eft_table_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the table and the frame (module docstring); ``s = [x, ẋ, a_t, ȧ_t]``."""
    n = int(p[T.substeps])
    h = p[T.dt] / n
    a_cmd = command[0]
    y = s[:4]
    for _ in range(n):
        start = (y[0], y[1], y[2], y[3])
        r1 = _rates(p, y, a_cmd, kind, sp, ss)
        for i in range(4):
            y[i] = rk4_point(start[i], r1[i], 0, h)
        r2 = _rates(p, y, a_cmd, kind, sp, ss)
        for i in range(4):
            y[i] = rk4_point(start[i], r2[i], 1, h)
        r3 = _rates(p, y, a_cmd, kind, sp, ss)
        for i in range(4):
            y[i] = rk4_point(start[i], r3[i], 2, h)
        r4 = _rates(p, y, a_cmd, kind, sp, ss)
        for i in range(4):
            y[i] = rk4_sum(start[i], r1[i], r2[i], r3[i], r4[i], h)
        specimen_commit(kind, sp, ss, y[0], y[1], 0.0, h)
    shear = specimen_force(kind, sp, ss, y[0], y[1], 0.0)
    truth[0] = y[0]
    truth[1] = y[1]
    truth[2] = -y[2] - shear / p[T.mass]
    truth[3] = y[2]
    truth[4] = -p[T.mass_estimate] * y[2]
    truth[5] = shear


@transfer("eft_table", EFT_TABLE_FIELDS, state_size=4, step=eft_table_step)
class EFTShakeTable:
    """The frame on a shake table with second-order acceleration tracking.

    Parameters
    ----------
    mass
        The frame's mass ``m`` (kg).
    dt
        Sample time (s).
    frequency
        ``ω_t/2π`` of the table's tracking (Hz).
    damping_ratio
        ``ζ_t`` of the table's tracking.
    mass_estimate
        ``m_est`` of the effective force (kg); default ``m``.
    substeps
        RK4 steps per sample.
    """

    limit_kinds: ClassVar[dict[str, str]] = {"frame_drift": "length"}
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    controller_default: dict | None = None

    def __init__(
        self,
        mass: float,
        dt: float,
        frequency: float = 80.0,
        damping_ratio: float = 0.7,
        mass_estimate: float | None = None,
        substeps: int = 4,
    ) -> None:
        for name, value in (("mass", mass), ("frequency", frequency), ("damping_ratio",
                            damping_ratio)):  # fmt: skip
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(name, value, "a positive value")
        self.mass = mass
        self.dt = dt
        self.frequency = frequency
        self.damping_ratio = damping_ratio
        self.mass_estimate = mass if mass_estimate is None else mass_estimate
        self.substeps = substeps
        self.command_channels = (Channel("table_acceleration_command", "m/s^2"),)
        self.truth_channels = TABLE_TRUTH
        self.title = f"shake table ({frequency:g} Hz, ζ = {damping_ratio:g}) with the frame"

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limit ``frame_drift`` (m) on the frame's displacement."""
        if given.get("frame_drift") is None:
            return []
        return [Limit("frame_drift", "frame_displacement", given["frame_drift"], "mm", 1e3)]

    def parameters(self, batch: int) -> np.ndarray:
        """``[dt, substeps, m, m_est, ω_t, ζ_t]`` for every member."""
        row = [
            self.dt,
            self.substeps,
            self.mass,
            self.mass_estimate,
            2 * np.pi * self.frequency,
            self.damping_ratio,
        ]
        return np.tile(np.array(row, dtype=float), (batch, 1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Nothing to report."""
        return []
