"""GavinMRDamper: 000 §4.3.2 Eq. (4.1)-(4.6) and Table 4.3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.devices import GavinMRDamper
from hybridlab.errors import ConfigError, HybridlabError

# 000 Table 4.3, "Estimated" row: energy absorbed in 10 s of 2 Hz, 1 cm sinusoid (kJ)
TABLE_4_3_ESTIMATED_KJ = {
    0.0: 2.58,
    0.25: 5.47,
    0.5: 9.03,
    0.75: 12.6,
    1.0: 15.7,
    1.5: 20.9,
    2.0: 24.6,
}


def _stroke(dt: float, duration: float = 10.0, amp: float = 0.01, f_hz: float = 2.0):
    t = np.arange(round(duration / dt) + 1) * dt
    w = 2.0 * math.pi * f_hz
    return amp * np.sin(w * t), amp * w * np.cos(w * t)


def test_table_4_3_energy_all_currents_within_10_percent() -> None:
    dt = 1e-4
    x, v = _stroke(dt)  # x = 0.01 sin(2π·2t) m
    currents = np.array(list(TABLE_4_3_ESTIMATED_KJ))
    energy_kj = GavinMRDamper.eq_4_5().energy_dissipated(x, v, currents[:, None], dt) / 1e3
    assert energy_kj.shape == (currents.size,)
    for current, got in zip(currents, energy_kj, strict=True):
        ref = TABLE_4_3_ESTIMATED_KJ[float(current)]
        assert abs(got - ref) / ref < 0.10, (current, got, ref)
    assert abs(energy_kj[0] - 2.58) / 2.58 < 0.10


def test_energy_dissipated_closed_form_viscous_and_elastic() -> None:
    # f = c v: E = n π c ω X² over n whole cycles; f = k x: E = 0 over whole cycles
    dt = 1e-4
    x, v = _stroke(dt, duration=3.0, amp=0.02, f_hz=1.0)
    c = np.array([1.0e4, 3.0e4])
    viscous = GavinMRDamper(0.0, 0.0, 1.0, 1.0, 0.0, c)
    expected = 3 * math.pi * c * (2 * math.pi) * 0.02**2
    np.testing.assert_allclose(viscous.energy_dissipated(x, v, 0.0, dt), expected, rtol=1e-6)
    elastic = GavinMRDamper(0.0, 0.0, 1.0, 1.0, 5.0e5, 0.0)
    assert abs(elastic.energy_dissipated(x, v, 0.0, dt)[0]) < 1e-6 * 5.0e5 * 0.02**2


def test_from_seed_units_matches_cm_kine_kn_formula() -> None:
    a, b, d0, v0, k0, c0 = 3.1, 0.9, 0.45, 1.7, 0.02, 0.31  # kN/A, kN, cm, kine, kN/cm, kN/kine
    x_cm, v_kine, amp = 0.3, -2.0, 0.7
    f_kn = (a * amp + b) * math.tanh(x_cm / d0 + v_kine / v0) + k0 * x_cm + c0 * v_kine
    model = GavinMRDamper.from_seed_units(a, b, d0, v0, k0, c0)
    got = model.force(np.array([x_cm * 1e-2]), np.array([v_kine * 1e-2]), np.array([amp]))
    np.testing.assert_allclose(got, [f_kn * 1e3], rtol=1e-13)


def test_eq_4_5_and_eq_4_6_parameters_in_si() -> None:
    m = GavinMRDamper.eq_4_5()
    vals = (m.f0_a, m.f0_b, m.d0, m.v0, m.k0, m.c0)
    np.testing.assert_allclose(vals, (14880.0, 733.4, 0.009862, 0.007959, 0.0, 26480.0))
    m6 = GavinMRDamper.eq_4_6()
    vals6 = (m6.f0_a, m6.f0_b, m6.d0, m6.v0, m6.k0, m6.c0)
    np.testing.assert_allclose(vals6, (14880.0, 1125.0, 0.002324, 0.013151, 300.0, 87380.0))
    # Eq. (4.5) at x = 0, v = v0 = 0.7959 kine, 1 A, by hand in kN
    f_kn = (14.88 + 0.7334) * math.tanh(1.0) + 0.2648 * 0.7959
    np.testing.assert_allclose(m.force(0.0, 0.007959, 1.0), f_kn * 1e3, rtol=1e-12)


def _batch_model() -> GavinMRDamper:
    return GavinMRDamper(
        f0_a=np.array([14880.0, 10000.0, 20000.0, 5000.0, 14880.0]),
        f0_b=np.array([733.4, 500.0, 1000.0, 200.0, 0.0]),
        d0=np.array([0.009862, 0.005, 0.02, 0.002, 0.01]),
        v0=np.array([0.007959, 0.01, 0.005, 0.02, 0.008]),
        k0=np.array([0.0, 1.0e4, 3.0e4, 0.0, 5.0e3]),
        c0=np.array([26480.0, 1.0e4, 0.0, 5.0e4, 2.0e4]),
    )


def test_inverse_current_round_trip_batch_parameters() -> None:
    model = _batch_model()
    model.reset(5)
    rng = np.random.default_rng(7)
    i_max = np.array([2.0, 1.0, 3.0, 2.5, 1.5])
    inside = 0
    for _ in range(200):
        x = rng.uniform(-0.02, 0.02, 5)
        v = rng.uniform(-0.2, 0.2, 5)
        f = rng.uniform(-4.0e4, 4.0e4, 5)
        i = model.inverse_current(f, x, v, i_max)
        assert i.shape == (5,)
        assert np.all(i >= 0.0) and np.all(i <= i_max)
        mask = (i > 0.0) & (i < i_max)
        inside += int(mask.sum())
        np.testing.assert_allclose(model.force(x, v, i)[mask], f[mask], rtol=1e-10)
    assert inside > 100


def test_inverse_current_clipping() -> None:
    m = GavinMRDamper.eq_4_5()
    x = np.zeros(5)
    v = np.array([0.1, 0.1, -0.1, 0.0, 0.1])
    # tanh(v/v0) ≈ ±1 for |v| = 0.1 m/s; passive part c0 v = ±2648 N
    f = np.array([1.0e6, -5.0e3, 5.0e3, 1.0e4, 2648.0 + 100.0])
    i = m.inverse_current(f, x, v, 2.0)
    np.testing.assert_array_equal(i, [2.0, 0.0, 0.0, 0.0, 0.0])
    # at the upper end: the yield level at i_max is not enough -> i_max
    assert m.inverse_current(np.array([1.0e5]), np.zeros(1), np.array([0.1]), 1.5)[0] == 1.5
    # opposite sign of tanh -> 0, whatever the magnitude
    assert m.inverse_current(np.array([-1.0e5]), np.zeros(1), np.array([0.1]), 2.0)[0] == 0.0


def test_inverse_current_i_max_broadcast_and_errors() -> None:
    m = GavinMRDamper.eq_4_5()
    i = m.inverse_current(np.full(3, 1.0e6), np.zeros(3), np.full(3, 0.1), np.array([0.5, 1, 2]))
    np.testing.assert_array_equal(i, [0.5, 1.0, 2.0])
    with pytest.raises(ConfigError):
        m.inverse_current(np.ones(3), np.zeros(3), np.ones(3), -1.0)
    with pytest.raises(HybridlabError):
        GavinMRDamper(0.0, 100.0, 0.01, 0.01, 0.0, 0.0).inverse_current(1.0, 0.0, 1.0, 2.0)


def test_parameter_and_batch_errors() -> None:
    with pytest.raises(ConfigError, match="d0"):
        GavinMRDamper(1.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="v0"):
        GavinMRDamper(1.0, 1.0, 1.0, np.nan, 0.0, 0.0)
    with pytest.raises(ConfigError, match="c0"):
        GavinMRDamper(1.0, 1.0, 1.0, 1.0, 0.0, np.ones((2, 2)))
    with pytest.raises(ConfigError, match="f0_a"):
        _batch_model().reset(4)
