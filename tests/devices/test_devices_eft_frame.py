"""Fluid dampers, Coulomb friction, hysteretic columns and the EFT frame."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hybridlab.devices.fluid_dampers import ShockAbsorber, TaylorDamper
from hybridlab.devices.frame import Frame, frame_force
from hybridlab.devices.friction import CoulombFriction
from hybridlab.devices.hysteretic import Bilinear, BoucWen, hysteresis_loop
from hybridlab.devices.specimen import specimen_force, specimen_part


def test_power_law_dampers_and_friction():
    v = np.array([-0.4, -0.1, 0.0, 0.2])
    assert np.allclose(TaylorDamper(5e3, 0.5).force(0, v), 5e3 * np.abs(v) ** 0.5 * np.sign(v))
    sa = ShockAbsorber(1e3, 3e3, 1.0).force(0, v)
    assert np.allclose(sa, [-1200.0, -300.0, 0.0, 200.0])
    assert np.allclose(CoulombFriction(35.6).force(0, np.array([-1.0, 1.0])), [-35.6, 35.6])
    for model, x, vel in ((TaylorDamper(5e3, 0.5), 0.0, -0.3), (ShockAbsorber(1e3, 3e3), 0, -0.2)):
        kind, p = specimen_part(model, 1)
        assert specimen_force(kind, p[0], np.zeros(2), x, vel, 0.0) == pytest.approx(
            float(model.force(x, np.array([vel]))[0])
        )


def test_opposed_shock_absorbers_are_symmetric():
    frame = Frame(0.0, shock_c_positive=1e3, shock_c_negative=3e3, shock_forward=1,
                  shock_reversed=1)  # fmt: skip
    p = frame.parameters()
    s = np.zeros(2)
    assert frame_force(p, s, 0.0, 0.1) == pytest.approx(400.0)
    assert frame_force(p, s, 0.0, -0.1) == pytest.approx(-400.0)
    assert frame.linear_damping() == pytest.approx(4e3)


def test_bilinear_loop_closed_form():
    k, xy, a = 1.5e6, 0.019, 0.05
    x = np.concatenate([np.linspace(0, 0.04, 401), np.linspace(0.04, -0.04, 801)])
    f = hysteresis_loop(Bilinear(k, xy, a), x)
    fy = (1 - a) * k * xy
    assert f[100] == pytest.approx(k * 0.01)  # elastic
    assert f[400] == pytest.approx(a * k * 0.04 + fy)  # on the upper bound
    # unloading from 0.04 elastic over 2(1-a) x_y, then the lower bound
    assert f[-1] == pytest.approx(a * k * -0.04 - fy)
    assert f[401 + 10] == pytest.approx(f[400] - k * 0.001, rel=1e-9)


def test_bouc_wen_against_scipy():
    bw = BoucWen(1.5e6, 0.019, 0.02, a=1.0, beta=0.5, gamma=0.5, n=2.0)
    t = np.linspace(0, 2, 4001)
    x = 0.04 * np.sin(2 * np.pi * t)
    f = hysteresis_loop(bw, x)

    def dz(tt, z):
        xd = 0.04 * 2 * np.pi * np.cos(2 * np.pi * tt)
        return xd / 0.019 * (1 - abs(z[0]) ** 2 * (0.5 * np.sign(xd * z[0]) + 0.5))

    z = solve_ivp(dz, (0, 2), [0.0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=1e-3).y[0]
    ref = 0.02 * 1.5e6 * x + 0.98 * 1.5e6 * 0.019 * z
    assert np.max(np.abs(f - ref)) < 2e-3 * np.max(np.abs(ref))
    assert np.max(np.abs(f)) < 1.5e6 * 0.019 * 1.1  # saturates near the yield force


def test_hysteretic_specimen_keeps_its_state_in_a_virtual_lab(tmp_path):
    """A Bouc–Wen specimen behind the ideal actuator of an RTHS: the recorded force along
    the recorded stroke is the model's loop (the lab keeps the specimen's state)."""
    from hybridlab.config import load_test
    from hybridlab.engine.executor import run_virtual

    path = tmp_path / "bw.toml"
    path.write_text("""
[run]
method = "rths"
dt = "1 ms"
[structure]
type = "sdof"
mass = "5 t"
frequency = "1 Hz"
damping_ratio = "2 %"
[excitation]
type = "sine"
amplitude = "300 gal"
frequency = "1 Hz"
duration = "4 s"
[specimen]
type = "bouc_wen"
stiffness = "200 kN/m"
yield_displacement = "10 mm"
[lab]
type = "actuator"
""")
    r = run_virtual(load_test(path).method)
    x = r.signals["actuator_displacement"][0]
    f = r.signals["specimen_force"][0]
    # the ideal actuator reads the force before it commits the sample (its contract), so
    # the hysteretic variable is the one of the sample before
    z = (hysteresis_loop(BoucWen(200e3, 0.01, 0.02), x) - 0.02 * 200e3 * x) / (0.98 * 2e3)
    ref = 0.02 * 200e3 * x + 0.98 * 200e3 * 0.01 * np.concatenate(([0.0], z[:-1]))
    assert np.max(np.abs(x)) > 0.02  # well beyond yield
    assert np.max(np.abs(f - ref)) < 1e-9 * np.max(np.abs(ref))
