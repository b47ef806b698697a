"""The maRTHS criteria on signals whose values are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.analysis.marths import member_criteria

DT = 1.0 / 1024


def _signals(delay: int, v1: float, v2: float) -> dict[str, np.ndarray]:
    n = 4096
    t = np.arange(n) * DT
    target = 1e-3 * np.sin(2 * np.pi * 1.7 * t) + 4e-4 * np.sin(2 * np.pi * 5.3 * t)
    # the recorded reading of sample k is the one at t_{k+1}: a response `delay` samples
    # late reads target[k + 1 − delay]
    reading = np.concatenate((np.zeros(delay - 1), target))[:n]
    d = {f"target_stroke_{i}": target for i in (1, 2)}
    d |= {f"measured_displacement_{i}": reading for i in (1, 2)}
    d |= {f"trial_displacement_{j}": target for j in (1, 2)}
    d |= {f"estimated_displacement_{j}": 1.02 * target for j in (1, 2)}
    d |= {f"reference_trial_displacement_{j}": 0.5 * target for j in (1, 2)}
    d |= {f"response_displacement_{j}": target + 1e-5 for j in (1, 2, 3, 4)}
    d |= {f"reference_response_displacement_{j}": target for j in (1, 2, 3, 4)}
    d["command_voltage_1"] = np.full(n, v1)
    d["command_voltage_2"] = np.full(n, -v2)
    return d


def test_the_criteria_equal_their_closed_forms() -> None:
    d = _signals(3, 1.0, 2.0)
    c = member_criteria(d, DT)
    assert c["J1_1"] == round(3 * DT * 1e3, 1) == 2.9  # 3 samples at 1024 Hz
    assert c["J4_1"] == c["J1_1"]  # the package's J4
    target = d["target_stroke_1"]
    late = np.concatenate((np.zeros(3), target[:-3]))
    j2 = 100 * np.std(late - target, ddof=1) / np.std(target, ddof=1)
    assert c["J2_1"] == round(j2, 1)
    # estimates 2 % high: J5 = 2.0, J6 = 2.0; against a reference half as large: J7 = 104
    assert (c["J5_x"], c["J6_theta"], c["J7_x"], c["J9_theta"]) == (2.0, 2.0, 104.0, 104.0)
    assert c["J4_paper_x"] == 0.0  # the estimates are not late
    assert c["J8_U26"] == 0.0  # a constant offset has no deviation
    assert c["J10_U3"] == round(100 * 1e-5 / np.max(np.abs(target)), 1)
    assert (c["V1"], c["V2"]) == (1.0, 2.0)
    assert c["realisable"] == 1.0 and c["realisable_package"] == 1.0


@pytest.mark.parametrize(
    "v1, v2, plain, package", [(4.0, 1.0, 0.0, 1.0), (4.0, 3.9, 0.0, 0.0), (3.8, 3.8, 1.0, 1.0)]
)
def test_the_realisability_flags(v1: float, v2: float, plain: float, package: float) -> None:
    c = member_criteria(_signals(1, v1, v2), DT)
    assert (c["realisable"], c["realisable_package"]) == (plain, package)
