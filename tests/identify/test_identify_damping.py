"""Damping of the slab, 000 §4.2 Table 4.1 (0.55 Hz, 3.86 %), from closed-form responses."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify import FRF, estimate_frf, half_power_damping, logarithmic_decrement

ZETA = 0.0386  # 000 §4.2 Table 4.1
FN = 0.55  # Hz, 000 §4.2 Table 4.1
MASS = 24.853e3  # kg, 000 §4.2 Table 4.1
WN = 2 * np.pi * FN
WD = WN * np.sqrt(1 - ZETA**2)


def _free_decay(t: np.ndarray, x0: float = 1.0, v0: float = 0.0) -> np.ndarray:
    """Closed-form damped free vibration x(t) from x(0) = x0, v(0) = v0."""
    return np.exp(-ZETA * WN * t) * (
        x0 * np.cos(WD * t) + (v0 + ZETA * WN * x0) / WD * np.sin(WD * t)
    )


@pytest.mark.parametrize("n_cycles", [None, 1, 4])
@pytest.mark.parametrize("dt", [0.005, 0.01, 0.02])
def test_log_decrement_closed_form(n_cycles: int | None, dt: float) -> None:
    t = np.arange(0.0, 30.0, dt)
    zeta, fn = logarithmic_decrement(_free_decay(t), dt, n_cycles=n_cycles)
    assert zeta == pytest.approx(ZETA, rel=1e-4)
    assert fn == pytest.approx(FN, rel=1e-4)


def test_log_decrement_velocity_record_with_noise_batch() -> None:
    """Velocity decay (as measured in 000 §4.2) plus 0.5 % and 1 % white noise."""
    dt = 0.01
    t = np.arange(0.0, 30.0, dt)
    v = np.gradient(_free_decay(t, x0=0.0, v0=0.1), dt)
    rng = np.random.default_rng(2)
    amp = np.max(np.abs(v))
    sig = np.array([0.0, 0.005, 0.005, 0.01, 0.01, 0.01])[:, None] * amp
    records = v[None, :] + sig * rng.standard_normal((6, t.size))
    for n_cycles in (None, 2):
        zeta, fn = logarithmic_decrement(records, dt, n_cycles=n_cycles)
        assert zeta.shape == (6,) and fn.shape == (6,)
        np.testing.assert_allclose(zeta, ZETA, rtol=0.02)
        np.testing.assert_allclose(fn, FN, rtol=0.02)


def test_log_decrement_errors() -> None:
    dt = 0.01
    t = np.arange(0.0, 5.0, dt)
    with pytest.raises(HybridlabError):
        logarithmic_decrement(_free_decay(t), dt, n_cycles=5)  # only ~2 peaks in 5 s
    with pytest.raises(ConfigError):
        logarithmic_decrement(_free_decay(t), -dt)
    with pytest.raises(ConfigError):
        logarithmic_decrement(_free_decay(t), dt, n_cycles=0)


def test_half_power_exact_for_mobility_first_order_otherwise() -> None:
    f = np.linspace(0.3, 0.8, 5001)
    s = 2j * np.pi * f
    receptance = 1.0 / (MASS * (s * s + 2 * ZETA * WN * s + WN**2))
    zeta, fp = half_power_damping(FRF(f, s * receptance))
    assert zeta == pytest.approx(ZETA, rel=1e-4)
    assert fp == pytest.approx(FN, rel=1e-5)
    zb, _ = half_power_damping(FRF(f, np.stack([receptance, s * s * receptance])))
    np.testing.assert_allclose(zb, ZETA, rtol=0.02)
    with pytest.raises(HybridlabError):
        half_power_damping(FRF(f, s * receptance), f_range=(0.3, 0.54))


def test_half_power_on_white_noise_frf_of_the_slab() -> None:
    """Force -> velocity of the slab (Table 4.1), ZOH-sampled, white-noise H1 estimate."""
    dt = 0.02
    k = MASS * WN**2
    c = 2 * ZETA * MASS * WN
    bd, ad, _ = ss.cont2discrete(([1.0, 0.0], [MASS, c, k]), dt, method="zoh")
    rng = np.random.default_rng(7)
    force = rng.standard_normal(2**18)
    vel = ss.lfilter(np.ravel(bd), ad, force)
    frf = estimate_frf(force, vel, dt, nperseg=2**15)
    zeta, fp = half_power_damping(frf, f_range=(0.3, 0.8))
    assert zeta == pytest.approx(ZETA, rel=0.03)
    assert fp == pytest.approx(FN, rel=0.01)
