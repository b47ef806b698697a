"""Energy cost: the linear numerical substructure with its energy balance against without.

Every figure is measured in this one process run, the two variants interleaved (so that a
change of the machine's load hits both), and printed as a ratio; the script prints, it
asserts nothing. A rate is the best of several runs (timeit's convention: on a shared
machine interference only slows a run down), with the median beside it.

What is measured
----------------
1. **Step** — ``substructure_advance`` and ``device_response`` of the 100-floor building of
   ``benchmarks/substructure_speed.py`` (1 t floors, 0.5 Hz, Rayleigh 2 % at modes 1 and
   5, the exact first-order-hold map at 1 ms) in a compiled loop, modal and dense form,
   packed with ``energy=True`` and ``energy=False``: steps/s and their ratio.
2. **Ticks** — ``run_virtual`` of the methods with their energies recorded against the
   same tests whose packed substructure has the energy flag cleared (the kernel then
   skips the accumulation and writes zeros): the IFDL SDOF of
   ``examples/ifdl_sdof_sine.toml`` and the 100-floor RTHS of
   ``benchmarks/substructure_speed.py``'s API path (every floor recorded). Ticks/s and
   their ratio.

Run with ``python benchmarks/energy_cost.py``.
"""

from __future__ import annotations

import statistics
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hybridlab.config import load_test
from hybridlab.devices.specimen import LinearSpring
from hybridlab.integrators import ExactDiscretization
from hybridlab.integrators.substructure import NumericalSubstructure
from hybridlab.integrators.substructure import P as SUB
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab

sys.path.insert(0, str(Path(__file__).resolve().parent))
from substructure_speed import building, ground, rths_rate, story_stiffness, substructure_rate

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DT = 1e-3  # s
REPEATS = 7


def without_energy(method: Any) -> Any:
    """The same test (or batch of one) with its substructure's energy flag cleared."""
    for member in getattr(method, "members", [method]):
        member.numerical.parameters[:, SUB.energy] = 0.0
    return method


def side_by_side(with_: Callable[[], float], without: Callable[[], float]) -> str:
    """Best (median) rates of both, interleaved, and the ratio of the bests."""
    with_(), without()  # compile and warm up
    a, b = [], []
    for _ in range(REPEATS):
        a.append(with_())
        b.append(without())
    best_a, best_b = max(a), max(b)
    return (
        f"with {best_a / 1e3:8.1f} k/s (median {statistics.median(a) / 1e3:.1f} k), "
        f"without {best_b / 1e3:8.1f} k/s (median {statistics.median(b) / 1e3:.1f} k): "
        f"ratio {best_a / best_b:.3f}"
    )


def main() -> None:
    structure, _ = building()
    ag = ground()
    exact = ExactDiscretization(structure, DT, "foh")
    print("1. Step of the 100-floor building (advance + device response), compiled loop")
    for form in ("modal", "dense"):
        on = NumericalSubstructure([exact], 1, form, energy=True)
        off = NumericalSubstructure([exact], 1, form, energy=False)
        line = side_by_side(
            lambda on=on: substructure_rate(on, ag), lambda off=off: substructure_rate(off, ag)
        )
        print(f"   {form:<5}: {line}")
    print("2. Ticks of run_virtual, energies recorded against cleared")
    ifdl = EXAMPLES / "ifdl_sdof_sine.toml"
    print(
        "   IFDL SDOF (ifdl_sdof_sine): "
        + side_by_side(
            lambda: rths_rate(load_test(ifdl).method),
            lambda: rths_rate(without_energy(load_test(ifdl).method)),
        )
    )

    def rths() -> RTHSTest:
        lab = VirtualLab(IdealActuator(DT), LinearSpring(0.1 * story_stiffness()))
        return RTHSTest([exact], ag, lab)

    print(
        "   RTHS 100 floors (API path): "
        + side_by_side(lambda: rths_rate(rths()), lambda: rths_rate(without_energy(rths())))
    )


if __name__ == "__main__":
    main()
