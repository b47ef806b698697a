"""The force-controlled servo-hydraulic actuator (003 Eq. 3-5) against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hybridlab.devices.frame import Frame
from hybridlab.devices.specimen import specimen_part
from hybridlab.plants.force_actuator import (
    PSI,
    SPOOL_POINTS,
    ForceActuator,
    ServoHydraulics,
    force_actuator_step,
    no_load_flow,
    reference_flow_curve,
    valve_flow,
)
from hybridlab.plants.transfer_kind import TRANSFERS

H = ServoHydraulics()


def test_reference_set_derived_values():
    assert H.piston_area == pytest.approx(156e3 / (3000 * 6894.757), rel=1e-6)
    assert H.piston_area == pytest.approx(7.54e-3, rel=1e-3)
    # 341 l/min at a 1000 psi drop -> 581 l/min at 20 MPa (sharp-edged orifice, Q ~ sqrt(dP))
    assert H.no_load_flow * 60e3 == pytest.approx(341 * math.sqrt(20e6 / 1000 / PSI), rel=1e-9)
    assert H.no_load_flow * 60e3 == pytest.approx(581, abs=0.5)
    k_f = 1.0 * (10 / 156e3) * 0.1 * H.no_load_flow  # G_p g_lc K_s K_q
    assert H.force_flow_gain == pytest.approx(k_f, rel=1e-12)
    c_nat = H.piston_area / (k_f + 5e-11 / H.piston_area)
    assert H.natural_velocity_damping == pytest.approx(c_nat, rel=1e-12)
    assert c_nat == pytest.approx(110e3, rel=0.01)
    assert H.valve_delay == pytest.approx(2 * 0.8 / (2 * math.pi * 57.5), rel=1e-12)
    assert H.valve_delay == pytest.approx(4.43e-3, abs=5e-6)
    # the oil column 4βA²/V_t against the EFT frame's mass: about 21 Hz
    k_h = 4 * 689e6 * H.piston_area**2 / 1.92e-3
    assert H.hydraulic_stiffness == pytest.approx(k_h, rel=1e-12)
    assert math.sqrt(k_h / 4682) / (2 * math.pi) == pytest.approx(21.0, abs=0.5)


def test_flow_curve_shape_and_interpolation():
    curve = reference_flow_curve()
    assert curve.shape == (21,)
    assert curve[20] == pytest.approx(0.85) and curve[0] == pytest.approx(-0.85)
    assert curve[11] == pytest.approx(0.1) and curve[10] == 0.0
    p = ForceActuator(H, 5e-4, 4682.0).parameters(1)[0]
    for x in np.linspace(-1.0, 1.0, 57):
        want = H.no_load_flow * np.interp(x, SPOOL_POINTS, curve)
        assert no_load_flow(p, x) == pytest.approx(want, rel=1e-12, abs=1e-15)
    # Eq. (5): the load pressure takes flow away in the direction it opposes
    q0 = no_load_flow(p, 0.5)
    assert valve_flow(p, 0.5, 5e6) == pytest.approx(q0 * math.sqrt(1 - 5e6 / 20e6), rel=1e-12)
    assert valve_flow(p, -0.5, 5e6) == pytest.approx(-q0 * math.sqrt(1 + 5e6 / 20e6), rel=1e-12)
    assert valve_flow(p, 0.5, 25e6) == 0.0


def _run(plant: ForceActuator, frame: Frame | None, volts: float, n: int) -> np.ndarray:
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    kind, sp = (-1, np.zeros(1)) if frame is None else specimen_part(frame, 1)
    ss = np.zeros(2)
    truth = np.zeros(7)
    out = np.zeros((n, 7))
    for k in range(n):
        force_actuator_step(k, p, s, kind, sp[0] if frame else sp, ss, np.array([volts]), truth)
        out[k] = truth
    return out


def test_blocked_valve_dc_gain_and_spool_clip():
    plant = ForceActuator(H, 5e-4, mode="blocked")
    out = _run(plant, None, 2.0, 400)
    assert out[-1, 4] == pytest.approx(0.1 * 1.0 * 2.0, rel=1e-6)  # x_v = K_s G_p V
    out = _run(plant, None, 20.0, 400)
    assert np.max(np.abs(out[:, 4])) == 1.0  # the spool stops at 100 %


def test_force_loop_static_gain_on_a_spring():
    frame = Frame(stiffness=1533e3, damping=50e3)
    plant = ForceActuator(H, 5e-4, 4682.0)
    out = _run(plant, frame, 10 * 5e3 / 156e3, 60000)  # 5 kN command, 30 s
    # at rest all valve flow leaks: K_f (F_c - F) sqrt(1 - P_L/P_s) = C_l P_L, P_L = F/A
    a, k_f = H.piston_area, H.force_flow_gain

    def residual(f: float) -> float:
        return k_f * (5e3 - f) * math.sqrt(1 - f / a / H.supply_pressure) - H.leakage * f / a

    f_static = brentq(residual, 0.0, 5e3)
    assert f_static < 0.91 * 5e3  # leakage and Eq. (5) both take some of the force
    assert out[-1, 3] == pytest.approx(f_static, rel=1e-4)
    assert out[-1, 0] == pytest.approx(f_static / 1533e3, rel=1e-4)
