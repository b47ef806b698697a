"""The multi-input, multi-output plant: the maRTHS 2 × 2 plant, its stepping and sensors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.parts import NONE
from hybridlab.plants.mimo import MimoPlant, marths_plant, marths_roots, mimo_step
from hybridlab.plants.multi_axial_config_types import trial_scales
from hybridlab.plants.sensors import standard_normal
from hybridlab.plants.transfer_kind import TRANSFERS

DT = 1.0 / 1024
NOTHING = np.zeros(1)  # no specimen: its parameters and state
TWO_PI = 2 * math.pi
P = TWO_PI * (-50 + 63j)


def stated(s: np.ndarray) -> np.ndarray:
    """The four transfer functions as marths.md "Control plant" writes them, (len(s), 2, 2)."""
    pair = (s - P) * (s - np.conj(P))
    den1 = (s + TWO_PI * 2.65) * (s + TWO_PI * 40) * pair
    den2 = (s + TWO_PI * 3.5) * (s + TWO_PI * 18.5) * pair
    h11 = 2165.2 * (s + TWO_PI * 120) * (s + TWO_PI * 90) / den1
    h21 = 349.95 * (s + TWO_PI * 120) * (s + TWO_PI * 90) / den1
    h12 = 4.5394e6 * (s + TWO_PI * 3) / den2
    h22 = 1.9238e7 * (s + TWO_PI * 5) / den2
    return np.stack([np.stack([h11, h12], -1), np.stack([h21, h22], -1)], -2)


def test_the_dc_gains_are_the_definitions() -> None:
    dc = marths_plant(DT).frequency_response(np.array([0.0]))[0].real
    np.testing.assert_allclose(dc, [[0.8638, 0.1311], [0.1396, 0.9258]], rtol=0, atol=1e-3)


def test_the_frequency_response_is_the_stated_zeros_poles_and_gains() -> None:
    s = 1j * TWO_PI * np.logspace(-2, 2.7, 60)
    h = marths_plant(DT).frequency_response(s)
    expected = stated(s)
    np.testing.assert_allclose(h, expected, rtol=1e-9, atol=0)


def test_the_sample_map_is_rk4_with_the_command_held() -> None:
    plant = marths_plant(DT)
    rng = np.random.default_rng(3)
    z = rng.standard_normal(8) * 1e-3
    u = np.array([2e-3, -1e-3])

    def f(x: np.ndarray) -> np.ndarray:
        return plant.a @ x + plant.b @ u

    k1 = f(z)
    k2 = f(z + DT / 2 * k1)
    k3 = f(z + DT / 2 * k2)
    k4 = f(z + DT * k3)
    expected = z + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    s[:8] = z
    truth = np.zeros(6)
    mimo_step(0, p, s, NONE, NOTHING, NOTHING, u, truth)
    np.testing.assert_allclose(s[:8], expected, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(truth[:2], plant.c @ expected, rtol=1e-12)


def test_both_sensors_read_the_same_noise_with_the_package_seeds() -> None:
    sigma = math.sqrt(1.5e-7 / DT) * 1e-3  # the power 1.5e-7 mm²·s → 0.0124 mm
    assert sigma == pytest.approx(1.2394e-5, rel=1e-4)
    plant = marths_plant(DT, noise=(sigma, sigma), seeds=(123, 123))
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    truth = np.zeros(6)
    reads = []
    for k in range(400):
        mimo_step(k, p, s, NONE, NOTHING, NOTHING, np.zeros(2), truth)
        reads.append(truth[2:4].copy())
    reads = np.array(reads)
    np.testing.assert_array_equal(reads[:, 0], reads[:, 1])
    expected = sigma * np.array([standard_normal(123, k + 1) for k in range(400)])
    np.testing.assert_allclose(reads[:, 0], expected, rtol=1e-15)
    other = marths_plant(DT, noise=(sigma, sigma), seeds=(123, 124))
    s[:] = 0.0
    mimo_step(0, other.parameters(1)[0], s, NONE, NOTHING, NOTHING, np.zeros(2), truth)
    assert truth[2] != truth[3]


def test_the_command_voltage_is_the_packages_map() -> None:
    plant = marths_plant(DT)
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    truth = np.zeros(6)
    u = np.array([3e-3, -2e-3])  # 3 mm, −2 mm
    mimo_step(0, p, s, NONE, NOTHING, NOTHING, u, truth)
    expected = [3.0 / 1.053 / 7.4921 - 0.0092 / 7.4921, -2.0 / 1.055 / 7.3907 + 0.0059 / 7.3907]
    np.testing.assert_allclose(truth[4:6], expected, rtol=1e-13)


def test_ideal_actuators_follow_the_command_one_sample_late() -> None:
    plant = MimoPlant(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), DT, d=np.eye(3))
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    truth = np.zeros(9)
    u = np.array([1.0, -2.0, 3.0])
    mimo_step(0, p, s, NONE, NOTHING, NOTHING, u, truth)
    np.testing.assert_array_equal(truth[:3], u)


def test_a_perturbed_trial_scales_each_root_and_keeps_the_dc_gain() -> None:
    scales = trial_scales(5, 2023)
    z = np.random.default_rng([2023, 5]).standard_normal(9)
    sig = np.array([0.055, 0.055, 0.06, 0.06, 0.05, 0.03, 0.03, 0.03, 0.03])
    np.testing.assert_allclose(scales, 1 + sig * z, rtol=1e-15)
    roots = marths_roots(scales)
    np.testing.assert_allclose(
        roots["11"][0], [-TWO_PI * 120 * scales[0], -TWO_PI * 90 * scales[1]], rtol=1e-15
    )
    np.testing.assert_allclose(roots["22"][1][-2], P * scales[4], rtol=1e-15)
    nominal = marths_plant(DT).frequency_response(np.array([0.0]))[0]
    perturbed = marths_plant(DT, scales).frequency_response(np.array([0.0]))[0]
    np.testing.assert_allclose(abs(perturbed), abs(nominal), rtol=1e-12)
    high = 1j * TWO_PI * np.array([30.0])
    shift = abs(
        marths_plant(DT, scales).frequency_response(high)
        - marths_plant(DT).frequency_response(high)
    )
    assert shift.max() > 1e-3  # a different plant away from DC
    np.testing.assert_array_equal(trial_scales(0, 2023), np.ones(9))
