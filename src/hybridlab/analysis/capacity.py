"""The transfer system's capacity: the demand a test will make of it, and what a run used.

Two questions a lab engineer asks of a test of a full-scale specimen:

- *before the run* — will the input level fit within the limits of the rig?
  :func:`capacity_check` estimates the peak demand on each limit from the capacity model
  of the test method, where one exists, and the input level at which each demand reaches
  its limit;
- *after it* — how much of each limit did the run use? :func:`limit_use` gives the peak of
  every limited channel against its limit.

Capacity models
---------------
``ifdl``: 000 §3.6 (Eqs. 3.30–3.37) bounds the slab stroke, the shaker's stroke and
relative velocity and the motor force of a test by its input level; they are evaluated, as
in :mod:`hybridlab.analysis.feasibility`, by simulating the test with the ideal transfer
system over a range of input levels around the test's own in one batched run. A test on
the shaker drive is estimated with the ideal drive of the same slab and shaker (the
shaker replicating its command, 000 §3.4.1), its stroke after the linear drift that the
compensator's ``K_di`` removes (000 §4.4.2); a test on the ideal drive is judged on its
stroke as it is, since nothing else centres it. The motor force of the shaker drive
saturates rather than trips (000 Table 5.1) and counts as a limit here too.

Other methods have no capacity model yet; their limits are checked every tick during the
run (:mod:`hybridlab.engine.executor`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hybridlab.analysis.feasibility import CONSTRAINTS, DISPLAY, feasibility_sweep
from hybridlab.contracts import Limit
from hybridlab.engine.batch import Batch
from hybridlab.engine.result import Result
from hybridlab.methods.ifdl import IFDLTest
from hybridlab.plants.ifdl import IFDLRig
from hybridlab.plants.virtual_lab import VirtualLab

SWEEP_RATIOS = np.geomspace(0.05, 2.0, 24)
"""Input levels simulated by the IFDL capacity model, as ratios of the test's own level."""

ESTIMATE_DURATION = 120.0
"""Longest stretch of a test's motion the IFDL capacity model simulates (s): a longer test
is estimated over its first two minutes, so that the check stays a matter of seconds."""


@dataclass(frozen=True)
class Demand:
    """The demand of a test on one limit of its transfer system.

    Attributes
    ----------
    limit
        The limit's name (``[limits]`` key), e.g. ``"shaker_stroke"``.
    value
        The limit (SI).
    peak
        Estimated peak demand at the test's input level (SI).
    level
        The test's input level: peak ground acceleration (m/s²).
    level_at_limit
        Input level (m/s²) at which the demand reaches the limit (``inf``: not within
        :data:`SWEEP_RATIOS` times the test's level).
    display_unit, display_scale
        How messages show the limit: ``value * display_scale`` in ``display_unit``.
    """

    limit: str
    value: float
    peak: float
    level: float
    level_at_limit: float
    display_unit: str
    display_scale: float

    @property
    def exceeded(self) -> bool:
        """The test's level is above the level at which this demand reaches its limit."""
        return self.level > self.level_at_limit

    @property
    def margin(self) -> float:
        """``level_at_limit / level − 1``: how much the input level could still grow (–)."""
        return self.level_at_limit / self.level - 1.0


def _ifdl_twin(method: IFDLTest) -> IFDLTest | None:
    """The test on the ideal drive of its own rig over at most :data:`ESTIMATE_DURATION`,
    ``None`` when its side is not modelled."""
    side = method.side
    if not isinstance(side, VirtualLab) or not isinstance(side.plant, IFDLRig):
        return None
    if method.compensator is not None:
        rig = side.plant
        side = VirtualLab(IFDLRig(rig.slab, rig.shaker_mass, rig.dt), side.specimen)
    samples = min(method.n_steps, int(ESTIMATE_DURATION / method.dt) + 1)
    return IFDLTest(
        method.numerical.integrators,
        method.excitation[0, :samples],
        side,
        method.slab,
        method.shaker_mass,
        damper_current=method.damper_current[0],
    )


def _ifdl_demands(method: Any) -> list[Demand]:
    """000 §3.6 for an IFDL test (module docstring)."""
    twin = _ifdl_twin(method)
    if twin is None:
        return []
    limits = {lim.name: lim.value for lim in method.limits if lim.name in CONSTRAINTS}
    motor = getattr(method.side.plant, "motor_force", None)
    if motor is not None:
        limits.setdefault("motor_force", motor)
    if not limits:
        return []
    level = float(np.max(np.abs(twin.excitation[0])))
    if not level > 0:
        return []
    feas = feasibility_sweep(
        twin, level * SWEEP_RATIOS, limits, detrend=method.compensator is not None
    )
    peak = {name: float(np.interp(level, feas.levels, feas.peaks[name])) for name in limits}
    return [
        Demand(
            name,
            value,
            peak[name],
            level,
            feas.level_at_limit[name],
            DISPLAY[name][1],
            DISPLAY[name][0],
        )
        for name, value in limits.items()
    ]


MODELS = {"ifdl": _ifdl_demands}
"""Test method name → its capacity model: ``method → [Demand]``."""


def capacity_check(method: Any) -> list[Demand]:
    """The estimated demand of a ``B = 1`` test on each limit of its transfer system.

    Returns an empty list when the method has no capacity model, the physical side is not
    modelled (a remote side), the test is a batch, or no limit is set.
    """
    model = MODELS.get(getattr(method, "name", ""))
    if model is None or method.batch != 1:
        return []
    return model(method.members[0] if isinstance(method, Batch) else method)


def limit_use(result: Result, member_limits: list[list[Limit]]) -> dict[str, dict[str, Any]]:
    """Peak of each limited channel of a run against its limit, per member.

    Parameters
    ----------
    result
        The run's result.
    member_limits
        The limits of each member (``hybridlab.engine.loop.member_limits``); rate
        limits and channels the result does not hold are left out.

    Returns
    -------
    dict
        Limit name → ``{"channel", "peak" (B,), "limit" (B,), "unit" (SI),
        "display_unit", "display_scale"}``, JSON-ready (peaks and limits in SI).
    """
    out: dict[str, dict[str, Any]] = {}
    for j, lim in enumerate(member_limits[0] if member_limits else []):
        if lim.rate or lim.channel not in result.signals:
            continue
        values = np.abs(np.asarray(result[lim.channel], dtype=float))
        with np.errstate(invalid="ignore"):
            peaks = [float(np.nanmax(v)) if np.any(np.isfinite(v)) else None for v in values]
        out[lim.name] = {
            "channel": lim.channel,
            "peak": peaks,
            "limit": [float(limits[j].value) for limits in member_limits],
            "unit": result.units.get(lim.channel, ""),
            "display_unit": lim.display_unit,
            "display_scale": lim.display_scale,
        }
    return out
