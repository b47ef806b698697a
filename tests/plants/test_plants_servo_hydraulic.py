"""Servo-hydraulic actuators: the benchmark's transfer function, the nonlinear form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from hybridlab.analysis.rths import equivalent_delay
from hybridlab.devices.specimen import SPECIMENS
from hybridlab.plants.servo_hydraulic import (
    NonlinearServoHydraulicActuator,
    ServoHydraulicActuator,
    servo_hydraulic_step,
)
from hybridlab.plants.transfer_kind import TRANSFERS

DT = 1 / 4096
KE, ME = 1.19e6, 29.13
CE = 2 * 0.0097 * math.sqrt(KE * ME)
SPECIMEN = np.array([KE, CE])


def drive(
    plant: ServoHydraulicActuator | NonlinearServoHydraulicActuator, u: np.ndarray
) -> np.ndarray:
    """Piston displacement and force at the end of each sample of the command ``u``."""
    p = plant.parameters(1)[0]
    s = np.zeros(TRANSFERS.of(plant).state_of(plant))
    truth = np.zeros(3)
    out = np.empty((u.size, 3))
    command = np.zeros(1)
    for k, value in enumerate(u):
        command[0] = value
        servo_hydraulic_step(
            plant.kind, p, s, SPECIMENS.code("kelvin_voigt"), SPECIMEN, np.zeros(1), command, truth
        )
        out[k] = truth
    return out


def response(
    plant: ServoHydraulicActuator | NonlinearServoHydraulicActuator, f: float, amp: float
) -> complex:
    """Complex gain ``x/u`` at ``f`` (Hz) from the last 4 whole periods of a sine."""
    periods = 8
    n = round(periods / f / DT)
    t = np.arange(n) * DT
    x = drive(plant, amp * np.sin(2 * math.pi * f * t))[:, 0]
    tail = slice(n // 2, n)
    # the reading after sample k is x(t_{k+1})
    basis = np.exp(1j * 2 * math.pi * f * (t[tail] + DT))
    return 2 * np.mean(x[tail] * np.conj(basis)) / (amp * -1j)


def test_transfer_function_dc_gain_and_delay_at_1_hz() -> None:
    num, den = ServoHydraulicActuator(DT).transfer_function(KE, CE)
    assert np.polyval(num, 0.0) / np.polyval(den, 0.0) == pytest.approx(1.0075, rel=1e-4)
    assert equivalent_delay(num, den, 1.0) == pytest.approx(0.025, rel=0.01)


@pytest.mark.parametrize("f", [1.0, 3.0, 8.0])
def test_simulated_frequency_response_matches_the_benchmark_transfer_function(f: float) -> None:
    plant = ServoHydraulicActuator(DT)
    num, den = plant.transfer_function(KE, CE)
    g = response(plant, f, 1e-3)
    s = 2j * math.pi * f
    exact = np.polyval(num, s) / np.polyval(den, s)
    zoh = scipy.signal.cont2discrete((num, den), DT, method="zoh")
    _, h = scipy.signal.freqz(zoh[0].ravel(), zoh[1], worN=[2 * math.pi * f * DT])
    assert abs(g / h[0] - 1) < 1e-3  # the ZOH-sampled benchmark plant (scipy)
    # against the continuous benchmark TF: gain and delay within 1 % (the hold adds dt/2)
    assert abs(g) == pytest.approx(abs(exact), rel=0.01)
    delay = -np.angle(g) / (2 * math.pi * f)
    assert delay == pytest.approx(-np.angle(exact) / (2 * math.pi * f), rel=0.01)


def test_step_settles_at_the_dc_gain() -> None:
    x = drive(ServoHydraulicActuator(DT), np.full(4096 * 3, 1e-3))[:, 0]
    assert x[-1] == pytest.approx(1.0075e-3, rel=1e-3)


def test_nonlinear_form_at_small_load_is_the_linear_form() -> None:
    linear = ServoHydraulicActuator(DT)
    nonlinear = NonlinearServoHydraulicActuator.equivalent_to(linear, substeps=2)
    for f in (1.0, 5.0):
        assert response(nonlinear, f, 1e-4) == pytest.approx(response(linear, f, 1e-4), rel=0.01)


def test_nonlinear_force_is_bounded_by_the_supply_pressure() -> None:
    """003 Eq. (5): the flow into the loaded chamber stops as ``P_L → P_s``, so a command
    far beyond the stroke the spring allows settles at ``A P_s`` (the oil column's
    compliance lets it overshoot a little on the way)."""
    plant = NonlinearServoHydraulicActuator.equivalent_to(ServoHydraulicActuator(DT))
    area, ps = float(plant.area), float(plant.supply_pressure)
    command = np.full(4096 * 2, 0.025)  # 25 mm against 1.19 MN/m: 30 kN if linear
    force = drive(plant, command)[:, 2]
    assert np.max(force) < 1.1 * area * ps
    assert 0.95 * area * ps < force[-1] < area * ps
    assert abs(force[-1] - force[-2]) < 1e-6 * force[-1]  # at rest, no sample-rate cycle
    linear = drive(ServoHydraulicActuator(DT), command)[:, 2]
    assert linear[-1] > 1.3 * area * ps  # the linear form knows no such bound


def test_nonlinear_defaults_are_the_benchmark_equivalent() -> None:
    default = NonlinearServoHydraulicActuator(DT).parameters(1)[0]
    equivalent = NonlinearServoHydraulicActuator.equivalent_to(ServoHydraulicActuator(DT))
    assert np.allclose(default, equivalent.parameters(1)[0], rtol=1e-4, atol=0.0)
