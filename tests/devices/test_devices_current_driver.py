"""FirstOrderCurrentDriver: 000 §6.5.2 Eq. (6.18)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hybridlab.devices import FirstOrderCurrentDriver
from hybridlab.errors import ConfigError, HybridlabError


def test_step_response_exact_at_samples_and_63_percent() -> None:
    dt = 1.0 / (11.36 * 100)  # sample 100 is at t = 1/11.36 s
    drv = FirstOrderCurrentDriver.eq_6_18(dt)
    drv.reset(3)
    n = 400
    y = np.array([drv.step(np.ones(3)) for _ in range(n)])
    t = np.arange(n) * dt
    np.testing.assert_allclose(y, np.repeat((1 - np.exp(-11.36 * t))[:, None], 3, 1), atol=1e-14)
    assert y[100, 0] == pytest.approx(1 - math.exp(-1), abs=1e-13)
    assert 0.632 < y[100, 0] < 0.633


def test_matches_scipy_zoh_random_command() -> None:
    dt = 1e-3
    sysd = signal.cont2discrete(
        tuple(np.array([[q]]) for q in (-11.36, 11.36, 1.0, 0.0)), dt, method="zoh"
    )
    u = np.random.default_rng(1).uniform(0.0, 2.0, 500)
    _, ref, _ = signal.dlsim((*sysd[:4], dt), u)
    drv = FirstOrderCurrentDriver(dt)
    drv.reset(1)
    got = np.array([drv.step(u[k : k + 1])[0] for k in range(u.size)])
    np.testing.assert_allclose(got, ref[:, 0], rtol=1e-11, atol=1e-13)


def test_batch_poles_and_time_constant() -> None:
    dt = 1e-3
    poles = np.array([5.0, 11.36, 40.0])
    drv = FirstOrderCurrentDriver(dt, time_constant=1.0 / poles)
    np.testing.assert_allclose(drv.pole, poles)
    drv.reset(3, initial_current=0.5)
    y = np.array([drv.step(2.0) for _ in range(50)])
    t = np.arange(50) * dt
    np.testing.assert_allclose(y, 2.0 - 1.5 * np.exp(-np.outer(t, poles)), rtol=1e-12)
    with pytest.raises(ConfigError):
        drv.reset(2)


def test_frequency_response() -> None:
    drv = FirstOrderCurrentDriver(1e-3)
    h = drv.frequency_response(np.array([0.0, 11.36 / (2 * math.pi)]))
    np.testing.assert_allclose(abs(h), [1.0, 1 / math.sqrt(2)], rtol=1e-14)
    assert math.degrees(np.angle(h[1])) == pytest.approx(-45.0, abs=1e-10)
    f = np.array([0.1, 1.0, 10.0])
    _, hd = signal.freqz(
        [0.0, 1 - math.exp(-11.36e-3)], [1.0, -math.exp(-11.36e-3)], worN=f, fs=1e3
    )
    np.testing.assert_allclose(drv.frequency_response(f, discrete=True), hd, rtol=1e-12)


def test_errors() -> None:
    with pytest.raises(ConfigError):
        FirstOrderCurrentDriver(-1e-3)
    with pytest.raises(ConfigError):
        FirstOrderCurrentDriver(1e-3, 11.36, time_constant=0.1)
    with pytest.raises(ConfigError):
        FirstOrderCurrentDriver(1e-3, 0.0)
    with pytest.raises(HybridlabError):
        FirstOrderCurrentDriver(1e-3).step(np.ones(2))
