"""A compensator added outside the package: the backward-difference lead,
``F_k = (d_k + r (d_k − d_{k−1}))/gain`` with ``r = τ/Δt``.

The whole addition is this file — the kind class with its declaration and kernel, and
its TOML builder — named in ``HYBRIDLAB_PARTS`` (``docs/engine.md``, "Adding a part").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from hybridlab.control.compensator_kind import C_FORM, S_FORM, C, Compensator, compensator
from hybridlab.parts import offsets
from hybridlab.registry import Context, Field, part

FIELDS = (("advance", "1"),)
"""``r = τ/Δt``, the lead in samples."""
F = offsets(FIELDS, C_FORM)
STATE = (("previous", "m"),)
"""The last target."""
ST = offsets(STATE, S_FORM)


@njit(cache=True)
def difference_lead_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``F = (d + r (d − d_prev))/gain`` (m)."""
    y = (d + p[F.advance] * (d - s[ST.previous])) * p[C.inverse_gain]
    s[ST.previous] = d
    return y


@compensator("difference_lead", FIELDS, state_size=1, feedforward=difference_lead_feedforward)
@dataclass
class DifferenceLead(Compensator):
    """The backward-difference lead of ``delay`` ``τ`` (s)."""

    delay: float = 0.0

    def values(self) -> list[float]:
        """``r = τ/Δt``."""
        return [self.delay / self.dt]


@part(
    "compensator",
    "difference_lead",
    {
        "delay": Field("time"),
        "gain": Field("dimensionless", 1.0),
        "converters": Field("bool", False),
    },
)
def _difference_lead(v: dict[str, Any], ctx: Context) -> DifferenceLead:
    return DifferenceLead(ctx.dt, gain=v["gain"], converters=v["converters"], delay=v["delay"])
