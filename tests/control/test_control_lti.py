"""DiscreteStateSpace and SOSFilter against scipy.signal."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.control.lti import DiscreteStateSpace, SOSFilter, series
from hybridlab.errors import ConfigError

DT = 1e-3
NUM = [2.0, 30.0, 400.0]
DEN = [1.0, 8.0, 900.0]


def _run(block, u: np.ndarray) -> np.ndarray:
    block.reset(u.shape[0])
    return np.stack([block.step(u[:, k]) for k in range(u.shape[1])], axis=-1)


@pytest.mark.parametrize("method", ["zoh", "bilinear"])
def test_from_transfer_function_matches_scipy_discretisation(method: str) -> None:
    block = DiscreteStateSpace.from_transfer_function(NUM, DEN, DT, method=method)
    numd, dend, _ = scipy.signal.cont2discrete((NUM, DEN), DT, method=method)
    f = np.geomspace(0.01, 490.0, 300)
    _, h_ref = scipy.signal.freqz(np.ravel(numd), dend, worN=f, fs=1.0 / DT)
    np.testing.assert_allclose(block.frequency_response(f), h_ref, rtol=1e-9)
    # Time domain: batch of three inputs against scipy.signal.dlsim, row by row.
    u = np.random.default_rng(0).standard_normal((3, 400))
    y = _run(block, u)
    for row in range(3):
        _, y_ref = scipy.signal.dlsim((np.ravel(numd), dend, DT), u[row])
        np.testing.assert_allclose(y[row], y_ref[:, 0], rtol=1e-9, atol=1e-12)


def test_zoh_step_response_is_exact_at_the_samples() -> None:
    block = DiscreteStateSpace.from_transfer_function(NUM, DEN, DT, method="zoh")
    n = 500
    y = _run(block, np.ones((1, n)))[0]
    t = np.arange(n) * DT
    _, y_ref = scipy.signal.step((NUM, DEN), T=t)
    # y_k = C x_k + D u_k: the continuous step response just after t_k (includes D = 2).
    np.testing.assert_allclose(y, y_ref, rtol=1e-8, atol=1e-10)


def test_mimo_step_and_frequency_response_shapes() -> None:
    a = np.array([[0.5, 0.1], [0.0, 0.2]])
    b = np.array([[1.0, 0.0], [0.0, 1.0]])
    c = np.array([[1.0, 1.0], [0.0, 2.0], [1.0, 0.0]])
    d = np.zeros((3, 2))
    block = DiscreteStateSpace(a, b, c, d, DT)
    block.reset(4)
    assert block.step(np.ones((4, 2))).shape == (4, 3)
    h = block.frequency_response(np.array([0.0, 10.0]))
    assert h.shape == (2, 3, 2)
    np.testing.assert_allclose(h[0].real, c @ np.linalg.solve(np.eye(2) - a, b), rtol=1e-12)


def test_sosfilter_reproduces_sosfilt() -> None:
    sos = scipy.signal.cheby2(3, 20.0, [0.13, 61.0], "bandpass", fs=1000.0, output="sos")
    x = np.random.default_rng(1).standard_normal((3, 2000))
    y = _run(SOSFilter(sos, DT), x)
    y_ref = scipy.signal.sosfilt(sos, x, axis=-1)
    np.testing.assert_allclose(y, y_ref, rtol=1e-13, atol=1e-15)
    y_gain = _run(SOSFilter(sos, DT, gain=0.25), x)
    np.testing.assert_allclose(y_gain, 0.25 * y_ref, rtol=1e-13, atol=1e-15)


def test_sosfilter_frequency_response_and_state_space() -> None:
    sos = scipy.signal.butter(4, [1.0, 30.0], "bandpass", fs=1000.0, output="sos")
    filt = SOSFilter(sos, DT, gain=3.0)
    f = np.geomspace(0.1, 450.0, 200)
    _, h_ref = scipy.signal.sosfreqz(sos, worN=f, fs=1000.0)
    np.testing.assert_allclose(filt.frequency_response(f), 3.0 * h_ref, rtol=1e-7)
    # The state-space matrices step exactly like the filter (state = section states).
    a, b, c, d = filt.state_space()
    x = np.random.default_rng(2).standard_normal(50)
    filt.reset(1)
    state = np.zeros(a.shape[0])
    for xk in x:
        y_block = filt.step(np.array([xk]))[0]
        y_ss = (c @ state + d[:, 0] * xk)[0]
        state = a @ state + b[:, 0] * xk
        assert y_block == pytest.approx(y_ss, rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(filt.state.reshape(-1), state, rtol=1e-12, atol=1e-14)


def test_series_matches_product_of_responses() -> None:
    s1 = DiscreteStateSpace.from_transfer_function([1.0, 5.0], [1.0, 3.0, 50.0], DT)
    s2 = DiscreteStateSpace.from_transfer_function([4.0], [1.0, 20.0], DT, method="bilinear")
    cascade = DiscreteStateSpace(*series(s1.matrices(), s2.matrices()), DT)
    f = np.geomspace(0.1, 400.0, 50)
    np.testing.assert_allclose(
        cascade.frequency_response(f),
        s1.frequency_response(f) * s2.frequency_response(f),
        rtol=1e-10,
    )


def test_bad_parameters_raise_config_error() -> None:
    with pytest.raises(ConfigError):
        DiscreteStateSpace.from_transfer_function(NUM, DEN, DT, method="euler")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        DiscreteStateSpace.from_transfer_function([1.0, 0.0, 0.0], [1.0, 1.0], DT)
    with pytest.raises(ConfigError):
        SOSFilter(np.ones((2, 5)), DT)
    with pytest.raises(ConfigError):
        SOSFilter([[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]], DT)
    with pytest.raises(ConfigError):
        DiscreteStateSpace(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1)), DT)
