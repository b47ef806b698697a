"""MR damper identification recovers known parameters from noisy synthetic tests."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.devices.mr_damper import BinghamMRDamper, GavinMRDamper
from hybridlab.identify.mr import (
    LoadingTest,
    driven_current,
    energy_absorbed,
    fit_bingham,
    fit_driver_pole,
    fit_gavin,
    force_errors,
)

DT = 1e-3
CURRENTS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)  # 000 §4.3.2


def sine_tests(model, amplitude, frequency, noise, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 3.0, DT)
    w = 2 * np.pi * frequency
    x, v = amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)
    out = []
    for i in CURRENTS:
        f = model.force(x, v, i)
        f = f + noise * np.std(f) * rng.standard_normal(f.size)
        out.append(LoadingTest(x, v, f, i, DT))
    return out


def test_gavin_four_steps_recover_eq_4_5_within_2_percent() -> None:
    true = GavinMRDamper.eq_4_5()
    fit = fit_gavin(sine_tests(true, 0.01, 1.0, 0.02))
    for name in ("f0_a", "f0_b", "d0", "v0", "c0"):
        assert getattr(fit, name) == pytest.approx(getattr(true, name), rel=0.02), name
    assert abs(fit.k0) < 0.02 * true.f0_a / 0.01  # k0 = 0 in Eq. (4.5)
    # step 4 on the 2 Hz tests (000 Table 4.3): energy within 1 %
    check = sine_tests(true, 0.01, 2.0, 0.02, seed=2)
    for t in check:
        e_model = energy_absorbed(t.x, fit.force(t.x, t.v, t.current))
        assert e_model == pytest.approx(energy_absorbed(t.x, t.f), rel=0.01)


def test_bingham_fit_recovers_001_eq_1_within_2_percent() -> None:
    true = BinghamMRDamper.seed_001()
    tests = sine_tests(true, 0.1, 0.5, 0.02)  # 001 Table 1: ±100 mm, 0.5 Hz
    c2, c1, c0, c = fit_bingham(tests)
    assert c2 == pytest.approx(true.c2, rel=0.02)
    assert c1 == pytest.approx(true.c1, rel=0.02)
    assert c0 == pytest.approx(true.c0, rel=0.02)
    assert c == pytest.approx(true.c_visc, rel=0.02)


def test_driver_pole_within_5_percent_from_a_current_step() -> None:
    """000 §6.5.2: 1 cm at 0.5 Hz, a 1 Hz square current 0–2 A, 2 % noise."""
    model = GavinMRDamper.eq_4_5()
    t = np.arange(0, 4.0, DT)
    w = np.pi
    x, v = 0.01 * np.sin(w * t), 0.01 * w * np.cos(w * t)
    command = np.where((t % 1.0) < 0.5, 2.0, 0.0)
    f = model.force(x, v, driven_current(command, 11.36, DT))
    f += 0.02 * np.std(f) * np.random.default_rng(3).standard_normal(f.size)
    assert fit_driver_pole(x, v, f, command, DT, model) == pytest.approx(11.36, rel=0.05)


def test_force_errors_and_the_sign_blindness_of_eq_6_19() -> None:
    t = np.arange(0, 2.0, DT)
    f = np.sin(2 * np.pi * t)
    e_l1, e_619 = force_errors(f, -f, DT)  # the opposite force
    assert e_l1 == pytest.approx(2.0, rel=1e-3)
    assert e_619 == pytest.approx(0.0, abs=1e-9)  # Eq. 6.19 sees no error at all
    e_l1, e_619 = force_errors(f, 0.9 * f, DT)
    assert e_l1 == pytest.approx(0.1, rel=1e-3) and e_619 == pytest.approx(0.1, rel=1e-3)
