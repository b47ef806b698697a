"""A specimen added outside the package whose builder keeps a time step of its own.

A viscous damper whose force lags ``c ẋ`` by a first-order lag of time constant ``τ``,
sampled with zero-order hold, ``f_{k+1} = a f_k + (1 − a) c ẋ_k``, ``a = e^{−dt/τ}`` — and
a builder that discretises it at a fixed 2 ms instead of the run's ``ctx.dt``: the mistake
the clock check refuses (``docs/engine.md``, "One clock").
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from hybridlab.devices.specimen_kind import specimen
from hybridlab.registry import Context, Field, part

BUILT_AT = 2e-3
"""The time step (s) the builder wrongly discretises at."""


@njit(cache=True)
def lagged_damper_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    """The lagged force ``f_k`` (N) held in ``s[0]``."""
    return s[0]


@njit(cache=True)
def lagged_damper_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """``f ← a f + (1 − a) c ẋ``, ``p = [c (N·s/m), a (–)]``."""
    s[0] = p[1] * s[0] + (1.0 - p[1]) * p[0] * v


@specimen(
    "lagged_damper",
    (("damping", "N*s/m"), ("lag", "1")),
    state_size=1,
    values=lambda m: [m.damping, math.exp(-m.dt / m.time_constant)],
    force=lagged_damper_force,
    commit=lagged_damper_commit,
)
class LaggedDamper:
    """``c`` (N·s/m) through a lag of ``τ`` (s), discretised at ``dt`` (s)."""

    def __init__(self, damping: float, time_constant: float, dt: float) -> None:
        self.damping = damping
        self.time_constant = time_constant
        self.dt = dt


@part(
    "specimen",
    "lagged_damper",
    {"damping": Field("damping"), "time_constant": Field("time")},
)
def _lagged_damper(v: dict[str, Any], ctx: Context) -> LaggedDamper:
    return LaggedDamper(v["damping"], v["time_constant"], BUILT_AT)  # not ctx.dt
