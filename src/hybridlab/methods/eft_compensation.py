"""The velocity-feedback compensation of an effective force test as a test file gives it.

``[compensation]`` (003 Fig. 2(b), :mod:`hybridlab.control.velocity_feedback`) is read and
designed here, and :func:`eft_reset` puts the compensation's lead at rest; both are shared by
the single-story frame (:mod:`hybridlab.methods.eft`) and the lumped multi-story frame
(:mod:`hybridlab.methods.eft_shear_frame`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.control.velocity_feedback import COMPENSATIONS, VelocityFeedbackCompensation
from hybridlab.errors import ConfigError
from hybridlab.plants.force_actuator import ServoHydraulics
from hybridlab.registry import Context, Field

_COMPENSATION = {
    "type": Field("str", "nonlinear", choices=tuple(COMPENSATIONS)),
    "delay": Field("time", 5e-3),
    "alpha": Field("ratio", 0.1),
    "epsilon": Field("ratio", 0.0),
    "load_pressure_correction": Field("bool", True),
    "flow_curve": Field("dimensionless", None, many=True),
}


def read_compensation(ctx: Context, hydraulics: ServoHydraulics) -> VelocityFeedbackCompensation:
    """``[compensation]``: 003's by default, designed on the lab's servo-system (or on an
    identified ``flow_curve``), with over-compensation ``epsilon``."""
    v = ctx.values("compensation", _COMPENSATION)
    believed = hydraulics
    if v["flow_curve"] is not None:
        try:
            believed = hydraulics.with_(flow_curve=tuple(float(q) for q in v["flow_curve"]))
        except ConfigError as err:
            raise ConfigError("compensation.flow_curve", err.value, err.expected) from None
    try:
        return VelocityFeedbackCompensation(
            believed, ctx.dt, v["type"], v["delay"], v["alpha"], v["epsilon"],
            v["load_pressure_correction"],
        )  # fmt: skip
    except ConfigError as err:
        raise ConfigError(f"compensation.{err.key}", err.value, err.expected) from None


@njit(cache=True)
def eft_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """The compensation's lead at rest."""
    s[:] = 0.0
