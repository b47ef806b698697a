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
        Number of ticks of the run.
    every
        Keep every ``every``-th tick (a logging rate below the control rate, e.g. the 100 Hz
        logging of 000 §2.5 under a 1 kHz loop: ``every = 10``).
    """

    def __init__(self, units: dict[str, str], batch: int, n_steps: int, every: int = 1) -> None:
        self.units = dict(units)
        self.batch = batch
        self.every = every
        self.n_steps = -(-n_steps // every)
        self.buffers = {name: np.zeros((batch, self.n_steps)) for name in units}
        self.n_recorded = 0

    def record(self, k: int, values: dict[str, np.ndarray]) -> None:
        """Store tick ``k`` of every signal in ``values`` (each ``(B,)`` or scalar)."""
        if k % self.every:
            return
        i = k // self.every
        for name, value in values.items():
            self.buffers[name][:, i] = value
        self.n_recorded = i + 1

    def signals(self) -> dict[str, np.ndarray]:
        """The recorded samples so far, each ``(B, n_recorded)``."""
        return {name: buf[:, : self.n_recorded].copy() for name, buf in self.buffers.items()}
