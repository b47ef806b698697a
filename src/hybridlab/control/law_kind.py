"""The family of semi-active control laws: its kernel slot, the common head, and the class
a law kind derives from and declares itself with.

A law (:mod:`hybridlab.control.semi_active`, module docstring) runs the common head every
tick — the estimate of the ground velocity and displacement from the measured ground
acceleration — and then its kind's kernel, which gives the command current; a law with a
desired force passes it through the common inverse model (or the clipped-optimal switch)
and the driver compensation (:func:`~hybridlab.control.semi_active.to_current`). Its
parameter row ``q`` is the head's fields :data:`HEAD` followed, from :data:`Q_FORM`, by
the kind's declared fields; its state is the head's :data:`STATE` (the laws keep none of
their own). The kind's kernel, with ``q`` and ``s`` of one batch member:

- ``current(q, s, k, x, v, ag, f) -> (I, f_d)``: the command current (A) and the desired
  force (N; 0 for a law that sets a current directly) at tick ``k`` for the damper stroke
  ``x`` (m) and velocity ``v`` (m/s), the ground acceleration ``ag`` (m/s²) and the
  measured damper force ``f`` (N), with the estimates of this tick in ``s``.

A kind is a subclass of :class:`SemiActiveLaw` that declares itself with :func:`law`
and gives its row in :meth:`SemiActiveLaw.values`; the dispatch over every declared kind
is generated in :mod:`hybridlab.control.semi_active`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hybridlab.control.mr_inverse import GAVIN_INVERSE
from hybridlab.parts import Family, FieldSpec, PartError, Slot, offsets, width

LAWS = Family("control_law", (Slot("current", "q, s, k, x, v, ag, f", "(0.0, 0.0)"),), __name__)
"""The declared control-law kinds."""

HEAD: tuple[FieldSpec, ...] = (
    ("law", "1"),
    ("dt", "s"),
    ("hp", "rad/s"),
    ("i_max", "A"),
    ("inverse", "1"),
    ("clipped", "1"),
    ("model", "SI", 6),
    ("driver_pole", "rad/s"),
    ("roll_off", "rad/s"),
)
"""The common fields at the start of every row: the kind code, the sample time, the
estimator's high-pass corner, the largest current, the inverse model (its code, the
clipped-optimal flag, its six coefficients) and the driver compensation's pole and
roll-off."""
Q = offsets(HEAD)
"""Indices of the :data:`HEAD` fields in a row (``q[Q.i_max]``)."""
Q_FORM = width(HEAD)
"""Index of the kind's first field in a row."""

STATE: tuple[FieldSpec, ...] = (
    ("ground_velocity", "m/s"),
    ("ground_displacement", "m"),
    ("driver", "A"),
    ("previous_ag", "m/s^2"),
)
"""The state: the estimates ``ż`` and ``z``, the driver compensation's low-pass, the last
ground acceleration."""
S = offsets(STATE)
"""Indices of the :data:`STATE` values (``s[S.ground_velocity]``)."""
STATE_SIZE = width(STATE)
"""The state length of every law."""


@dataclass
class SemiActiveLaw:
    """The common settings of every law kind (module docstring).

    Parameters
    ----------
    dt
        Sample time (s).
    i_max
        Largest command current (A).
    inverse
        Inverse model: ``GAVIN_INVERSE`` or ``BINGHAM_INVERSE``
        (:mod:`hybridlab.control.mr_inverse`).
    clipped
        Use the clipped-optimal switch instead of the inverse model.
    model
        The inverse model's coefficients (SI): Bingham ``[c₂, c₁, c₀, c, 0, 0]``, Gavin
        ``[α, β, d0, v0, k0, c0]``.
    driver_pole, roll_off
        The driver compensation's pole ``1/τ`` (rad/s; 0: none) and roll-off (rad/s).
    hp
        The estimator's high-pass corner ``ω_hp`` (rad/s).
    """

    dt: float
    i_max: float = 4.5
    inverse: int = GAVIN_INVERSE
    clipped: bool = False
    model: Sequence[float] = (0.0,) * 6
    driver_pole: float = 0.0
    roll_off: float = 100.0
    hp: float = 2 * math.pi * 0.05

    @property
    def kind(self) -> str:
        """The declared kind's name."""
        return LAWS.of(self).name

    def values(self) -> Sequence[float | Sequence[float] | np.ndarray]:
        """The kind's parameter row, one value per declared field."""
        raise PartError(f"{type(self).__name__} is not a declared control_law part")

    def parameters(self, batch: int) -> np.ndarray:
        """Packed ``(B, P)`` parameters: the :data:`HEAD` fields, then the kind's."""
        kind = LAWS.of(self)
        values = list(self.values())
        if len(values) != kind.parameter_size:
            raise PartError(
                f"control_law {kind.name!r}: {len(values)} parameter values for the "
                f"{kind.parameter_size} fields {', '.join(f.name for f in kind.parameters)}"
            )
        head = [
            float(LAWS.codes[kind.name]),
            self.dt,
            self.hp,
            self.i_max,
            float(self.inverse),
            float(self.clipped),
            *self.model,
            self.driver_pole,
            self.roll_off,
        ]
        row = np.concatenate(
            [np.asarray(head, dtype=float)]
            + [np.atleast_1d(np.asarray(v, dtype=float)).ravel() for v in values]
        )
        if row.size != Q_FORM + width(tuple((f.name, f.unit, f.size) for f in kind.parameters)):
            raise PartError(f"control_law {kind.name!r}: a row of {row.size} values")
        return np.ascontiguousarray(np.broadcast_to(row, (batch, row.size)))


def law(name: str, parameters: Sequence[FieldSpec], **kernels: Any) -> Callable[[type], type]:
    """Declare a :class:`SemiActiveLaw` subclass as the law kind ``name``:
    ``@law(name, fields, current=…)``; its row is its :meth:`~SemiActiveLaw.values`."""
    declare = LAWS.declare(name, parameters, values=lambda model: model.values(), **kernels)

    def register(model: type) -> type:
        if not issubclass(model, SemiActiveLaw):
            raise PartError(f"control_law {name!r}: {model.__name__} is not a SemiActiveLaw")
        return declare(model)

    return register
