"""Delay compensators of actuator RTHS against closed forms and scipy."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from hybridlab.control import compensation
from hybridlab.control.compensation import (
    BENCHMARK_CONVERTER,
    BENCHMARK_LEAD,
    Adaptive,
    Compensator,
    DerivativeFeedforward,
    Extrapolation,
    Inverse,
    PhaseLead,
    ad_convert,
    compensator_step,
    da_convert,
    extrapolation_coefficients,
)
from hybridlab.errors import ConfigError

DT = 1 / 4096


def run(comp: Compensator, d: np.ndarray, v=None, a=None, xm=None) -> np.ndarray:
    """Commands of the compiled block for target samples (and derivatives, measurements)."""
    p = comp.row()
    s = np.zeros(comp.state_size)
    zero = np.zeros_like(d)
    v, a, xm = (zero if x is None else x for x in (v, a, xm))
    return np.array([compensator_step(p, s, d[k], v[k], a[k], xm[k]) for k in range(d.size)])


def test_extrapolation_weights_are_the_lagrange_polynomial() -> None:
    for order in (1, 2, 3):
        tau, spacing = 0.0104, 0.002
        c = extrapolation_coefficients(order, tau, spacing)
        nodes = -spacing * np.arange(order + 1)
        for i in range(order + 1):  # the weight of node i is its cardinal polynomial at τ
            unit = np.eye(order + 1)[i]
            assert c[i] == pytest.approx(np.polyval(np.polyfit(nodes, unit, order), tau))
        assert c.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0])
def test_order_3_error_is_the_fourth_power_law(f: float) -> None:
    tau, spacing = 0.010, 8 * DT
    comp = Extrapolation(DT, delay=tau, order=3, node_spacing=spacing, converters=False)
    w = 2 * math.pi * f
    t = np.arange(round(3 / f / DT)) * DT
    u = run(comp, np.sin(w * t))
    tail = t > 1 / f
    error = np.max(np.abs(u[tail] - np.sin(w * (t[tail] + tau))))
    delta = comp.spacing_samples * DT
    law = w**4 * np.prod([tau + j * delta for j in range(4)]) / math.factorial(4)
    assert error == pytest.approx(law, rel=0.02)


def test_extrapolation_noise_gain_is_the_root_sum_of_squares() -> None:
    assert "√Σcᵢ²" in compensation.extrapolation_coefficients.__doc__
    comp = Extrapolation(DT, delay=0.006, order=3, node_spacing=4 * DT, converters=False)
    noise = np.random.default_rng(1).normal(size=200_000)
    gain = np.std(run(comp, noise)[20:]) / np.std(noise)
    c = extrapolation_coefficients(3, 0.006, 4 * DT)
    assert gain == pytest.approx(math.sqrt(np.sum(c**2)), rel=0.01)


def test_phase_lead_is_the_tustin_filter_of_scipy() -> None:
    d = np.random.default_rng(2).normal(size=2000)
    a, b, c = BENCHMARK_LEAD
    num, den = scipy.signal.bilinear([a, b], [1.0, c], fs=1 / DT)
    comp = PhaseLead(DT, converters=False)
    assert np.allclose(run(comp, d), scipy.signal.lfilter(num, den, d), atol=1e-12)


def test_benchmark_sample_controller_against_a_plain_loop() -> None:
    """``y_p = DA(G_T(AD(x)))``, ``u = DA(G_c(AD(y_p − x_m)))`` with scipy's Tustin."""
    rng = np.random.default_rng(3)
    n = 3000
    t = np.arange(n) * DT
    d = 2e-3 * np.sin(2 * math.pi * 3 * t)
    xm = np.roll(d, 40) + rng.normal(0, 1.6e-5, n)
    rng_, step = BENCHMARK_CONVERTER
    ad = [ad_convert(x, rng_, step) for x in d]
    a, b, c = BENCHMARK_LEAD
    num, den = scipy.signal.bilinear([a, b], [1.0, c], fs=1 / DT)
    yp = np.array([da_convert(y, rng_, step) for y in scipy.signal.lfilter(num, den, ad)])
    e = np.array([ad_convert(x, rng_, step) for x in yp - xm])
    pnum, pden = scipy.signal.bilinear([2.0, 95.0], [1.0, 0.0], fs=1 / DT)
    u = np.array([da_convert(x, rng_, step) for x in scipy.signal.lfilter(pnum, pden, e)])
    assert np.allclose(run(PhaseLead.benchmark(DT), d, xm=xm), u, atol=1.01 * step)


