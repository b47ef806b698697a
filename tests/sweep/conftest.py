"""Small sweep files for the sweep tests: the SDOF IFDL sine test of 000 §5.5."""

from __future__ import annotations

from pathlib import Path

import pytest

BASE = """
[run]
method = "ifdl"
dt = "1 ms"

[structure]
type = "sdof"
mass = "248.53 t"
frequency = "1.0 Hz"
damping_ratio = "2 %"

[excitation]
type = "sine"
amplitude = "5 gal"
frequency = "1.0 Hz"
duration = "{duration}"

[specimen]
type = "gavin"
parameters = "eq_4_6"

[lab]
type = "ideal"
"""


def sweep_text(sweep: str, duration: str = "2 s", extra: str = "") -> str:
    """The SDOF IFDL sine test with ``extra`` tables and the ``[sweep]`` text ``sweep``."""
    return BASE.format(duration=duration) + extra + "\n" + sweep


@pytest.fixture
def write_sweep(tmp_path: Path):
    """``write_sweep(sweep, name=…, duration=…, extra=…)`` → path of a sweep file."""

    def write(sweep: str, name: str = "sweep.toml", **kwargs: str) -> Path:
        path = tmp_path / name
        path.write_text(sweep_text(sweep, **kwargs))
        return path

    return write
