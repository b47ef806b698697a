"""Shaker compensation loop of 000 §4.4.2 Fig. 4.20, Eq. (4.8)-(4.9)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.signal

from hybridlab.analysis.shaker_loop_response import (
    closed_loop_response,
    continuous_closed_loop_response,
    loop_transfer,
)
from hybridlab.analysis.shaker_loop_stability import (
    closed_loop_state_space,
    gain_margins_db,
    spectral_radius,
    stability_report,
)
from hybridlab.analysis.shaker_tuning import closed_loop_simulation
from hybridlab.control.lti import DiscreteStateSpace
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import ShakerCompensator

DT = 1e-3
T52 = PIDGains.table_5_2()
SDOF = PIDGains.table_5_3_sdof()
JDS = PIDGains.table_5_3_jds()


def test_compensator_converts_si_to_kine_and_cm() -> None:
    """P = 1, PID = K_p: u = K_g2 K_g1 K_p 100 (v_cmd - v - K_di x) with v in m/s, x in m."""
    gains = PIDGains(kg1=-1.0, kg2=2.0, kp=0.5, ki=0.0, kd=0.0, kdi=np.array([0.0, 0.8]))
    comp = ShakerCompensator(gains, DT, prefilter=(np.array([[1.0, 0, 0, 1.0, 0, 0]]), 1.0))
    comp.reset(2)
    cmd, vel, stroke = np.array([0.3, 0.3]), np.array([0.1, 0.1]), np.array([0.02, 0.02])
    u = comp.step(cmd, vel, stroke)
    expected = -1.0 * 2.0 * 0.5 * 100.0 * (cmd - vel - gains.kdi * stroke)
    np.testing.assert_allclose(u, expected, rtol=1e-14)


def test_simulation_equals_closed_loop_state_space() -> None:
    """Blocks stepped in the loop vs the state space assembled from their matrices."""
    rng = np.random.default_rng(6)
    command = scipy.signal.sosfilt(
        scipy.signal.butter(2, 10.0, fs=1000.0, output="sos"), rng.standard_normal(3000)
    )
    for gains in (T52, JDS):
        y = closed_loop_simulation(command, gains, DT)[0]
        a, b, c, d = closed_loop_state_space(gains, DT)
        _, y_ref, _ = scipy.signal.dlsim((a, b, c, d, DT), command)
        np.testing.assert_allclose(y, y_ref[:, 0], rtol=1e-9, atol=1e-9 * np.abs(y).max())
        f = np.array([0.3, 1.0, 3.0, 20.0])
        ss_response = DiscreteStateSpace(a, b, c, d, DT).frequency_response(f)
        np.testing.assert_allclose(closed_loop_response(f, gains, DT), ss_response, rtol=1e-8)


def test_batched_gains_equal_separate_runs() -> None:
    command = 0.5 * np.sin(2 * np.pi * 1.3 * np.arange(1500) * DT)
    batch = PIDGains.stack([T52, SDOF])
    y = closed_loop_simulation(command, batch, DT)
    assert y.shape == (2, 1500)
    np.testing.assert_allclose(y[0], closed_loop_simulation(command, T52, DT)[0], atol=1e-12)
    np.testing.assert_allclose(y[1], closed_loop_simulation(command, SDOF, DT)[0], atol=1e-12)
    h = closed_loop_response(np.array([1.0, 2.0]), batch, DT)
    np.testing.assert_allclose(h[1], closed_loop_response(np.array([1.0, 2.0]), SDOF, DT))


def test_welch_estimate_of_simulation_matches_analytic_h_io() -> None:
    """H1 = Pxy/Pxx of band-limited white noise through the loop (Table 5.2 gains)."""
    rng = np.random.default_rng(7)
    n, batch, settle = 2**15, 8, 4000
    noise = rng.standard_normal((batch, n + settle))
    band = scipy.signal.butter(4, [0.3, 25.0], "bandpass", fs=1000.0, output="sos")
    command = scipy.signal.sosfilt(band, noise, axis=-1)[:, settle:]
    command *= 0.3 / command.std()
    realised = closed_loop_simulation(command, T52, DT)
    f, pxy = scipy.signal.csd(command, realised, fs=1000.0, nperseg=8192, axis=-1)
    _, pxx = scipy.signal.welch(command, fs=1000.0, nperseg=8192, axis=-1)
    h1 = pxy.mean(axis=0) / pxx.mean(axis=0)
    m = (f >= 0.5) & (f <= 5.0)
    h = closed_loop_response(f[m], T52, DT)
    assert np.max(np.abs(20 * np.log10(np.abs(h1[m]) / np.abs(h)))) < 0.5
    assert np.max(np.abs(np.angle(h1[m] / h, deg=True))) < 3.0


def test_discrete_h_io_approaches_continuous_eq_4_8() -> None:
    f = np.linspace(0.5, 2.0, 16)
    for gains in (T52, SDOF, JDS):
        ratio = closed_loop_response(f, gains, DT) / continuous_closed_loop_response(f, gains)
        np.testing.assert_allclose(np.abs(ratio), 1.0, atol=0.02)
        assert np.max(np.abs(np.angle(ratio, deg=True))) < 1.5


def test_continuous_eq_4_8_written_out() -> None:
    """Eq. (4.8)-(4.9) with Eq. (4.7) and the analog band-pass, typed in independently."""
    b, a = scipy.signal.cheby2(3, 20.0, [0.8186826, 385.77509], "bandpass", analog=True)
    s = 2j * np.pi * np.array([0.7, 1.0, 1.5])
    p = np.polyval(b, s) / np.polyval(a, s)
    h = np.polyval([-4.5632, 551.58, -53913, 2.5695e6, -5.7146e7], s) / np.polyval(
        [1.0, 56.674, 5578.1, 1.2798e5, 3.8598e6], s
    )
    g = -1.0 * 1.6 * p * (0.012 + 3.5e-4 * s + 0.4 / s) * h
    h_io = s * p * g / (s * (1 + g) + 0.8 * g)
    np.testing.assert_allclose(
        continuous_closed_loop_response(s.imag / (2 * np.pi), T52), h_io, rtol=2e-3
    )


def test_table_5_2_stable_and_table_5_3_unstable_on_eq_4_7() -> None:
    r52 = stability_report(T52, DT)
    assert r52.stable and r52.max_pole_modulus < 1.0
    assert 4.5 < r52.gain_margin_db < 5.5 and 4.0 < r52.phase_crossover_hz < 4.3
    assert 55.0 < r52.phase_margin_deg < 70.0
    assert 0.020 < r52.critical_kp < 0.025  # above the Table 5.2 value 0.012
    for gains in (SDOF, JDS):
        report = stability_report(gains, DT)
        assert not report.stable and report.max_pole_modulus > 1.001
        assert 4.0 < report.dominant_pole_hz < 4.5
        assert report.gain_margin_db < 0.0
        assert report.critical_kp < float(gains.kp)


@pytest.mark.parametrize("gains", [T52, SDOF])
def test_gain_margin_agrees_with_closed_loop_poles(gains: PIDGains) -> None:
    """Scaling the voltage by the gain margin puts a closed-loop pole on the unit circle."""
    report = stability_report(gains, DT)
    factor = 10.0 ** (report.gain_margin_db / 20.0)
    below = replace(gains, kg2=float(gains.kg2) * factor * 0.99)
    above = replace(gains, kg2=float(gains.kg2) * factor * 1.01)
    assert spectral_radius(below, DT) < 1.0 < spectral_radius(above, DT)
    assert gain_margins_db(gains, DT) == pytest.approx(report.gain_margin_db, abs=0.01)
    # At the gain crossover |L| = 1 and the phase margin is 180 - |arg L|.
    lc = loop_transfer(np.array([report.gain_crossover_hz]), gains, DT)[0]
    assert abs(lc) == pytest.approx(1.0, abs=1e-6)
    assert 180.0 - abs(np.angle(lc, deg=True)) == pytest.approx(report.phase_margin_deg)


def test_critical_kp_is_where_nyquist_passes_through_minus_one() -> None:
    report = stability_report(T52, DT)
    critical = replace(T52, kp=report.critical_kp)
    f = np.linspace(3.0, 6.0, 30001)
    distance = np.abs(1.0 + loop_transfer(f, critical, DT))
    assert distance.min() < 2e-3
    assert spectral_radius(replace(T52, kp=0.999 * report.critical_kp), DT) < 1.0
    assert spectral_radius(replace(T52, kp=1.001 * report.critical_kp), DT) > 1.0


def test_minimal_state_space_drops_only_the_hidden_unit_modes() -> None:
    """The PID integral offset is blocked by the DC zero of P: a mode fixed at z = 1."""
    full = np.linalg.eigvals(closed_loop_state_space(T52, DT)[0])
    minimal = np.linalg.eigvals(closed_loop_state_space(T52, DT, minimal=True)[0])
    assert np.min(np.abs(full - 1.0)) < 1e-6
    assert np.min(np.abs(minimal - 1.0)) > 1e-5
    for lam in minimal[np.abs(minimal) > 1e-3]:
        assert np.min(np.abs(full - lam)) < 1e-6
    # The hidden mode does not reach the output: same transfer function.
    f = np.array([0.5, 2.0, 10.0])
    h_full = DiscreteStateSpace(*closed_loop_state_space(T52, DT), DT).frequency_response(f)
    h_min = DiscreteStateSpace(
        *closed_loop_state_space(T52, DT, minimal=True), DT
    ).frequency_response(f)
    np.testing.assert_allclose(h_min, h_full, rtol=1e-6)
