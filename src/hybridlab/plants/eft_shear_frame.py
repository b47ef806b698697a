"""A lumped multi-story frame under EFT (one actuator per floor) or on the shake table.

The frame is a shear building: floor ``i`` (mass ``m_i``) sits on story ``i``, whose
restoring force ``S_i`` is an EFT frame element (:mod:`hybridlab.devices.frame`: columns,
damping, dampers, friction) on the story drift ``d_i = x_i − x_{i−1}`` (``x_0 = 0``, the
base). Relative to the base::

    m_i ẍ_i = F_i − S_i + S_{i+1}

with ``F_i`` the force on floor ``i``:

- ``mode = "eft"``: the piston force ``A P_i`` of actuator ``i``, each the servo-system of
  :mod:`hybridlab.plants.force_actuator` (Eq. 3–5, oil column, leakage) in force control on
  its own command voltage (the EFT of an MDOF structure: ``P_eff,i = −m_i ẍ_g``);
- ``mode = "table"``: ``−m_i a_t`` with the table acceleration ``a_t`` following its command
  through ``ω_t²/(s² + 2ζ_t ω_t s + ω_t²)`` (as :mod:`hybridlab.plants.eft_table`).

Within one sample the commands are held and ``substeps`` RK4 steps integrate everything;
the stories' hysteretic states are committed after each substep.

Truth, per floor ``i = 1…n``: ``floor_displacement_i``, ``floor_velocity_i``,
``floor_acceleration_i``, ``floor_force_i`` (the actuator's load cell, or ``−m_est,i a_t``
on the table — 003's "shake table" force), ``spool_opening_i`` (0 on the table),
``story_shear_i``; then ``table_acceleration``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.devices.frame import PARAMETER_SIZE as STORY_SIZE
from hybridlab.devices.frame import STATE_SIZE as STORY_STATE
from hybridlab.devices.frame import Frame, frame_commit, frame_force
from hybridlab.errors import ConfigError
from hybridlab.parts import layout, offsets, slot, starts, width
from hybridlab.plants.force_actuator import (
    ForceActuator,
    H,
    ServoHydraulics,
    valve_flow,
)
from hybridlab.plants.transfer_kind import transfer
from hybridlab.runge_kutta import rk4_advance, rk4_points

FLOOR_TRUTH = (
    ("floor_displacement", "m"), ("floor_velocity", "m/s"), ("floor_acceleration", "m/s^2"),
    ("floor_force", "N"), ("spool_opening", ""), ("story_shear", "N"),
)  # fmt: skip
"""The truth of one floor (module docstring); floor ``i``'s (0-based) starts at
``PER_FLOOR · i``, and ``table_acceleration`` follows the last floor's."""
T = offsets(FLOOR_TRUTH)
"""Indices of the :data:`FLOOR_TRUTH` values in a floor's truth (``T.floor_force``)."""
PER_FLOOR = width(FLOOR_TRUTH)
SHEAR_FRAME_FIELDS = (
    ("mode", "1"), ("dt", "s"), ("substeps", "1"), ("floors", "1"), ("omega", "rad/s"),
    ("damping_ratio", "1"), ("hydraulics_at", "1"), ("masses_at", "1"),
    ("mass_estimates_at", "1"), ("stories_at", "1"),
    ("blocks", "1", "hydraulics, masses, mass estimates, stories"),
)  # fmt: skip
"""The row of :func:`shear_frame_step`: the mode (1: the table, 0: the actuators), the
sample, the floors, the table's ``ω_t`` and ``ζ_t``, where each block starts, then the
blocks: the actuator's row (:data:`~hybridlab.plants.force_actuator.H`), the masses, their
estimates and the stories' rows."""
S = offsets(SHEAR_FRAME_FIELDS)
"""Indices of the :data:`SHEAR_FRAME_FIELDS` in the row (``p[S.floors]``)."""
MAX_FLOORS = 20

