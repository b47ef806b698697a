"""Semi-active laws: the constraint in every sample (property test), LQR design against an
independent Riccati solution, the inverse models and the driver compensation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal
from scipy.signal import lfilter

from hybridlab.config import prepare
from hybridlab.control.mr_inverse import driver_compensation, inverse_bingham, inverse_gavin
from hybridlab.control.semi_active import dlqr_design, lqr_design, sdof_lqr_model
from hybridlab.devices.mr_damper import BinghamMRDamper, GavinMRDamper
from hybridlab.engine.executor import run_virtual

BASE = {
    "run": {"method": "shake_table_rths", "dt": "2 ms", "integrator": "rk4"},
    "structure": {"type": "base_isolation"},
    "friction": {"force": "2 kN", "alpha": 200},
    "excitation": {"type": "synthetic", "peak": "300 gal", "duration": "4 s", "seed": 3},
}
BINGHAM = {"type": "bingham", "v_smooth": "1 cm/s"}
GAVIN = {"type": "gavin", "parameters": "eq_4_5"}
LAB = [{"type": "numerical"}, {"type": "shake_table", "delay": "0.02 s"}]


def _minimum_force(specimen: dict, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    if specimen["type"] == "bingham":
        return np.abs(BinghamMRDamper.seed_001(v_smooth=0.01).force(x, v, 0.0))
    return np.abs(GavinMRDamper.eq_4_5().force(x, v, 0.0))


def _check_constraint(law: dict, specimen: dict, lab: dict) -> None:
    config = {**BASE, "control_law": law, "specimen": specimen, "lab": lab}
    r = run_virtual(prepare(config, Path.cwd()).method)
    x, v, f = r["table_displacement"], r["table_velocity"], r["damper_force"]
    allowed = (f * v >= 0.0) | (np.abs(f) <= _minimum_force(specimen, x, v) * (1 + 1e-9) + 1e-6)
    assert allowed.all(), f"{law}: {np.count_nonzero(~allowed)} samples outside the constraint"


def _lists(elements: st.SearchStrategy, n: int = 4) -> st.SearchStrategy:
    return st.lists(elements, min_size=n, max_size=n)


PROPERTY = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@PROPERTY
@given(
    kd=_lists(st.floats(-300.0, 300.0)),
    cd=_lists(st.floats(0.0, 100.0)),
    model=st.sampled_from(["gavin", "bingham"]),
    lab=st.sampled_from(LAB),
)
def test_pns_obeys_the_constraint(kd: list, cd: list, model: str, lab: dict) -> None:
    """The Gavin model only with the stroke the law saw (numerical lab): with a delayed
    stroke its pre-yield branch ``tanh(x/d0 + ẋ/v0)`` can oppose the velocity at high
    current — the device's own hysteresis, not the law's choice."""
    if model == "gavin":
        lab = LAB[0]
    law = {
        "type": "pns",
        "inverse": model,
        "stiffness": [f"{k} kN/m" for k in kd],
        "damping": [f"{c} kN*s/m" for c in cd],
    }
    _check_constraint(law, GAVIN if model == "gavin" else BINGHAM, lab)


@PROPERTY
@given(
    weights=_lists(st.floats(0.01, 10.0), 3),
    log_r=_lists(st.floats(-10.0, -6.0)),
    filt=st.booleans(),
    restoring=st.booleans(),
    clipped=st.booleans(),
    lab=st.sampled_from(LAB),
)
def test_lqr_laws_obey_the_constraint(weights, log_r, filt, restoring, clipped, lab) -> None:
    law = {
        "type": "lqr",
        "alpha_d": weights[0],
        "alpha_v": weights[1],
        "alpha_a": weights[2],
        "r": [10.0**e for e in log_r],
        "ground_filter": filt,
        "restoring": restoring,
        "clipped": clipped,
    }
    _check_constraint(law, BINGHAM, lab)


@PROPERTY
@given(
    lam=_lists(st.floats(0.0, 500.0)),
    c_sky=_lists(st.floats(0.0, 50.0)),
    restoring=st.booleans(),
    lab=st.sampled_from(LAB),
)
def test_energy_and_skyhook_obey_the_constraint(lam, c_sky, restoring, lab) -> None:
    energy = {"type": "energy", "coefficient": lam, "restoring": restoring}
    _check_constraint(energy, BINGHAM, lab)
    _check_constraint({"type": "skyhook", "damping": [f"{c} kN*s/m" for c in c_sky]}, BINGHAM, lab)


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(-0.05, 0.05),
    v=st.floats(-0.5, 0.5),
    f=st.floats(-50e3, 50e3),
    i_max=st.floats(0.0, 4.5),
)
def test_inverse_models_deliver_the_demand_or_clip(x, v, f, i_max) -> None:
    gavin = GavinMRDamper.eq_4_5()
    q = np.array([gavin.f0_a, gavin.f0_b, gavin.d0, gavin.v0, gavin.k0, gavin.c0])
    i = inverse_gavin(q, f, x, v, i_max)
    assert 0.0 <= i <= i_max
    if 0.0 < i < i_max:
        assert float(gavin.force(x, v, i)) == pytest.approx(f, rel=1e-9, abs=1e-6)
    bingham = BinghamMRDamper.seed_001()
    qb = np.array([bingham.c2, bingham.c1, bingham.c0, bingham.c_visc])
    ib = inverse_bingham(qb, f, v, i_max)
    assert 0.0 <= ib <= i_max
    if 0.0 < ib < i_max:
        assert float(bingham.force(x, v, ib)) == pytest.approx(f, rel=1e-9, abs=1e-6)
    if f * v <= 0:
        assert ib == 0.0 and i == 0.0


def test_lqr1_gain_against_an_independent_riccati_solution() -> None:
    """The cross-weighted LQR equals the plain one on the transformed system A − B R⁻¹ Nᵀ."""
    m, k, c = 14.863e3, 42.3e3, 1.795e3
    w, r = (1.0, 1.0, 1.0), 1e-8
    g = lqr_design(m, k, c, w, r)
    a, b, cm, d = sdof_lqr_model(m, k, c, None)
    q = np.diag(w)
    qx, rr, n = cm.T @ q @ cm, r + (d.T @ q @ d)[0, 0], cm.T @ q @ d
    a_t = a - b @ n.T / rr
    q_t = qx - n @ n.T / rr
    # iterate the Kleinman–Newton method from a stabilising gain: an independent solver
    kk = np.zeros((1, 2))
    for _ in range(60):
        acl = a_t - b @ kk
        p = _lyap(acl, q_t + kk.T * rr @ kk)
        kk = b.T @ p / rr
    expected = kk + n.T / rr
    assert g[:2] == pytest.approx(expected.ravel(), rel=1e-8)
    assert g[2:] == pytest.approx([0.0, 0.0])
    closed = a - b @ g[:2].reshape(1, 2)
    assert np.all(np.linalg.eigvals(closed).real < 0)


def _lyap(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Solve Aᵀ P + P A + Q = 0 by vectorisation (Kronecker sum)."""
    n = a.shape[0]
    lhs = np.kron(np.eye(n), a.T) + np.kron(a.T, np.eye(n))
    return np.linalg.solve(lhs, -q.reshape(-1)).reshape(n, n)


