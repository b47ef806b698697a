"""The lumped multi-story EFT frame: one actuator per floor, or the shake table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.signal as ss

from hybridlab.analysis.eft import comparison
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual

EXAMPLES = Path(__file__).parents[2] / "examples"

SWEEP = """
[run]
method = "{method}"
dt = "0.5 ms"
duration = "{duration}"
[excitation]
type = "sweep"
amplitude = "{amplitude}"
f_start = "1 Hz"
f_end = "10 Hz"
duration = "60 s"
"""


def _run(tmp_path: Path, text: str) -> dict[str, np.ndarray]:
    path = tmp_path / "test.toml"
    path.write_text(text)
    return run_virtual(load_test(path).method).signals


@pytest.mark.slow
def test_one_story_equals_the_single_story_frame(tmp_path):
    text = (
        SWEEP.format(method="eft", duration="20 s", amplitude="1.900 m/s^2")
        + """
[shear_frame]
masses = ["4681.8 kg"]
stiffnesses = ["1519 kN/m"]
dampings = ["13.84 kN*s/m"]
[lab]
type = "eft_actuator"
[compensation]
type = "nonlinear"
"""
    )
    mdof = _run(tmp_path, text)
    sdof = run_virtual(
        load_test(EXAMPLES / "eft_two_dampers_chirp.toml", {"run": {"duration": "20 s"}}).method
    ).signals
    x = sdof["frame_displacement"][0]
    assert np.max(np.abs(mdof["floor_displacement_1"][0] - x)) <= 1e-9 * np.max(np.abs(x))
    f = sdof["applied_force"][0]
    assert np.max(np.abs(mdof["floor_force_1"][0] - f)) <= 1e-9 * np.max(np.abs(f))


TWO_STORY = """
[shear_frame]
masses = ["2300 kg", "2300 kg"]
stiffnesses = ["3000 kN/m", "2000 kN/m"]
dampings = ["15 kN*s/m", "10 kN*s/m"]
"""


@pytest.mark.slow
def test_two_stories_on_the_table_against_scipy(tmp_path):
    text = SWEEP.format(method="shake_table_frame", duration="10 s", amplitude="1 m/s^2")
    sig = _run(tmp_path, text + TWO_STORY + '[lab]\ntype = "eft_shake_table"\n')
    m = np.diag([2300.0, 2300.0])
    k = np.array([[5e6, -2e6], [-2e6, 2e6]])
    c = np.array([[25e3, -10e3], [-10e3, 10e3]])
    wt, zt = 2 * np.pi * 80.0, 0.7
    # state [x1, x2, v1, v2, a_t, ȧ_t], input the commanded table acceleration
    a = np.zeros((6, 6))
    a[0:2, 2:4] = np.eye(2)
    a[2:4, 0:2] = -np.linalg.solve(m, k)
    a[2:4, 2:4] = -np.linalg.solve(m, c)
    a[2:4, 4] = -1.0
    a[4, 5] = 1.0
    a[5, 4], a[5, 5] = -(wt**2), -2 * zt * wt
    b = np.zeros((6, 1))
    b[5, 0] = wt**2
    ad, bd, *_ = ss.cont2discrete((a, b, np.eye(6), np.zeros((6, 1))), 5e-4)
    u = sig["ground_acceleration"][0]
    state = np.zeros(6)
    ref = np.empty((u.size, 2))
    for i, ui in enumerate(u):  # ZOH over the sample; recorded at its end
        state = ad @ state + bd[:, 0] * ui
        ref[i] = state[:2]
    for j in (0, 1):
        got = sig[f"floor_displacement_{j + 1}"][0]
        assert np.max(np.abs(got - ref[:, j])) <= 1e-6 * np.max(np.abs(ref[:, j]))


@pytest.mark.slow
def test_two_story_eft_against_its_table(tmp_path):
    """Modes at 3.3 Hz (5.2 % damped) and 8.1 Hz. Over the first 20 s of the sweep
    (1–4 Hz, through the first mode) EFT with one compensated actuator per floor follows
    the table (within the slight over-compensation of 003's 5 ms lead near the mode)."""
    lab = '[lab]\ntype = "eft_actuator"\n[compensation]\ntype = "nonlinear"\n'
    eft = _run(tmp_path, SWEEP.format(method="eft", duration="20 s", amplitude="1 m/s^2")
               + TWO_STORY + lab)  # fmt: skip
    table = _run(
        tmp_path,
        SWEEP.format(method="shake_table_frame", duration="20 s", amplitude="1 m/s^2")
        + TWO_STORY
        + '[lab]\ntype = "eft_shake_table"\n',
    )
    for j in (1, 2):
        got = comparison(eft[f"floor_displacement_{j}"][0], table[f"floor_displacement_{j}"][0])
        assert got["correlation"] >= 0.98
        assert 0.8 <= got["peak_ratio"] <= 1.05
