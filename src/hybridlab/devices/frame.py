"""The one-story test frame of 003 as a specimen: columns, damping, dampers, friction.

003 "Test Structure": a rigid diaphragm on four W10x15 columns, a chevron brace carrying
two Taylor fluid dampers (or two automobile shock absorbers), with the properties of
Table 1 fitted to free-vibration tests with viscous damping and Coulomb friction. The
frame's restoring force on its mass is the sum (all in N, at the mass's displacement
``x`` relative to its base and velocity ``v``)::

    F = F_col(x) + c v + F_taylor(v) + F_shock(v) + F_c tanh(v / v_r)

- columns ``F_col``: linear ``k x``, Bouc–Wen or bilinear with the yield displacement
  ``x_y`` (003 "Tests with other damping ratios": 19 mm) — :mod:`hybridlab.devices.hysteretic`;
- ``c v``: the viscous damping of Table 1 (the dampers' equivalent included or not);
- Taylor dampers ``n_t C |v|^α sgn v`` and shock absorbers ``n₊`` mounted forward and
  ``n₋`` reversed — :mod:`hybridlab.devices.fluid_dampers`;
- Coulomb friction ``F_c`` — :mod:`hybridlab.devices.friction`.

The mass belongs to the transfer system that carries the frame (the EFT actuator or the
shake table), as in the lab.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.devices.fluid_dampers import shock_absorber_force, taylor_damper_force
from hybridlab.devices.friction import REGULARISATION_VELOCITY, coulomb_force
from hybridlab.devices.hysteretic import (
    BILINEAR_STATE,
    BOUC_WEN_STATE,
    bilinear_commit,
    bilinear_force,
    bouc_wen_commit,
    bouc_wen_force,
)
from hybridlab.devices.specimen_kind import specimen
from hybridlab.parts import offsets, width

COLUMNS = {"linear": 0, "bouc_wen": 1, "bilinear": 2}
"""Column models and their kernel codes."""
FRAME_FIELDS = (
    ("columns", "1"), ("stiffness", "N/m"), ("post_yield_ratio", "1"),
    ("yield_displacement", "m"), ("bouc_wen_a", "1"), ("bouc_wen_beta", "1"),
    ("bouc_wen_gamma", "1"), ("bouc_wen_n", "1"), ("damping", "N·s/m"),
    ("taylor_c", "N·(s/m)^α"), ("taylor_alpha", "1"), ("taylor_count", "1"),
    ("shock_c_positive", "N·(s/m)^α"), ("shock_c_negative", "N·(s/m)^α"),
    ("shock_alpha", "1"), ("shock_forward", "1"), ("shock_reversed", "1"),
    ("friction", "N"), ("regularisation_velocity", "m/s"),
)  # fmt: skip
"""The row of :func:`frame_force`: the columns' code (:data:`COLUMNS`) and the hysteretic
row of :mod:`hybridlab.devices.hysteretic` from ``stiffness`` on, the viscous damping, the
Taylor dampers, the shock absorbers and the friction (class :class:`Frame`)."""
F = offsets(FRAME_FIELDS)
"""Indices of the :data:`FRAME_FIELDS` in a row (``p[F.damping]``)."""
PARAMETER_SIZE = width(FRAME_FIELDS)
STATE_SIZE = max(width(BOUC_WEN_STATE), width(BILINEAR_STATE))
"""The columns' hysteretic state (:mod:`hybridlab.devices.hysteretic`)."""


@njit(cache=True)
def _columns(p: np.ndarray, s: np.ndarray, x: float) -> float:
    kind = int(p[F.columns])
    if kind == 0:
        return p[F.stiffness] * x
    if kind == 1:
        return bouc_wen_force(p[F.stiffness :], s, x)
    return bilinear_force(p[F.stiffness :], s, x)


@njit(cache=True)
def frame_force(p: np.ndarray, s: np.ndarray, x: float, v: float) -> float:
    """The frame's restoring force (N) at ``x`` (m), ``v`` (m/s); module docstring."""
    f = _columns(p, s, x) + p[F.damping] * v
    if p[F.taylor_count] != 0.0:
        f += p[F.taylor_count] * taylor_damper_force(p[F.taylor_c], p[F.taylor_alpha], v)
    if p[F.shock_forward] != 0.0 or p[F.shock_reversed] != 0.0:
        f += p[F.shock_forward] * shock_absorber_force(
            p[F.shock_c_positive], p[F.shock_c_negative], p[F.shock_alpha], v
        )
        f -= p[F.shock_reversed] * shock_absorber_force(
            p[F.shock_c_positive], p[F.shock_c_negative], p[F.shock_alpha], -v
        )
    return f + coulomb_force(p[F.friction], p[F.regularisation_velocity], v)


