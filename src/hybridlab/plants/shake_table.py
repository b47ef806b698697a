"""The shake table that loads an MR damper in the RTHS of 001 §2.3 (a transfer system).

The damper is fixed between the table and a reaction frame, so its stroke is the table
displacement. The table follows its displacement command through a pure delay and a
second-order servo (001 §4.3: a response delay of about 0.03 s at 500 Hz)::

    x_t(s)/u(s) = e^{−sτ} ω_t² / (s² + 2 ζ_t ω_t s + ω_t²)

discretised exactly for a command held over the sample (ZOH), the delay rounded to whole
samples. ``ideal = True`` is the numerical counterpart (``[lab] type = "numerical"``): the
damper is loaded with exactly the commanded stroke and stroke velocity, so it acts as a
part of the structure model. The coil current command is held over the sample and goes
to the specimen (which may add its driver's lag).

Commands: ``table_displacement_command`` (m), ``table_velocity_command`` (m/s, used only
by the ideal table), ``damper_current_command`` (A). Truth at the end of the sample:
``table_displacement``, ``table_velocity``, ``damper_force`` (N, the load cell),
``damper_current`` (the command held, A).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit
from scipy.linalg import expm

from hybridlab.contracts import Channel, Event, Limit, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.plants.transfer_kind import transfer

SHAKE_TABLE_COMMANDS = (
    Channel("table_displacement_command", "m"),
    Channel("table_velocity_command", "m/s"),
    Channel("damper_current_command", "A"),
)
SHAKE_TABLE_TRUTH = (
    Channel("table_displacement", "m"),
    Channel("table_velocity", "m/s"),
    Channel("damper_force", "N"),
    Channel("damper_current", "A"),
)

SHAKE_TABLE_FIELDS = (
    ("ideal", "1"),
    ("a11", "1"), ("a12", "s"), ("a21", "1/s"), ("a22", "1"),
    ("b1", "1"), ("b2", "1/s"),
    ("delay_samples", "1"),
    ("dt", "s"),
)  # fmt: skip
"""The row of :func:`shake_table_step`: ideal (1) or not (0), the ZOH map
``[x, ẋ]⁺ = A_d [x, ẋ] + B_d u`` row by row, the delay in whole samples and the sample time."""
P = offsets(SHAKE_TABLE_FIELDS)


@njit(cache=True)
def shake_table_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the table and the damper it strokes (module docstring)."""
    current = command[2]
    if p[P.ideal] > 0.0:
        x, v = command[0], command[1]
    else:
        nd = int(p[P.delay_samples])
        u = command[0]
        if nd > 0:
            slot = 2 + k % nd
            u = s[slot]
            s[slot] = command[0]
        x = p[P.a11] * s[0] + p[P.a12] * s[1] + p[P.b1] * u
        v = p[P.a21] * s[0] + p[P.a22] * s[1] + p[P.b2] * u
    s[0], s[1] = x, v
    truth[0], truth[1] = x, v
    truth[2] = specimen_force(kind, sp, ss, x, v, current)
    truth[3] = current
    specimen_commit(kind, sp, ss, x, v, current, p[P.dt])


def _state_size(table: ShakeTable) -> int:
    """``[x, ẋ]`` and the delay line (at least one slot)."""
    return 2 + max(table.delay_samples, 1)


@transfer("shake_table", SHAKE_TABLE_FIELDS, state_size=_state_size, step=shake_table_step)
class ShakeTable:
    """Second-order shake table with a pure delay (module docstring).

    Parameters
    ----------
    dt
        Sample time (s).
    frequency
        Servo natural frequency ``ω_t/2π`` (Hz), > 0.
    damping_ratio
        ``ζ_t`` (–), > 0.
    delay
        Pure delay ``τ`` (s), >= 0; rounded to whole samples.
    ideal
        The damper follows the commanded stroke and velocity exactly (no table dynamics).
    """

    limit_kinds: ClassVar[dict[str, str]] = {"table_stroke": "length", "damper_force": "force"}
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    controller_default: dict | None = None

    def __init__(
        self,
        dt: float,
        frequency: float = 20.0,
        damping_ratio: float = 0.7,
        delay: float = 0.0,
        ideal: bool = False,
    ) -> None:
        if not frequency > 0:
            raise ConfigError("frequency", frequency, "a positive servo frequency")
        if not damping_ratio > 0:
            raise ConfigError("damping_ratio", damping_ratio, "a positive damping ratio")
        if not delay >= 0:
            raise ConfigError("delay", delay, "a delay of 0 s or more")
        self.dt, self.frequency, self.damping_ratio = dt, frequency, damping_ratio
        self.delay_samples = round(delay / dt)
        self.ideal = ideal
        self.command_channels = SHAKE_TABLE_COMMANDS
        self.truth_channels = SHAKE_TABLE_TRUTH
        w = 2 * np.pi * frequency
        a = np.array([[0.0, 1.0], [-(w**2), -2 * damping_ratio * w]])
        aug = np.zeros((3, 3))
        aug[:2, :2], aug[1, 2] = a * dt, w**2 * dt
        self._map = expm(aug)[:2]  # [A_d | B_d]

    @property
    def title(self) -> str:
        """What the table is, in a few words."""
        if self.ideal:
            return "numerical (damper in the structure model)"
        return (
            f"shake table {self.frequency:g} Hz, ζ {self.damping_ratio:g}, "
            f"delay {self.delay_samples * self.dt * 1e3:g} ms"
        )

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits: ``table_stroke`` (m) and ``damper_force`` (N)."""
        known = {
            "table_stroke": ("table_displacement", "mm", 1e3),
            "damper_force": ("damper_force", "kN", 1e-3),
        }
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """``[ideal, A_d (4), B_d (2), delay samples, dt]`` for every member."""
        row = [float(self.ideal), *self._map[:, :2].ravel(), *self._map[:, 2]]
        row += [float(self.delay_samples), self.dt]
        return np.tile(np.array(row), (batch, 1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """The table model reports nothing."""
        return []
