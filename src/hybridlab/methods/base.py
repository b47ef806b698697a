"""What every test method offers the executors."""

from __future__ import annotations

from typing import Protocol

from hybridlab.engine.recorder import Recorder


class TestMethod(Protocol):
    """A test method: the hybrid loop of one paper, one tick at a time."""

    name: str
    title: str
    batch: int
    dt: float
    signal_units: dict[str, str]
    attributes: dict[str, object]

    def reset(self) -> None:
        """Bring the numerical and the physical side to rest."""
        ...

    def step(self, k: int, recorder: Recorder) -> None:
        """Run tick ``k`` of the loop and record its sample ``k``."""
        ...
