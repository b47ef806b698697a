"""A displacement-controlled actuator with a pure delay of whole samples.

The specimen follows the command ``n`` samples late, exactly::

    x_{k+1} = u_{k−n},   ẋ_{k+1} = (x_{k+1} − x_k)/dt,   f_{k+1} = f_spec(x_{k+1}, ẋ_{k+1})

(``n = 0`` is the ideal actuator). In the RTHS loop the force measured at ``t_{k+1}`` is
held over ``[t_k, t_{k+1}]`` by the numerical substructure, so the force applied there is
that of the displacement at ``t_{k−n}``: a zero-order hold delayed ``n`` samples, whose
equivalent continuous delay is ``τ = (n + ½) dt`` to second order in ``ω dt``. It is the
transfer system of the critical-delay analysis (:mod:`hybridlab.analysis.rths`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Event, Limit
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.plants.actuator import ACTUATOR_TRUTH, IdealActuator
from hybridlab.plants.transfer_kind import transfer

DELAYED_ACTUATOR_FIELDS = (("dt", "s"), ("delay_samples", "1"))
"""The row of :func:`delayed_actuator_step`."""
P = offsets(DELAYED_ACTUATOR_FIELDS)


@njit(cache=True)
def delayed_actuator_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: store ``u_k`` in the ring ``s[2:]``, impose ``u_{k−n}`` (zero before the
    first command). State ``[x, unused, ring of n + 1 commands]``."""
    dt, n = p[P.dt], int(p[P.delay_samples])
    ring = s[2 : 3 + n]
    ring[k % (n + 1)] = command[0]
    x = ring[(k + 1) % (n + 1)] if k >= n else 0.0
    v = (x - s[0]) / dt
    s[0] = x
    truth[0], truth[1] = x, v
    truth[2] = specimen_force(kind, sp, ss, x, v, 0.0)
    specimen_commit(kind, sp, ss, x, v, 0.0, dt)


def _state_size(actuator: DelayedActuator) -> int:
    """``[x, unused, ring of n + 1 commands]`` for the longest delay ``n`` of the batch."""
    return 2 + int(actuator.delay_samples.max()) + 1


@transfer(
    "delayed_actuator",
    DELAYED_ACTUATOR_FIELDS,
    state_size=_state_size,
    step=delayed_actuator_step,
)
class DelayedActuator:
    """Actuator imposing its command ``delay_samples`` samples late (module docstring).

    Parameters
    ----------
    dt
        Sample time (s).
    delay_samples
        Whole samples of delay ``n`` (one value, or one per batch member).
    """

    limit_kinds: ClassVar[dict[str, str]] = IdealActuator.limit_kinds
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    controller_default: dict | None = None
    command_channels = IdealActuator(1.0).command_channels
    truth_channels = ACTUATOR_TRUTH
    title = "actuator with a pure delay"

    def __init__(self, dt: float, delay_samples: int | np.ndarray) -> None:
        n = np.atleast_1d(np.asarray(delay_samples))
        if n.dtype.kind not in "iu" or np.any(n < 0):
            raise ConfigError("delay_samples", delay_samples, "whole samples, 0 or more")
        self.dt = dt
        self.delay_samples = n

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """The ideal actuator's ``actuator_stroke`` and ``actuator_force`` limits."""
        return IdealActuator(self.dt).limits(given)

    def parameters(self, batch: int) -> np.ndarray:
        """``[dt, n]`` per member."""
        n = np.broadcast_to(self.delay_samples.astype(float), (batch,))
        return np.ascontiguousarray(np.stack([np.full(batch, self.dt), n], axis=1))

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Nothing to report."""
        return []
