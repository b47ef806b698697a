"""The nonlinear servo-valve's orifice flow in the middle of its curve (003 Eq. (5))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.devices.specimen import SPECIMENS
from hybridlab.plants.servo_hydraulic import NonlinearServoHydraulicActuator, _derivative


@pytest.mark.parametrize(
    ("spool", "load", "root"),
    [(1e-4, 0.5, math.sqrt(0.5)), (-1e-4, -0.5, math.sqrt(0.5)), (-1e-4, 0.5, math.sqrt(1.5)),
     (2e-4, 0.8, math.sqrt(0.2))],
)  # fmt: skip
def test_the_oil_column_sees_the_square_root_orifice_flow(
    spool: float, load: float, root: float
) -> None:
    """``Ṗ_L = (4β_e/V_t)(K_v x_v √(1 − sgn(x_v) P_L/P_s) − A ẋ − C_l P_L)`` at
    ``P_L = load·P_s`` with the piston at rest: at ``P_s/2`` the root is 0.71, where a
    linear orifice law would give 0.5."""
    act = NonlinearServoHydraulicActuator(dt=1e-4)
    p = act.parameters(1)[0]
    ps = act.supply_pressure
    z = np.array([spool, 0.0, load * ps, 0.0, 0.0])
    dz = np.zeros(5)
    _derivative(1, p, z, 0.0, SPECIMENS.code("linear_spring"), np.array([1e5]), np.zeros(1), dz)
    oil = 4.0 * act.bulk_modulus / act.volume
    expected = oil * (act.flow_gain * spool * root - act.leakage * load * ps)
    assert dz[2] == pytest.approx(expected, rel=1e-9)
