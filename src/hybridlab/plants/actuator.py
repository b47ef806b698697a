"""The ideal displacement-controlled actuator (actuator RTHS in displacement control).

The actuator imposes the commanded displacement on the specimen exactly, one sample after
the command (the transfer system of a perfectly compensated servo-hydraulic actuator)::

    x_{k+1} = u_k,   ẋ_{k+1} = (x_{k+1} − x_k)/dt,   f_{k+1} = f_spec(x_{k+1}, ẋ_{k+1})

and the load cell reads the specimen's restoring force. The actuator-RTHS issue adds its
servo-valve and oil-column dynamics.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.parts import offsets
from hybridlab.plants.transfer_kind import transfer

ACTUATOR_TRUTH: tuple[Channel, ...] = (
    Channel("actuator_displacement", "m"),
    Channel("actuator_velocity", "m/s"),
    Channel("specimen_force", "N"),
)

IDEAL_ACTUATOR_FIELDS = (("dt", "s"),)
"""The row of :func:`ideal_actuator_step`."""
P = offsets(IDEAL_ACTUATOR_FIELDS)


@njit(cache=True)
def ideal_actuator_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """Impose ``x_{k+1} = u_k`` on the specimen and read its force (module docstring)."""
    dt = p[P.dt]
    x = command[0]
    v = (x - s[0]) / dt
    s[0] = x
    truth[0], truth[1] = x, v
    truth[2] = specimen_force(kind, sp, ss, x, v, 0.0)
    specimen_commit(kind, sp, ss, x, v, 0.0, dt)


@transfer("ideal_actuator", IDEAL_ACTUATOR_FIELDS, state_size=1, step=ideal_actuator_step)
class IdealActuator:
    """Displacement-controlled actuator that follows its command exactly.

    Parameters
    ----------
    dt
        Sample time (s).
    """

    limit_kinds: ClassVar[dict[str, str]] = {
        "actuator_stroke": "length",
        "actuator_force": "force",
    }
    controller_default: dict | None = None
    """The ``[controller]`` a drive needs when none is given (``None``: it takes none)."""
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    title = "ideal actuator"

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.command_channels = (Channel("actuator_displacement_command", "m"),)
        self.truth_channels = ACTUATOR_TRUTH

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits: ``actuator_stroke`` (m) and ``actuator_force`` (N)."""
        known = {
            "actuator_stroke": ("actuator_displacement", "mm", 1e3),
            "actuator_force": ("specimen_force", "kN", 1e-3),
        }
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """``[dt]`` for every member."""
        return np.full((batch, 1), self.dt)

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """An ideal actuator reports nothing."""
        return []
