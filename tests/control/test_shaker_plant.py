"""VelocityModeShaker: 000 §4.4.1 Eq. (4.7) with zero-order hold."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.plants.shaker import EQ_4_7_DEN, EQ_4_7_NUM, KINE, VelocityModeShaker

DT = 1e-3


def test_eq_4_7_coefficients_and_static_gain() -> None:
    assert EQ_4_7_NUM == (-4.5632, 551.58, -53913.0, 2.5695e6, -5.7146e7)
    assert EQ_4_7_DEN == (1.0, 56.674, 5578.1, 1.2798e5, 3.8598e6)
    plant = VelocityModeShaker(DT)
    # -14.81 kine/V: 10 V gives 148 kine, the 150 kine limit of 000 Table 5.1.
    assert plant.continuous_response(0.0).real == pytest.approx(-5.7146e7 / 3.8598e6 * KINE)
    assert KINE == 0.01


def test_step_response_equals_continuous_response_at_sample_ends() -> None:
    plant = VelocityModeShaker(DT)
    plant.reset(2)
    n = 800
    volts = np.array([1.0, -2.5])
    v = np.zeros((2, n))
    stroke = np.zeros((2, n))
    for k in range(n):
        v[:, k] = plant.step(volts)
        stroke[:, k] = plant.stroke
    t_end = (np.arange(n) + 1) * DT
    _, s_ref = scipy.signal.step((list(EQ_4_7_NUM), list(EQ_4_7_DEN)), T=np.r_[0.0, t_end])
    np.testing.assert_allclose(v, KINE * np.outer(volts, s_ref[1:]), rtol=1e-7, atol=1e-10)
    # Stroke: trapezoid rule on v_0 = 0 (before the step), v_1, v_2, ...: the exact integral
    # of the step response minus half a sample of the initial feedthrough jump D u, to O(dt^2).
    den_int = [*EQ_4_7_DEN, 0.0]
    _, x_ref = scipy.signal.step((list(EQ_4_7_NUM), den_int), T=np.r_[0.0, t_end])
    jump = 0.5 * DT * EQ_4_7_NUM[0] * KINE * volts
    expected = KINE * np.outer(volts, x_ref[1:]) - jump[:, None]
    # (trapezoid error dt^2/12 [dv/dt] ~ 2e-6 m here; the jump term is 1.1e-4 m at 2.5 V)
    np.testing.assert_allclose(stroke, expected, rtol=0, atol=4e-6)
    np.testing.assert_allclose(plant.acceleration, (v[:, -1] - v[:, -2]) / DT, rtol=1e-12)
    np.testing.assert_allclose(plant.velocity, v[:, -1])


def test_discrete_frequency_response_against_scipy_zoh() -> None:
    plant = VelocityModeShaker(DT)
    numd, dend, _ = scipy.signal.cont2discrete((list(EQ_4_7_NUM), list(EQ_4_7_DEN)), DT, "zoh")
    numd = np.ravel(numd)
    f = np.geomspace(0.05, 400.0, 200)
    z = np.exp(2j * np.pi * f * DT)
    _, h_zoh = scipy.signal.freqz(numd, dend, worN=f, fs=1.0 / DT)
    d = EQ_4_7_NUM[0]
    # u_k -> v_{k+1}: z (H_zoh(z) - D) + D, D the direct feedthrough of Eq. (4.7).
    expected = KINE * (z * (h_zoh - d) + d)
    np.testing.assert_allclose(plant.frequency_response(f), expected, rtol=1e-7)
    # It approaches Eq. (4.7) at low frequency (ZOH: half a sample of extra delay).
    f_low = np.array([0.5, 1.0, 2.0])
    ratio = plant.frequency_response(f_low) / plant.continuous_response(f_low)
    # Sampling at the end of the interval advances the strictly proper part by dt/2 (the
    # feedthrough D = -4.5632 is not advanced), so the ratio is ~exp(+j pi f dt).
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=3e-3)
    np.testing.assert_allclose(np.angle(ratio), np.pi * f_low * DT, atol=2e-3)


def test_state_space_view_steps_like_the_plant() -> None:
    plant = VelocityModeShaker(DT)
    a, b, c, d = plant.state_space()
    assert np.all(d == 0.0)
    plant.reset(1)
    x = np.zeros(a.shape[0])
    for u in np.random.default_rng(5).standard_normal(40):
        np.testing.assert_allclose(c @ x, [plant.velocity[0], plant.stroke[0]], atol=1e-13)
        plant.step(np.array([u]))
        x = a @ x + b[:, 0] * u


def test_bad_plant_parameters() -> None:
    with pytest.raises(ConfigError):
        VelocityModeShaker(0.0)
    with pytest.raises(ConfigError):
        VelocityModeShaker(DT, num=[1.0, 0.0, 0.0], den=[1.0, 1.0])
    plant = VelocityModeShaker(DT)
    plant.reset(2)
    with pytest.raises(ConfigError):
        plant.step(np.zeros(3))