FRAME_MOTION = (
    ("x", "m", "floors"), ("v", "m/s", "floors"), ("pressure", "Pa", "floors"),
    ("spool", "1", "floors"), ("spool_rate", "1/s", "floors"),
    ("table_acceleration", "m/s^2"), ("table_jerk", "m/s^3"),
)  # fmt: skip
"""``y``, what RK4 integrates: the floors' displacements ``x_i`` and velocities ``ẋ_i``,
the actuators' load pressures ``P_L,i``, spool openings ``x_v,i`` and their rates (one
value per floor each), the table's acceleration ``a_t`` and its rate."""
Y = layout(FRAME_MOTION, ("floors",))
"""Where the :data:`FRAME_MOTION` values start for ``(n,)``: ``y[slot(Y.v, (n,)) + i]``."""
_MOTION = f"{Y.end[1]} * floors + {Y.end[0]}"
SHEAR_FRAME_STATE = (
    ("y", "SI", _MOTION), ("stories", "SI", f"{STORY_STATE} * floors"),
    ("k1", "SI", _MOTION), ("k2", "SI", _MOTION), ("k3", "SI", _MOTION), ("k4", "SI", _MOTION),
    ("point", "SI", _MOTION),
)  # fmt: skip
"""The state of :func:`shear_frame_step`: ``y`` (:data:`FRAME_MOTION`), the stories'
states (:data:`~hybridlab.devices.frame.STATE_SIZE` each), the RK4 slopes and the point
at which a stage evaluates them."""
Q = layout(SHEAR_FRAME_STATE, ("floors",))
"""Where the :data:`SHEAR_FRAME_STATE` blocks start for ``(n,)``."""


def floor_channels(n: int) -> tuple[Channel, ...]:
    """The truth channels of an ``n``-floor frame (module docstring)."""
    out = []
    for i in range(1, n + 1):
        out += [Channel(f"{name}_{i}", unit) for name, unit in FLOOR_TRUTH]
    return (*out, Channel("table_acceleration", "m/s^2"))


@njit(cache=True)
def _story_force(p: np.ndarray, s: np.ndarray, y: np.ndarray, i: int, n: int) -> float:
    """``S_i`` at the drift of story ``i`` (0-based) with its committed state."""
    floors = (n,)
    x, v = slot(Y.x, floors), slot(Y.v, floors)
    x0 = y[x + i - 1] if i > 0 else 0.0
    v0 = y[v + i - 1] if i > 0 else 0.0
    ps = p[int(p[S.stories_at]) + i * STORY_SIZE :]
    ss = s[slot(Q.stories, floors) + i * STORY_STATE :]
    return frame_force(ps, ss, y[x + i] - x0, y[v + i] - v0)


@njit(cache=True)
def _rates(p: np.ndarray, s: np.ndarray, y: np.ndarray, dy: np.ndarray, cmd: np.ndarray) -> None:
    """``dy/dt`` of ``y`` (:data:`FRAME_MOTION`)."""
    n = int(p[S.floors])
    floors = (n,)
    x, v, pressure = slot(Y.x, floors), slot(Y.v, floors), slot(Y.pressure, floors)
    spool, spool_rate = slot(Y.spool, floors), slot(Y.spool_rate, floors)
    table, table_rate = slot(Y.table_acceleration, floors), slot(Y.table_jerk, floors)
    ph = p[int(p[S.hydraulics_at]) :]
    on_table = p[S.mode] > 0.0
    at = y[table]
    below = _story_force(p, s, y, 0, n)
    for i in range(n):
        above = _story_force(p, s, y, i + 1, n) if i + 1 < n else 0.0
        m = p[int(p[S.masses_at]) + i]
        if on_table:
            force = -m * at
            dy[pressure + i] = 0.0
            dy[spool + i] = 0.0
            dy[spool_rate + i] = 0.0
        else:
            a, pl, xv = ph[H.area], y[pressure + i], y[spool + i]
            q = valve_flow(ph, min(max(xv, -1.0), 1.0), pl)
            dy[pressure + i] = (
                4.0
                * ph[H.bulk_modulus]
                / ph[H.oil_volume]
                * (q - a * y[v + i] - ph[H.leakage] * pl)
            )
            volts = ph[H.p_gain] * (cmd[i] - ph[H.load_cell_gain] * a * pl)
            wv, zv = ph[H.valve_omega], ph[H.valve_damping]
            dy[spool + i] = y[spool_rate + i]
            dy[spool_rate + i] = (
                wv * wv * (ph[H.valve_gain] * volts - xv) - 2.0 * zv * wv * y[spool_rate + i]
            )
            force = a * pl
        dy[x + i] = y[v + i]
        dy[v + i] = (force - below + above) / m
        below = above
    if on_table:
        wt, zt = p[S.omega], p[S.damping_ratio]
        dy[table] = y[table_rate]
        dy[table_rate] = wt * wt * (cmd[0] - at) - 2.0 * zt * wt * y[table_rate]
    else:
        dy[table] = 0.0
        dy[table_rate] = 0.0


