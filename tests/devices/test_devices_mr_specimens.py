"""Compiled MR specimens (Bingham, frequency-dependent, driven Gavin) against the Python
models with an independent ZOH lag (scipy.signal.lfilter)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

from hybridlab.config import prepare
from hybridlab.devices.mr_damper import BinghamMRDamper, GavinMRDamper
from hybridlab.engine.executor import run_virtual

DT = 1e-3


def _component(specimen: dict, law: dict) -> tuple[np.ndarray, ...]:
    config = {
        "run": {"method": "component_test", "dt": "1 ms"},
        "loading": {
            "waveform": "sine",
            "amplitude": "2 cm",
            "frequency": "0.7 Hz",
            "duration": "3 s",
        },
        "specimen": specimen,
        "control_law": law,
        "lab": {"type": "numerical"},
    }
    r = run_virtual(prepare(config, Path.cwd()).method)
    return (
        r["table_displacement"][0],
        r["table_velocity"][0],
        r["damper_force"][0],
        r["damper_current"][0],
    )


def _lag(u: np.ndarray, pole: float) -> np.ndarray:
    """Coil current at the end of each sample: y_{k+1} = a y_k + (1 − a) u_k."""
    a = np.exp(-pole * DT)
    return lfilter([1 - a], [1, -a], u)


SQUARE = {"type": "square", "low": "0.5 A", "high": "3 A", "frequency": "2 Hz"}


def test_bingham_as_printed_and_clamped() -> None:
    x, v, f, i = _component({"type": "bingham"}, SQUARE)
    assert f == pytest.approx(BinghamMRDamper.seed_001().force(x, v, i), rel=1e-12, abs=1e-9)
    _, v, f, _ = _component({"type": "bingham", "clamp": True}, {"type": "passive"})
    assert f == pytest.approx(2.11e3 * v, rel=1e-12, abs=1e-9)  # the 0 A level clamped at 0


def test_bingham_behind_a_driver() -> None:
    x, v, f, i = _component({"type": "bingham", "driver_time_constant": "50 ms"}, SQUARE)
    coil = _lag(i, 20.0)
    assert f == pytest.approx(BinghamMRDamper.seed_001().force(x, v, coil), rel=1e-9, abs=1e-6)


def test_frequency_dependent_model_of_001_eq_3() -> None:
    _, v, f, i = _component({"type": "frequency_mr"}, SQUARE)
    level = 1.7e3 * _lag(i, 2 * np.pi * 19.35)
    assert f == pytest.approx(level * np.sign(v) + 2.11e3 * v, rel=1e-9, abs=1e-6)


def test_gavin_behind_the_eq_6_18_driver() -> None:
    x, v, f, i = _component({"type": "gavin_driven", "parameters": "eq_4_5"}, SQUARE)
    coil = _lag(i, 11.36)
    assert f == pytest.approx(GavinMRDamper.eq_4_5().force(x, v, coil), rel=1e-6, abs=1e-6)
