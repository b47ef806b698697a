"""Baseline correction, trapezoid integration and Arias intensity against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.errors import ConfigError
from hybridlab.signals import (
    GroundMotion,
    arias_intensity,
    baseline_correct,
    cumulative_displacement,
    cumulative_velocity,
)
from hybridlab.units import G_STANDARD


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_baseline_removes_a_polynomial_of_its_order(order: int) -> None:
    t = np.arange(1001) * 0.01
    trend = sum((0.3 * (k + 1)) * (t / 10.0) ** k for k in range(order + 1))
    corrected = baseline_correct(GroundMotion(0.01, trend), order=order)
    np.testing.assert_allclose(corrected.acceleration, 0.0, atol=1e-11)


def test_baseline_residual_is_orthogonal_to_the_fitted_powers() -> None:
    t = np.arange(2001) * 0.005
    signal = np.sin(2.0 * np.pi * 1.3 * t) + 0.05 + 0.02 * t
    corrected = baseline_correct(GroundMotion(0.005, signal, "s"), order=1).acceleration
    # least-squares normal equations: residual ⟂ 1 and ⟂ t
    assert abs(np.sum(corrected)) < 1e-9 * corrected.size
    assert abs(np.sum(corrected * t)) < 1e-9 * corrected.size
    # the removed part is linear in t
    removed = signal - corrected
    np.testing.assert_allclose(np.diff(removed, 2), 0.0, atol=1e-12)


def test_baseline_rejects_bad_order() -> None:
    motion = GroundMotion(0.01, np.ones(3))
    with pytest.raises(ConfigError, match="order"):
        baseline_correct(motion, order=-1)
    with pytest.raises(ConfigError, match="order"):
        baseline_correct(motion, order=3)


def test_trapezoid_integration_is_exact_for_a_constant_acceleration() -> None:
    c, dt = 0.7, 0.01
    motion = GroundMotion(dt, np.full(501, c))
    t = motion.time
    np.testing.assert_allclose(cumulative_velocity(motion), c * t, rtol=1e-13, atol=1e-15)
    # trapezoid of the linear velocity is exact as well: c t² / 2
    np.testing.assert_allclose(
        cumulative_displacement(motion), 0.5 * c * t**2, rtol=1e-12, atol=1e-15
    )


def test_integration_of_a_cosine_matches_the_closed_form() -> None:
    w, dt = 2.0 * np.pi * 1.5, 0.001
    t = np.arange(4001) * dt
    motion = GroundMotion(dt, np.cos(w * t))
    np.testing.assert_allclose(cumulative_velocity(motion), np.sin(w * t) / w, atol=1e-6)
    np.testing.assert_allclose(
        cumulative_displacement(motion), (1.0 - np.cos(w * t)) / w**2, atol=1e-6
    )


def test_integration_accepts_a_batch_of_arrays() -> None:
    dt = 0.02
    batch = np.vstack([np.full(11, 1.0), np.full(11, -2.0)])
    velocity = cumulative_velocity(batch, dt=dt)
    assert velocity.shape == (2, 11)
    np.testing.assert_allclose(velocity[:, -1], [0.2, -0.4])
    with pytest.raises(ConfigError, match="dt"):
        cumulative_velocity(batch)


def test_arias_intensity_of_a_sine() -> None:
    amplitude, f, dt = 2.0, 2.0, 0.001
    t = np.arange(5001) * dt  # 5 s, 10 full cycles
    motion = GroundMotion(dt, amplitude * np.sin(2.0 * np.pi * f * t))
    expected = math.pi / (2.0 * G_STANDARD) * amplitude**2 * 5.0 / 2.0
    assert arias_intensity(motion) == pytest.approx(expected, rel=1e-10)
    running = arias_intensity(motion, cumulative=True)
    assert isinstance(running, np.ndarray) and running.shape == (5001,)
    assert running[2500] == pytest.approx(expected / 2.0, rel=1e-10)
    assert np.all(np.diff(running) >= 0.0)
    batch = arias_intensity(np.vstack([motion.acceleration, 2.0 * motion.acceleration]), dt=dt)
    np.testing.assert_allclose(batch, [expected, 4.0 * expected], rtol=1e-10)