def test_converters_quantise_and_saturate() -> None:
    rng_, step = BENCHMARK_CONVERTER
    assert step == 2.0**-18 and rng_ == 3.8
    assert ad_convert(5.0, rng_, step) == pytest.approx(3.8, abs=step)
    assert ad_convert(1.3 * step, rng_, step) == step
    assert da_convert(-9.0, rng_, step) == -3.8


def test_inverse_and_derivative_forms() -> None:
    t = np.arange(4000) * DT
    w = 2 * math.pi * 2
    d, v, a = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
    tau = 0.01
    inv = run(Inverse(DT, delay=tau, gain=1.25, converters=False), d)
    alpha = 1 + tau / DT
    expected = (alpha * d - (alpha - 1) * np.concatenate(([0.0], d[:-1]))) / 1.25
    assert np.allclose(inv, expected, atol=1e-12)
    ff = run(DerivativeFeedforward(DT, delay=tau, converters=False), d, v, a)
    assert np.allclose(ff, d + tau * v + 0.5 * tau**2 * a, atol=1e-12)
    # the Taylor inverse of e^{-sτ}: one delay ahead up to O((ωτ)³)
    assert np.max(np.abs(ff - np.sin(w * (t + tau)))) < (w * tau) ** 3 / 6 * 1.01


def plant_loop(comp: Compensator, gain: float, lag: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A broadband target through the compensator into ``x = gain · u`` ``lag`` samples late."""
    p, s = comp.row(), np.zeros(comp.state_size)
    rng = np.random.default_rng(4)
    b, a = scipy.signal.butter(2, 2.0, fs=1 / DT)
    d = scipy.signal.lfilter(b, a, rng.normal(0, 0.2, n))
    v = np.gradient(d, DT)
    acc = np.gradient(v, DT)
    u = np.zeros(n)
    x = np.zeros(n)
    coefficients = np.zeros((n, 3))
    for k in range(n):
        measured = gain * u[k - lag] if k >= lag else 0.0
        x[k] = measured
        u[k] = compensator_step(p, s, d[k], v[k], acc[k], measured)
        coefficients[k] = s[compensation.AS.coefficients : compensation.AS.coefficients + 3]
    return coefficients, d


def test_adaptive_estimate_converges_to_the_inverse_of_a_delay_and_gain() -> None:
    gain, lag = 0.8, 41  # x = 0.8 u, 10 ms late
    # the measurement of tick k answers the command of tick k − 1: 40 samples ahead
    tau = (lag - 1) * DT
    comp = Adaptive(DT, delay=0.005, gain=1.0, converters=False,
                    bounds=((0.5, 3.0), (0.0, 0.05), (0.0, 2e-3)), warmup=1024,
                    filter_frequency=10.0)  # fmt: skip
    coefficients, _ = plant_loop(comp, gain, lag, 4096 * 8)
    a0, a1, _ = coefficients[-1]
    assert a0 == pytest.approx(1 / gain, rel=0.03)
    assert a1 == pytest.approx(tau / gain, rel=0.05)


def test_adaptation_stays_within_its_bounds() -> None:
    bounds = ((0.9, 1.1), (0.004, 0.006), (0.0, 2e-5))
    comp = Adaptive(DT, delay=0.005, converters=False, bounds=bounds, warmup=512)
    coefficients, _ = plant_loop(comp, 0.5, 80, 4096 * 3)
    for i, (lo, hi) in enumerate(bounds):
        assert np.all(coefficients[:, i] >= lo) and np.all(coefficients[:, i] <= hi)
    assert coefficients[-1, 0] == pytest.approx(1.1)  # the estimate wants 2: held at hi


def test_bad_parameters_name_the_key() -> None:
    with pytest.raises(ConfigError, match="order"):
        Extrapolation(DT, delay=0.01, order=4)
    with pytest.raises(ConfigError, match="delay"):
        Inverse(DT, delay=-0.01)