@njit(cache=True)
def frame_commit(p: np.ndarray, s: np.ndarray, x: float) -> None:
    """Advance the columns' hysteretic state to ``x`` (linear columns: nothing)."""
    kind = int(p[F.columns])
    if kind == 1:
        bouc_wen_commit(p[F.stiffness :], s, x)
    elif kind == 2:
        bilinear_commit(p[F.stiffness :], s, x)


@njit(cache=True)
def frame_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`frame_force` as a specimen."""
    return frame_force(p, s, x, v)


@njit(cache=True)
def frame_specimen_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """:func:`frame_commit` as a specimen."""
    frame_commit(p, s, x)


@specimen(
    "frame",
    FRAME_FIELDS,
    state_size=STATE_SIZE,
    values=lambda model: model.parameters(),
    force=frame_specimen_force,
    commit=frame_specimen_commit,
)
@dataclass(frozen=True)
class Frame:
    """The EFT / shake-table frame's restoring force (module docstring); SI throughout.

    Parameters
    ----------
    stiffness
        Column stiffness ``k`` (N/m), initial stiffness for yielding columns.
    damping
        Viscous damping ``c`` (N·s/m).
    columns
        ``"linear"``, ``"bouc_wen"`` or ``"bilinear"``.
    yield_displacement
        ``x_y`` of yielding columns (m).
    post_yield_ratio
        Post-yield stiffness ratio ``a``.
    bouc_wen
        ``(A, β, γ, n)`` of Bouc–Wen columns.
    taylor_c, taylor_alpha, taylor_count
        Each Taylor damper's ``C`` (N·(s/m)^α), ``α`` and how many act in parallel.
    shock_c_positive, shock_c_negative, shock_alpha
        Each shock absorber's ``C₊``, ``C₋`` (N·(s/m)^α) and ``α``.
    shock_forward, shock_reversed
        Shock absorbers mounted forward and reversed (003 Fig. 2: one of each).
    friction
        Coulomb friction force ``F_c`` (N).
    regularisation_velocity
        ``v_r`` of the friction (m/s).
    """

    stiffness: float
    damping: float = 0.0
    columns: str = "linear"
    yield_displacement: float = 0.019
    post_yield_ratio: float = 0.02
    bouc_wen: tuple[float, float, float, float] = (1.0, 0.5, 0.5, 2.0)
    taylor_c: float = 0.0
    taylor_alpha: float = 1.0
    taylor_count: float = 0.0
    shock_c_positive: float = 0.0
    shock_c_negative: float = 0.0
    shock_alpha: float = 1.0
    shock_forward: float = 0.0
    shock_reversed: float = 0.0
    friction: float = 0.0
    regularisation_velocity: float = REGULARISATION_VELOCITY

    def parameters(self) -> np.ndarray:
        """The packed parameter vector of :func:`frame_force`."""
        return np.array(
            [
                COLUMNS[self.columns],
                self.stiffness,
                self.post_yield_ratio,
                self.yield_displacement,
                *self.bouc_wen,
                self.damping,
                self.taylor_c,
                self.taylor_alpha,
                self.taylor_count,
                self.shock_c_positive,
                self.shock_c_negative,
                self.shock_alpha,
                self.shock_forward,
                self.shock_reversed,
                self.friction,
                self.regularisation_velocity,
            ],
            dtype=float,
        )

    def linear_damping(self) -> float:
        """The viscous coefficient of the linearised frame (N·s/m): ``c`` plus the dampers
        whose exponent is 1 (others are left to an equivalent damping of the user's)."""
        c = self.damping
        if self.taylor_alpha == 1.0:
            c += self.taylor_count * self.taylor_c
        if self.shock_alpha == 1.0:
            c += (
                0.5
                * (self.shock_forward + self.shock_reversed)
                * (self.shock_c_positive + self.shock_c_negative)
            )
        return c
