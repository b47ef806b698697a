"""The compensator family: its kernel slots, the common head, and the class a compensator
kind derives from and declares itself with.

A compensator (:mod:`hybridlab.control.compensation`, module docstring) is the common head
— the A/D of the target, the D/A of the command and the PI loop on ``y_p − x_m``, the
same for every kind — around a kind's *feed-forward* ``F``. Its parameter row ``p`` is
the head's fields :data:`HEAD` followed, from :data:`C_FORM`, by the kind's declared
fields; its state ``s`` is the head's :data:`STATE` followed, from :data:`S_FORM`, by the
kind's own. A kind's kernels, with ``p`` and ``s`` of one compensator:

- ``feedforward(p, s, d, v, a, xm) -> y``: the feed-forward output (m) for the target
  ``d`` (m, after the target's A/D when there is one), its velocity ``v`` (m/s) and
  acceleration ``a`` (m/s²) and the measured displacement ``xm`` (m), before the D/A; it
  may read the head's state (the previous target, the tick count) and advance its own;
- ``record(p, s, y)``: keep the feed-forward output after the D/A (a kind that fits what
  lies between its output and the measurement); most kinds declare none.

A kind is a subclass of :class:`Compensator` that declares itself with
:func:`compensator` and gives its parameter row in :meth:`Compensator.values`; kernels
read its fields by name through :func:`~hybridlab.parts.offsets` of its declared fields
from :data:`C_FORM`. The dispatch over every declared kind is generated in
:mod:`hybridlab.control.compensation`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.parts import Family, FieldSpec, PartError, Slot, offsets

COMPENSATORS = Family(
    "compensator",
    (
        Slot("feedforward", "p, s, d, v, a, xm", "0.0"),
        Slot("record", "p, s, y", None),
    ),
    __name__,
)
"""The declared compensator kinds."""

BENCHMARK_CONVERTER = (3.8, 2.0**-18)
"""A/D and D/A range (±m) and quantisation step (m) of the RTHS benchmark."""

HEAD: tuple[FieldSpec, ...] = (
    ("kind", "1"),
    ("feedback", "1"),
    ("kp", "1"),
    ("ki", "1/s"),
    ("dt", "s"),
    ("target_ad", "1"),
    ("converters", "1"),
    ("converter_range", "m"),
    ("converter_step", "m"),
    ("inverse_gain", "1"),
)
"""The common fields at the start of every row: the kind code, the PI loop (a flag and
``k_p``, ``k_i``), the sample time, the converters (the target's A/D and the D/A flags,
± range and step) and ``1/gain``, the plant's DC gain the feed-forward divides by."""
C = offsets(HEAD)
"""Indices of the :data:`HEAD` fields in a row (``p[C.kp]``)."""
C_FORM = len(HEAD)
"""Index of the kind's first field in a row."""

STATE: tuple[FieldSpec, ...] = (
    ("previous_target", "m"),
    ("integral", "m"),
    ("error", "m"),
    ("tick", "1"),
)
"""The common state: the last target, the PI integral and last error, the ticks done."""
S = offsets(STATE)
"""Indices of the :data:`STATE` values in the state (``s[S.tick]``)."""
S_FORM = len(STATE)
"""Index of the kind's first state value."""


@dataclass
class Compensator:
    """The common settings of every compensator kind (module docstring).

    Parameters
    ----------
    dt
        Sample time (s).
    gain
        Plant DC gain the feed-forward divides by (–).
    feedback
        Close the PI loop on ``y_p − x_m``.
    kp, ki
        PI gains (–, 1/s).
    converters
        Apply the A/D and D/A (:mod:`hybridlab.control.compensation`).
    target_ad
        Pass the target through the A/D too (the benchmark's sample controller).
    converter_range, converter_step
        ± range and quantisation step of the converters (m); the benchmark's by default.
    """

    dt: float
    gain: float = 1.0
    feedback: bool = False
    kp: float = 0.0
    ki: float = 0.0
    converters: bool = True
    target_ad: bool = False
    converter_range: float = BENCHMARK_CONVERTER[0]
    converter_step: float = BENCHMARK_CONVERTER[1]

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise ConfigError("gain", self.gain, "a positive plant gain")

    @property
    def form(self) -> str:
        """The declared kind's name, its TOML ``type``."""
        return COMPENSATORS.of(self).name

    @property
    def state_size(self) -> int:
        """State length: the common head and the kind's own."""
        return S_FORM + COMPENSATORS.of(self).state_of(self)

    def values(self) -> Sequence[float | Sequence[float] | np.ndarray]:
        """The kind's parameter row, one value per declared field (a field of several
        values as a sequence)."""
        raise PartError(f"{type(self).__name__} is not a declared compensator part")

    def row(self) -> np.ndarray:
        """The packed parameter row of :func:`~hybridlab.control.compensation.
        compensator_step`: the :data:`HEAD` fields, then the kind's."""
        kind = COMPENSATORS.of(self)
        values = list(self.values())
        if len(values) != kind.parameter_size:
            raise PartError(
                f"compensator {kind.name!r}: {len(values)} parameter values for the "
                f"{kind.parameter_size} fields {', '.join(f.name for f in kind.parameters)}"
            )
        form = []
        for field, value in zip(kind.parameters, values, strict=True):
            entries = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
            if isinstance(field.size, int) and entries.size != field.size:
                raise PartError(
                    f"compensator {kind.name!r}: field {field.name!r} has {entries.size} "
                    f"values, not {field.size}"
                )
            form.append(entries)
        head = [
            float(COMPENSATORS.codes[kind.name]),
            float(self.feedback),
            self.kp,
            self.ki,
            self.dt,
            float(self.target_ad),
            float(self.converters),
            self.converter_range,
            self.converter_step,
            1.0 / self.gain,
        ]
        return np.concatenate([np.array(head, dtype=float), *form])


def compensator(
    name: str,
    parameters: Sequence[FieldSpec],
    *,
    state_size: int | Callable[[Any], int] = 0,
    **kernels: Any,
) -> Callable[[type], type]:
    """Declare a :class:`Compensator` subclass as the compensator kind ``name``:
    ``@compensator(name, fields, state_size=…, feedforward=…, record=…)``; its row is its
    :meth:`~Compensator.values`."""
    declare = COMPENSATORS.declare(
        name, parameters, state_size=state_size, values=lambda model: model.values(), **kernels
    )

    def register(model: type) -> type:
        if not issubclass(model, Compensator):
            raise PartError(f"compensator {name!r}: {model.__name__} is not a Compensator")
        return declare(model)

    return register
