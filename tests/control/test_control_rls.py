"""The RLS adaptive compensator of the maRTHS sample controller, against the equations.

The reference is a direct numpy transcription of marths.md "Sample controller" written
here: the Butterworth filter in direct form I, the algebraic loop as a 2 × 2 linear
system in ``(u, u_f)``, the loop in millimetres as the package runs it.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.control.compensation import compensator_step
from hybridlab.control.rls import MARTHS_P0, MARTHS_THETA0, RLSInverse
from hybridlab.errors import ConfigError

DT = 1.0 / 1024


def transcription(theta0, p0, targets_mm, measured_mm, dt=DT):
    """The commands (mm) and the θ of each tick, from the update equations."""
    b, a = scipy.signal.butter(4, 20 / (0.5 / dt))  # MATLAB butter(4, 20/(fs/2))
    xf = scipy.signal.lfilter(b, a, measured_mm)
    theta = np.array(theta0, float)
    p = np.array(p0, float)
    u_hist, uf_hist, out, thetas = [], [], [], []
    for k in range(len(targets_mm)):
        x = np.array([xf[k - i] if k - i >= 0 else 0.0 for i in range(4)])
        t = np.array([targets_mm[k - i] if k - i >= 0 else 0.0 for i in range(4)])
        phi = p @ x / (1.0 + x @ p @ x)
        p = p - np.outer(phi, x) @ p
        # u_f = b0 u + Σ b_j u_{k−j} − Σ a_j u_f,k−j;  u = (θ + φ (u_f − θᵀX))ᵀ T
        past = sum(b[j] * u_hist[-j] for j in range(1, 5) if j <= len(u_hist))
        past -= sum(a[j] * uf_hist[-j] for j in range(1, 5) if j <= len(uf_hist))
        g = phi @ t
        lhs = np.array([[1.0, -g], [-b[0], 1.0]])
        rhs = np.array([theta @ t - g * (theta @ x), past])
        u, uf = np.linalg.solve(lhs, rhs)
        theta = theta + phi * (uf - theta @ x)
        u_hist.append(u)
        uf_hist.append(uf)
        out.append(u)
        thetas.append(theta.copy())
    return np.array(out), np.array(thetas)


@pytest.mark.parametrize("actuator", [0, 1])
def test_the_first_16_ticks_equal_the_update_equations(actuator: int) -> None:
    rng = np.random.default_rng(7)
    k = np.arange(16)
    targets = 2e-3 * np.sin(2 * np.pi * 2.0 * k * DT) + 1e-4 * k * DT  # m
    measured = 0.9 * np.concatenate(([0.0], targets[:-1])) + 1.2e-5 * rng.standard_normal(16)
    comp = RLSInverse(
        DT,
        converters=False,
        theta0=MARTHS_THETA0[actuator],
        covariance=MARTHS_P0[actuator],
        signal_scale=1000.0,
    )
    row, state = comp.row(), np.zeros(comp.state_size)
    got = np.array([compensator_step(row, state, targets[i], 0.0, 0.0, measured[i]) for i in k])
    expected, thetas = transcription(
        MARTHS_THETA0[actuator], MARTHS_P0[actuator], targets * 1e3, measured * 1e3
    )
    np.testing.assert_allclose(got * 1e3, expected, rtol=1e-12, atol=1e-15)
    # the weights moved (the fit is on) and the loop differs from the weights held
    assert np.max(np.abs(thetas[-1] - MARTHS_THETA0[actuator])) > 1e-6
    held = [
        np.dot(MARTHS_THETA0[actuator], [targets[i - j] if i >= j else 0 for j in range(4)])
        for i in k
    ]
    assert np.max(np.abs(got - held)) > 1e-3 * np.max(np.abs(got))


def test_a_symmetric_positive_definite_covariance_is_required() -> None:
    bad = np.array(MARTHS_P0[0])
    bad[0, 1] += 1.0
    with pytest.raises(ConfigError, match="symmetric positive-definite"):
        RLSInverse(DT, theta0=MARTHS_THETA0[0], covariance=tuple(map(tuple, bad)))
    with pytest.raises(ConfigError, match="2 × 2"):
        RLSInverse(DT, theta0=(1.0, 0.0), covariance=MARTHS_P0[0])


@pytest.mark.slow
def test_the_single_axis_rths_takes_the_rls_compensator(records_dir) -> None:
    from pathlib import Path

    from hybridlab.config import load_test
    from hybridlab.engine.executor import run_virtual

    case1 = Path(__file__).resolve().parents[2] / "examples" / "rths_benchmark_case1.toml"
    overrides = {
        "compensator": {"type": "rls", "preset": "marths", "actuator": 2},
        "lab": {"displacement_noise": "0 m", "force_noise": "0 N"},
        "run": {"duration": "6 s"},  # the record starts with 5 s at rest
    }
    result = run_virtual(load_test(case1, overrides).method)
    target = result["target_displacement_1"][0]
    measured = result["measured_actuator_displacement"][0]
    reading = np.concatenate(([0.0], measured[:-1]))  # tick k uses the reading of k − 1
    expected, _ = transcription(
        MARTHS_THETA0[1], MARTHS_P0[1], target * 1e3, reading * 1e3, result.dt
    )
    got = result["displacement_command_1"][0] * 1e3
    assert np.max(np.abs(got)) > 1e-4  # mm: the frame moved
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.max(np.abs(got)))