def test_lqr2_gain_acts_on_the_ground_states_and_stabilises() -> None:
    g = lqr_design(14.863e3, 42.3e3, 1.795e3, (1.0, 1.0, 1.0), 1e-8, ground_filter=(1.0, 0.7))
    a, b, _, _ = sdof_lqr_model(14.863e3, 42.3e3, 1.795e3, (1.0, 0.7))
    assert np.all(np.linalg.eigvals(a - b @ g.reshape(1, 4)).real < 0)
    assert abs(g[3]) > 0  # the filter's acceleration state is fed back


def test_dlqr_against_the_continuous_design_at_a_small_step() -> None:
    a, b, cm, _ = sdof_lqr_model(14.863e3, 42.3e3, 1.795e3, None)
    q = np.diag([1.0, 1.0, 0.0])
    qx = cm.T @ q @ cm
    dt = 1e-4
    ad, bd, *_ = signal.cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), dt)
    gd = dlqr_design(ad, bd, qx * dt, np.array([[1e-8 * dt]]))
    gc = lqr_design(14.863e3, 42.3e3, 1.795e3, (1.0, 1.0, 0.0), 1e-8)
    assert gd.ravel() == pytest.approx(gc[:2], rel=2e-2)


def test_driver_compensation_inverts_the_driver_below_its_roll_off() -> None:
    """Driver ∘ compensation ≈ 1 below the roll-off; its static gain is exactly 1."""
    dt, pole, roll = 1e-3, 11.36, 2 * np.pi * 20
    state = np.zeros(1)
    t = np.arange(0, 4, dt)
    cmd = 1.0 + np.sin(2 * np.pi * 1.0 * t)
    realised, y = np.empty_like(t), 0.0
    a = math.exp(-pole * dt)
    for k, u in enumerate(cmd):
        comp = driver_compensation(u, state, pole, roll, dt)
        y = a * y + (1 - a) * comp
        realised[k] = y
    # a 1 Hz command is realised about 4 ms late; the driver alone lags it by 77 ms
    tail = slice(2000, None)
    lag = np.argmax(np.correlate(realised[tail] - 1, cmd[tail] - 1, "full")) - (t[tail].size - 1)
    assert abs(lag * dt) < 0.008
    plain = lfilter([1 - a], [1, -a], cmd)
    lag = np.argmax(np.correlate(plain[tail] - 1, cmd[tail] - 1, "full")) - (t[tail].size - 1)
    assert abs(lag * dt) > 0.07
    assert np.ptp(realised[tail]) == pytest.approx(np.ptp(cmd[tail]), rel=0.03)
    state[:] = 0.0
    for _ in range(5000):
        out = driver_compensation(2.0, state, pole, roll, dt)
    assert out == pytest.approx(2.0, rel=1e-9)
