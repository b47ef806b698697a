"""003's velocity-feedback compensation block (Fig. 2(b))."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ss

from hybridlab.control.velocity_feedback import (
    VelocityFeedbackCompensation,
    inverse_flow,
    lead_coefficients,
    velocity_feedback_step,
)
from hybridlab.plants.force_actuator import ForceActuator, ServoHydraulics, no_load_flow

H = ServoHydraulics()


def test_lead_is_tustin_of_the_continuous_lead():
    t, a, dt = 5e-3 / 0.9, 0.1, 5e-4
    b, d = ss.bilinear([t, 1.0], [a * t, 1.0], fs=1 / dt)
    b0, b1, a1 = lead_coefficients(t, a, dt)
    assert np.allclose([b0, b1], b / d[0]) and a1 == pytest.approx(d[1] / d[0])


def test_inverse_flow_inverts_the_curve():
    comp = VelocityFeedbackCompensation(H, 5e-4)
    p = comp.parameters(1)[0]
    plant = ForceActuator(H, 5e-4, 4682.0).parameters(1)[0]
    for x in np.linspace(-0.99, 0.99, 41):
        assert inverse_flow(p, no_load_flow(plant, x)) == pytest.approx(x, abs=1e-12)
    assert inverse_flow(p, 2 * H.no_load_flow) == 1.0


def test_steady_compensation_voltage():
    """At a constant velocity the lead's gain is 1: V = x_r/(K_s G_p), x_r from the curve
    (with 1 + ε and the load-pressure correction)."""
    v, force, eps = 0.05, 8e3, 0.02
    comp = VelocityFeedbackCompensation(H, 5e-4, epsilon=eps)
    p = comp.parameters(1)[0]
    s = np.zeros(2)
    for _ in range(2000):
        out = velocity_feedback_step(p, s, v, 0.1, force)
    q = H.piston_area * v / math.sqrt(1 - force / H.piston_area / H.supply_pressure)
    x_r = q * (1 + eps) / H.flow_gain  # within the linear first segment
    assert x_r < 0.1
    assert out == pytest.approx(x_r / (H.valve_gain * H.p_gain), rel=1e-9)
    lin = VelocityFeedbackCompensation(H, 5e-4, mode="linear").parameters(1)[0]
    s[:] = 0
    for _ in range(2000):
        out = velocity_feedback_step(lin, s, v, 0.1, force)
    assert out == pytest.approx(H.piston_area * v / H.flow_gain / 0.1, rel=1e-9)


def test_frequency_response_matches_the_step():
    comp = VelocityFeedbackCompensation(H, 5e-4, mode="linear")
    p = comp.parameters(1)[0]
    s = np.zeros(2)
    f, dt, n = 7.0, 5e-4, 4000
    v = 0.01 * np.sin(2 * np.pi * f * dt * np.arange(n))
    y = np.array([velocity_feedback_step(p, s, vk, 0.0, 0.0) for vk in v])
    t = dt * np.arange(n)
    basis = np.stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)], axis=1)[n // 2 :]
    a, b = np.linalg.lstsq(basis, y[n // 2 :], rcond=None)[0]
    got = (a + 1j * b) / 0.01
    assert got == pytest.approx(comp.frequency_response(np.array([f]))[0], rel=1e-6)
