"""Bingham and frequency-dependent MR damper models of 001 §2.1 Eq. (1)-(3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hybridlab.devices import BinghamMRDamper, FrequencyDependentMRDamper
from hybridlab.errors import ConfigError, HybridlabError

WC = 2.0 * math.pi * 19.35  # rad/s, 001 Eq. (2)


def test_bingham_against_eq_1_by_hand() -> None:
    m = BinghamMRDamper.seed_001()
    m.reset(4)
    v = np.array([0.3, -0.5, 0.0, 0.2])
    current = np.array([1.0, 2.0, 1.0, 0.0])
    # kN: (-0.226 + 2.867 - 0.203) + 2.11*0.3; -(-0.904 + 5.734 - 0.203) - 2.11*0.5; 0;
    #     -0.203 + 2.11*0.2
    expected_kn = np.array([2.438 + 0.633, -4.627 - 1.055, 0.0, -0.203 + 0.422])
    np.testing.assert_allclose(m.force(np.zeros(4), v, current), expected_kn * 1e3, rtol=1e-12)


def test_bingham_smooth_sign() -> None:
    m = BinghamMRDamper.seed_001(v_smooth=0.01)
    v = np.array([0.005, -1.0])
    f = m.force(np.zeros(2), v, 1.0)
    level = 2.438e3
    np.testing.assert_allclose(f, level * np.tanh(v / 0.01) + 2110.0 * v, rtol=1e-12)
    np.testing.assert_allclose(f[1], -level - 2110.0, rtol=1e-12)
    with pytest.raises(ConfigError):
        BinghamMRDamper.seed_001(v_smooth=-1.0)


def test_bingham_batch_parameters() -> None:
    m = BinghamMRDamper.from_seed_units(np.array([0.0, -0.226]), 1.0, 0.0, np.array([1.0, 2.0]))
    f = m.force(np.zeros(2), np.array([1.0, 1.0]), np.array([2.0, 2.0]))
    np.testing.assert_allclose(f, [(2.0 + 1.0) * 1e3, (-0.904 + 2.0 + 2.0) * 1e3])
    with pytest.raises(ConfigError):
        m.reset(3)


def test_frequency_dependent_step_response_exact() -> None:
    dt = 1e-3
    m = FrequencyDependentMRDamper.seed_001(dt)
    m.reset(2)
    v = np.array([0.1, -0.05])
    current = np.array([2.0, 1.0])
    n = 200
    forces = np.array([m.step(np.zeros(2), v, current) for _ in range(n)])
    t = np.arange(n) * dt
    coulomb = 1.7e3 * current[None, :] * (1.0 - np.exp(-WC * t))[:, None]
    expected = coulomb * np.sign(v) + 2110.0 * v
    np.testing.assert_allclose(forces, expected, rtol=1e-12, atol=1e-9)


def test_frequency_dependent_matches_scipy_zoh() -> None:
    dt = 5e-4
    sysd = signal.cont2discrete(
        tuple(np.array([[q]]) for q in (-WC, 1.7e3 * WC, 1.0, 0.0)), dt, method="zoh"
    )
    rng = np.random.default_rng(3)
    current = rng.uniform(0.0, 2.0, 300)
    _, y, _ = signal.dlsim((*sysd[:4], dt), current)
    m = FrequencyDependentMRDamper.seed_001(dt)
    m.reset(1)
    got = np.array([m.step(0.0, np.array([1.0]), current[k : k + 1])[0] for k in range(300)])
    np.testing.assert_allclose(got - 2110.0, y[:, 0], rtol=1e-10, atol=1e-8)


def test_frequency_dependent_minus_3_db_at_corner() -> None:
    m = FrequencyDependentMRDamper.seed_001(1e-4)
    h = m.frequency_response(19.35)
    assert 20 * math.log10(abs(h) / 1.7e3) == pytest.approx(-10 * math.log10(2), abs=1e-12)
    assert math.degrees(np.angle(h)) == pytest.approx(-45.0, abs=1e-10)
    # simulated sine current at the corner: steady-state amplitude of the Coulomb part
    dt = 1e-4
    m.reset(1)
    t = np.arange(round(0.6 / dt)) * dt
    current = 1.0 + 0.5 * np.sin(2 * math.pi * 19.35 * t)
    f = np.array([m.step(0.0, np.array([1.0]), current[k : k + 1])[0] for k in range(t.size)])
    coulomb = f - 2110.0
    keep = t >= 0.3
    w = 2 * math.pi * 19.35
    basis = np.column_stack([np.sin(w * t[keep]), np.cos(w * t[keep]), np.ones(keep.sum())])
    coef, *_ = np.linalg.lstsq(basis, coulomb[keep], rcond=None)
    ratio = math.hypot(coef[0], coef[1]) / (0.5 * 1.7e3)
    assert ratio == pytest.approx(1 / math.sqrt(2), rel=2e-3)
    assert coef[2] == pytest.approx(1.7e3, rel=1e-6)


def test_frequency_dependent_errors() -> None:
    with pytest.raises(ConfigError):
        FrequencyDependentMRDamper.seed_001(0.0)
    with pytest.raises(ConfigError):
        FrequencyDependentMRDamper(1e-3, 1.0, -1.0, 0.0)
    with pytest.raises(HybridlabError):
        FrequencyDependentMRDamper.seed_001(1e-3).step(0.0, np.ones(1), np.ones(1))
