"""Figure of docs/multi_axial_rths.md.

- ``marths_tracking.png``: the maRTHS nominal run (El Centro at 40 %, noise on), drawn by
  the report's own figure (:func:`hybridlab.report.marths.marths_figure`): the target and
  measured strokes of both actuators, and x and θ of the numerical substructure and their
  estimates against the reference frame, over 3 s about the peak.
"""

from __future__ import annotations

from pathlib import Path

from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.report.marths import marths_figure

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def main() -> None:
    result = run_virtual(load_test(ROOT / "examples" / "marths_nominal.toml").method)
    fig = marths_figure(result)
    fig.suptitle("maRTHS nominal run, El Centro 40 %: actuator tracking and the x–θ response")
    fig.savefig(HERE / "marths_tracking.png", dpi=110)


if __name__ == "__main__":
    main()
