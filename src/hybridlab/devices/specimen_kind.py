"""The specimen family: its kernel slots, and the decorator a specimen declares itself with.

A specimen (DESIGN "PhysicalSide") is stepped once per tick by the transfer system that
loads it. Its kernels, with parameters ``p`` and internal state ``s`` of one batch member:

- ``force(p, s, x, v, current) -> f``: the force (N) at stroke ``x`` (m), stroke
  velocity ``v`` (m/s) and coil current (A) with the internal state as it stands (a
  transfer system may evaluate it at several stages of one sample);
- ``commit(p, s, x, v, current, dt)``: advance the internal state over the sample of
  ``dt`` (s) that ends at ``(x, v)``; a memoryless kind declares none.

A model class declares itself with :func:`specimen` (:mod:`hybridlab.parts`); the
dispatch over every declared kind is generated in :mod:`hybridlab.devices.specimen`.
"""

from __future__ import annotations

from hybridlab.parts import Family, Slot

SPECIMENS = Family(
    "specimen",
    (
        Slot("force", "p, s, x, v, current", "0.0"),
        Slot("commit", "p, s, x, v, current, dt", None),
    ),
    __name__,
)
"""The declared specimen kinds."""

specimen = SPECIMENS.declare
"""Declare a model class as a specimen kind: ``@specimen(name, parameters, force=…)``."""
