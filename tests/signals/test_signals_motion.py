"""GroundMotion: validation, properties and the derived-motion operations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.signals import GroundMotion, resample


def _ramp(n: int = 51, dt: float = 0.02) -> GroundMotion:
    """a(t) = 1 + 3 t (m/s²): linear, so linear interpolation reproduces it exactly."""
    t = np.arange(n) * dt
    return GroundMotion(dt, 1.0 + 3.0 * t, "ramp")


def test_properties_follow_the_sampling_grid() -> None:
    motion = GroundMotion(0.01, np.array([0.0, -2.0, 1.5, 0.5]), "x")
    assert motion.n == 4
    assert motion.duration == pytest.approx(0.03)
    np.testing.assert_allclose(motion.time, [0.0, 0.01, 0.02, 0.03])
    assert motion.peak == 2.0
    assert motion.time_of_peak == pytest.approx(0.01)
    assert motion.name == "x"


def test_motion_is_immutable_and_copies_its_input() -> None:
    data = np.array([1.0, 2.0, 3.0])
    motion = GroundMotion(0.1, data)
    data[0] = 99.0
    assert motion.acceleration[0] == 1.0
    with pytest.raises(ValueError):
        motion.acceleration[0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        motion.dt = 0.2  # type: ignore[misc]


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf"), True, "0.01"])
def test_invalid_dt_is_rejected(dt: object) -> None:
    with pytest.raises(ConfigError, match="dt"):
        GroundMotion(dt, np.ones(3))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "acc",
    [np.ones((2, 3)), np.array([]), np.array([1.0, np.nan]), np.array([np.inf]), 3.0, "abc"],
)
def test_invalid_acceleration_is_rejected(acc: object) -> None:
    with pytest.raises(ConfigError, match="acceleration"):
        GroundMotion(0.01, acc)  # type: ignore[arg-type]


def test_scaling() -> None:
    motion = GroundMotion(0.01, np.array([0.5, -2.0, 1.0]), "m")
    np.testing.assert_allclose(motion.scaled(3.0).acceleration, [1.5, -6.0, 3.0])
    scaled = motion.scaled_to_peak(0.3)
    np.testing.assert_allclose(scaled.acceleration, [0.075, -0.3, 0.15])
    assert scaled.peak == pytest.approx(0.3, rel=1e-15)
    assert scaled.name == "m" and scaled.dt == 0.01
    with pytest.raises(ConfigError):
        motion.scaled_to_peak(0.0)
    with pytest.raises(ConfigError):
        motion.scaled(float("nan"))
    with pytest.raises(HybridlabError, match="zero"):
        GroundMotion(0.01, np.zeros(4)).scaled_to_peak(1.0)


def test_resampled_is_exact_for_a_linear_signal_and_rounds_the_end_down() -> None:
    motion = _ramp(n=51, dt=0.02)  # ends at 1.0 s
    finer = motion.resampled(0.005)
    assert finer.n == 201
    np.testing.assert_allclose(finer.acceleration, 1.0 + 3.0 * finer.time, rtol=1e-13)
    coarser = motion.resampled(0.03)  # 1.0 / 0.03 = 33.3 -> last sample at 0.99 s
    assert coarser.n == 34
    assert coarser.duration == pytest.approx(0.99)
    np.testing.assert_allclose(coarser.acceleration, 1.0 + 3.0 * coarser.time, rtol=1e-13)
    # processing.resample is the same operation
    np.testing.assert_array_equal(resample(motion, 0.03).acceleration, coarser.acceleration)


def test_resampled_interpolates_linearly_between_samples() -> None:
    motion = GroundMotion(1.0, np.array([0.0, 2.0, -2.0]))
    half = motion.resampled(0.5)
    np.testing.assert_allclose(half.acceleration, [0.0, 1.0, 2.0, 0.0, -2.0])


def test_truncated_and_padded() -> None:
    motion = _ramp(n=51, dt=0.02)
    short = motion.truncated(0.5)
    assert short.n == 26 and short.duration == pytest.approx(0.5)
    np.testing.assert_array_equal(short.acceleration, motion.acceleration[:26])
    assert motion.truncated(5.0).n == motion.n
    longer = motion.padded(motion.duration + 5.0)
    assert longer.n == 51 + 250
    assert longer.duration == pytest.approx(6.0)
    np.testing.assert_array_equal(longer.acceleration[:51], motion.acceleration)
    assert np.all(longer.acceleration[51:] == 0.0)
    with pytest.raises(ConfigError, match="duration"):
        motion.padded(0.5)
    with pytest.raises(ConfigError):
        motion.truncated(-1.0)