@njit(cache=True)
def shear_frame_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the frame and its actuators or table (module docstring)."""
    n = int(p[S.floors])
    floors = (n,)
    stories = slot(Q.stories, floors)
    y = s[slot(Q.y, floors) : stories]
    k1 = s[slot(Q.k1, floors) : slot(Q.k2, floors)]
    k2 = s[slot(Q.k2, floors) : slot(Q.k3, floors)]
    k3 = s[slot(Q.k3, floors) : slot(Q.k4, floors)]
    k4 = s[slot(Q.k4, floors) : slot(Q.point, floors)]
    tmp = s[slot(Q.point, floors) : slot(Q.end, floors)]
    x, v, pressure = slot(Y.x, floors), slot(Y.v, floors), slot(Y.pressure, floors)
    spool, spool_rate = slot(Y.spool, floors), slot(Y.spool_rate, floors)
    h = p[S.dt] / int(p[S.substeps])
    for _ in range(int(p[S.substeps])):
        _rates(p, s, y, k1, command)
        rk4_points(y, k1, 0, h, tmp)
        _rates(p, s, tmp, k2, command)
        rk4_points(y, k2, 1, h, tmp)
        _rates(p, s, tmp, k3, command)
        rk4_points(y, k3, 2, h, tmp)
        _rates(p, s, tmp, k4, command)
        rk4_advance(y, k1, k2, k3, k4, h)
        for i in range(n):  # the spools stop at ±100 %
            if y[spool + i] > 1.0 or y[spool + i] < -1.0:
                y[spool + i] = min(max(y[spool + i], -1.0), 1.0)
                y[spool_rate + i] = 0.0
        for i in range(n):
            x0 = y[x + i - 1] if i > 0 else 0.0
            row = p[int(p[S.stories_at]) + i * STORY_SIZE :]
            frame_commit(row, s[stories + i * STORY_STATE :], y[x + i] - x0)
    _rates(p, s, y, k1, command)
    a = p[int(p[S.hydraulics_at]) + H.area]
    table = y[slot(Y.table_acceleration, floors)]
    for i in range(n):
        floor = truth[PER_FLOOR * i : PER_FLOOR * (i + 1)]
        floor[T.floor_displacement] = y[x + i]
        floor[T.floor_velocity] = y[v + i]
        floor[T.floor_acceleration] = k1[v + i]
        if p[S.mode] > 0.0:
            floor[T.floor_force] = -p[int(p[S.mass_estimates_at]) + i] * table
            floor[T.spool_opening] = 0.0
        else:
            floor[T.floor_force] = a * y[pressure + i]
            floor[T.spool_opening] = y[spool + i]
        floor[T.story_shear] = _story_force(p, s, y, i, n)
    truth[PER_FLOOR * n] = table


def _state_size(lab: ShearFrameLab) -> int:
    """The length of :data:`SHEAR_FRAME_STATE` for the lab's floors."""
    return starts(SHEAR_FRAME_STATE, floors=lab.n).end


