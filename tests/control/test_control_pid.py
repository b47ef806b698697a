"""PIDGains tables (000 Tables 5.2, 5.3) and the discrete PID block."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.control.pid import PID, PIDGains
from hybridlab.errors import ConfigError

DT = 1e-3


def test_gain_tables_are_the_seed_values() -> None:
    t52 = PIDGains.table_5_2()
    assert (t52.kg1, t52.kg2, t52.kp, t52.ki, t52.kd, t52.kdi) == (
        -1.0,
        1.6,
        0.012,
        0.4,
        3.5e-4,
        0.8,
    )
    sdof = PIDGains.table_5_3_sdof()
    assert (sdof.kg1, sdof.kg2, sdof.kp, sdof.ki, sdof.kd, sdof.kdi) == (
        -1.0,
        1.7,
        0.029,
        0.48,
        3.0e-4,
        0.95,
    )
    jds = PIDGains.table_5_3_jds()
    assert (jds.kg1, jds.kg2, jds.kp, jds.ki, jds.kd, jds.kdi) == (
        -1.0,
        1.75,
        0.025,
        0.48,
        3.0e-4,
        0.84,
    )


def test_gains_stack_select_and_validation() -> None:
    stacked = PIDGains.stack([PIDGains.table_5_2(), PIDGains.table_5_3_sdof()])
    assert stacked.batch_size == 2
    assert stacked.select(1) == PIDGains.table_5_3_sdof()
    assert PIDGains.table_5_2().batch_size is None
    with pytest.raises(ConfigError):
        PIDGains(kg1=-1.0, kg2=1.0, kp=np.ones(2), ki=np.ones(3), kd=0.0, kdi=0.0)
    with pytest.raises(ConfigError):
        PIDGains(kg1=-1.0, kg2=np.nan, kp=0.0, ki=0.0, kd=0.0, kdi=0.0)


def test_constant_error_closed_form() -> None:
    kp, ki, kd, e0, n = 0.3, 2.0, 0.01, 1.5, 20
    pid = PID(kp, ki, kd, DT)
    pid.reset(1)
    u = np.array([pid.step(np.array([e0]))[0] for _ in range(n)])
    k = np.arange(n)
    # I_k = dt e0 (k + 1/2) (trapezoid from e_{-1} = 0); derivative kick only at k = 0.
    expected = kp * e0 + ki * DT * e0 * (k + 0.5) + kd * e0 / DT * (k == 0)
    np.testing.assert_allclose(u, expected, rtol=1e-12)


def test_batched_pid_matches_lfilter_and_frequency_response() -> None:
    kp = np.array([0.012, 0.029, 1.0])
    ki = np.array([0.4, 0.48, 0.0])
    kd = np.array([3.5e-4, 3.0e-4, 0.0])
    pid = PID(kp, ki, kd, DT)
    pid.reset(3)
    e = np.random.default_rng(3).standard_normal((3, 500))
    u = np.stack([pid.step(e[:, k]) for k in range(e.shape[1])], axis=-1)
    f = np.array([0.3, 1.0, 10.0, 200.0])
    h = pid.frequency_response(f)
    assert h.shape == (3, 4)
    for i in range(3):
        # C(z) (1 - z^-1) = kp (1 - z^-1) + ki dt/2 (1 + z^-1) + kd/dt (1 - z^-1)^2
        b = [
            kp[i] + ki[i] * DT / 2 + kd[i] / DT,
            -kp[i] + ki[i] * DT / 2 - 2 * kd[i] / DT,
            kd[i] / DT,
        ]
        a = [1.0, -1.0]
        np.testing.assert_allclose(u[i], scipy.signal.lfilter(b, a, e[i]), rtol=1e-9, atol=1e-12)
        _, h_ref = scipy.signal.freqz(b, a, worN=f, fs=1.0 / DT)
        np.testing.assert_allclose(h[i], h_ref, rtol=1e-9)


def test_state_space_steps_like_the_block() -> None:
    pid = PID(0.02, 0.5, 4e-4, DT)
    a, b, c, d = pid.state_space()
    pid.reset(1)
    x = np.zeros(2)
    for ek in np.random.default_rng(4).standard_normal(30):
        u_block = pid.step(np.array([ek]))[0]
        u_ss = (c @ x + d[:, 0] * ek)[0]
        x = a @ x + b[:, 0] * ek
        assert u_block == pytest.approx(u_ss, rel=1e-12, abs=1e-15)


def test_pid_rejects_mismatched_batch() -> None:
    pid = PID(np.ones(3), 0.0, 0.0, DT)
    with pytest.raises(ConfigError):
        pid.reset(2)
