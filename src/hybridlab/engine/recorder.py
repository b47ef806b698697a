"""Preallocated in-memory recording of a run's signals."""

from __future__ import annotations

import numpy as np


class Recorder:
    """Stores named ``(B,)`` samples into preallocated ``(B, N)`` arrays.

    Parameters
    ----------
    units
        Signal name → SI unit; fixes which signals are recorded.
    batch
        Batch size ``B``.
    n_steps
        Number of samples ``N`` to preallocate.
    """

    def __init__(self, units: dict[str, str], batch: int, n_steps: int) -> None:
        self.units = dict(units)
        self.batch = batch
        self.n_steps = n_steps
        self.buffers = {name: np.zeros((batch, n_steps)) for name in units}
        self.n_recorded = 0

    def record(self, k: int, values: dict[str, np.ndarray]) -> None:
        """Store sample ``k`` of every signal in ``values`` (each ``(B,)`` or scalar)."""
        for name, value in values.items():
            self.buffers[name][:, k] = value
        self.n_recorded = k + 1

    def signals(self) -> dict[str, np.ndarray]:
        """The recorded samples so far, each ``(B, n_recorded)``."""
        return {name: buf[:, : self.n_recorded].copy() for name, buf in self.buffers.items()}