@transfer(
    "shear_frame",
    SHEAR_FRAME_FIELDS,
    state_size=_state_size,
    step=shear_frame_step,
)
class ShearFrameLab:
    """The frame of the module docstring with its actuators or its table.

    Parameters
    ----------
    masses
        Floor masses ``m_i`` (kg), bottom up.
    stories
        One :class:`~hybridlab.devices.frame.Frame` per story, bottom up.
    dt
        Sample time (s).
    hydraulics
        The servo-system of every actuator (``mode = "eft"``).
    table
        ``(frequency (Hz), damping ratio)`` of the table's tracking (``mode = "table"``).
    mass_estimates
        ``m_est,i`` of the table's effective force (kg); default ``m_i``.
    substeps
        RK4 steps per sample.
    """

    limit_kinds: ClassVar[dict[str, str]] = {"floor_drift": "length"}
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    controller_default: dict | None = None

    def __init__(
        self,
        masses: Sequence[float],
        stories: Sequence[Frame],
        dt: float,
        hydraulics: ServoHydraulics | None = None,
        table: tuple[float, float] | None = None,
        mass_estimates: Sequence[float] | None = None,
        substeps: int = 8,
    ) -> None:
        n = len(masses)
        if not 1 <= n <= MAX_FLOORS or len(stories) != n:
            raise ConfigError("masses", list(masses), f"1 to {MAX_FLOORS} floors, one story each")
        if not all(m > 0 for m in masses):
            raise ConfigError("masses", list(masses), "positive floor masses")
        if (hydraulics is None) == (table is None):
            raise ConfigError("lab", "(both or neither)", "actuators (EFT) or a shake table")
        self.masses = np.asarray(masses, dtype=float)
        self.stories = list(stories)
        self.dt = dt
        self.hydraulics = hydraulics
        self.table = table
        self.mass_estimates = (
            self.masses if mass_estimates is None else np.asarray(mass_estimates, dtype=float)
        )
        self.substeps = substeps
        self.n = n
        self.command_channels: tuple[Channel, ...]
        if hydraulics is None:
            self.command_channels = (Channel("table_acceleration_command", "m/s^2"),)
            self.title = f"shake table with a {n}-story frame"
        else:
            self.command_channels = tuple(
                Channel(f"force_command_voltage_{i + 1}", "V") for i in range(n)
            )
            self.title = f"{n} servo-hydraulic actuators in force control on a {n}-story frame"
        self.truth_channels = floor_channels(n)

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limit ``floor_drift`` (m) on every floor's displacement."""
        if given.get("floor_drift") is None:
            return []
        value = given["floor_drift"]
        return [
            Limit("floor_drift", f"floor_displacement_{i + 1}", value, "mm", 1e3)
            for i in range(self.n)
        ]

    def parameters(self, batch: int) -> np.ndarray:
        """The packed row of :func:`shear_frame_step`, per member."""
        n = self.n
        hyd = ForceActuator(self.hydraulics or ServoHydraulics(), self.dt, 1.0).parameters(1)[0]
        ft, zt = self.table or (1.0, 1.0)
        head = np.zeros(S.blocks)
        head[S.mode] = 0.0 if self.hydraulics is not None else 1.0
        head[S.dt], head[S.substeps], head[S.floors] = self.dt, self.substeps, n
        head[S.omega], head[S.damping_ratio] = 2 * np.pi * ft, zt
        head[S.hydraulics_at] = len(head)
        head[S.masses_at] = head[S.hydraulics_at] + hyd.size
        head[S.mass_estimates_at] = head[S.masses_at] + n
        head[S.stories_at] = head[S.mass_estimates_at] + n
        stories = np.concatenate([s.parameters() for s in self.stories])
        row = np.concatenate([head, hyd, self.masses, self.mass_estimates, stories])
        return np.tile(row, (batch, 1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Nothing to report."""
        return []
