"""A specimen added outside the package: a hardening (Duffing) spring, ``f = k x + k₃ x³``.

The whole addition is this file — the model class with its declaration and kernel, and
its TOML builder — named in ``HYBRIDLAB_PARTS`` (``docs/engine.md``, "Adding a part").
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from hybridlab.devices.specimen_kind import specimen
from hybridlab.registry import Context, Field, part


@njit(cache=True)
def cubic_spring_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    """``f = k x + k₃ x³`` (N), ``p = [k (N/m), k₃ (N/m³)]``."""
    return p[0] * x + p[1] * x * x * x


@specimen(
    "cubic_spring",
    (("stiffness", "N/m"), ("cubic_stiffness", "N/m^3")),
    force=cubic_spring_force,
)
class CubicSpring:
    """A hardening spring ``f = k x + k₃ x³``: ``k`` (N/m) and ``k₃`` (N/m³)."""

    def __init__(self, stiffness: float, cubic_stiffness: float) -> None:
        self.stiffness = stiffness
        self.cubic_stiffness = cubic_stiffness


@part(
    "specimen",
    "cubic_spring",
    {"stiffness": Field("stiffness"), "cubic_stiffness": Field("dimensionless")},
)
def _cubic_spring(v: dict[str, Any], ctx: Context) -> CubicSpring:
    return CubicSpring(v["stiffness"], v["cubic_stiffness"])
