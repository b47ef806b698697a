"""Pre-run guards: time-step stability, sampling of the excitation, recording memory."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hybridlab.engine import guards
from hybridlab.errors import ConfigError
from hybridlab.integrators import RK4, ExactDiscretization, Newmark
from hybridlab.signals.generators import band_limited_white_noise
from hybridlab.structures import (
    LinearStructure,
    couple,
    sdof,
    shear_building,
    shear_building_from_frequencies,
)

OMEGA_1HZ = 2.0 * math.pi


def _jds_like_building() -> LinearStructure:
    """8 floors of 32.62 t (the 163.1 t / 5 of 000 Table 5.10) on 80 MN/m stories (≈ 15.5 Hz)."""
    return shear_building(np.full(8, 163.1e3 / 5), np.full(8, 8.0e7))


def _printed_limit(err: ConfigError) -> float:
    match = re.search(r"a time step below ([0-9.eE+-]+) s", err.expected)
    assert match, err.expected
    return float(match.group(1))


# ----------------------------------------------------------------------------- frequencies


def test_highest_frequency_matches_closed_forms() -> None:
    assert guards.highest_frequency(sdof(248.53e3, 1.0, 0.02)) == pytest.approx(OMEGA_1HZ)
    m, k = 1.0e3, 4.0e6
    # two equal floors and stories: ω² = (3 ± √5)/2 · k/m
    two = shear_building([m, m], [k, k])
    expected = math.sqrt((3.0 + math.sqrt(5.0)) / 2.0 * k / m)
    assert guards.highest_frequency(two) == pytest.approx(expected, rel=1e-12)


def test_stability_limits_of_the_schemes() -> None:
    w = 10.0
    assert guards.stability_limit("rk4", w) == pytest.approx(2.0 * math.sqrt(2.0) / w)
    assert guards.stability_limit("RK4", w) == pytest.approx(0.28284, rel=1e-4)
    assert guards.stability_limit("central_difference", w, 0.05) == pytest.approx(2.0 / w)
    assert guards.stability_limit("newmark", w, 0.05) is None
    assert guards.stability_limit("newmark", w, beta=1 / 6) == pytest.approx(math.sqrt(12) / w)
    assert guards.stability_limit("newmark", w, gamma=0.4) == 0.0
    for name in ("exact", "exact-zoh", "exact_foh"):
        assert guards.stability_limit(name, w) is None
    # RK4 on the real axis (ζ = 1): the stability interval [-2.7853, 0] of R(z)
    assert guards.stability_limit("rk4", 1.0, 1.0) == pytest.approx(2.785293563, rel=1e-8)
    with pytest.raises(ConfigError, match=r"run\.integrator"):
        guards.stability_limit("euler", w)
    with pytest.raises(ConfigError, match="omega_max"):
        guards.stability_limit("rk4", -1.0)


def test_spectral_radius_of_a_rotation_and_a_growth() -> None:
    c, s = math.cos(0.3), math.sin(0.3)
    assert guards.spectral_radius([[c, -s], [s, c]]) == pytest.approx(1.0, abs=1e-15)
    assert guards.spectral_radius(np.diag([0.5, -1.5])) == pytest.approx(1.5)
    with pytest.raises(ConfigError):
        guards.spectral_radius(np.ones((2, 3)))


# ----------------------------------------------------------------------------- check_time_step


def test_rk4_sdof_is_accepted_just_below_2_828_over_omega_and_refused_just_above() -> None:
    s = sdof(248.53e3, 1.0, 0.0)
    limit = 2.0 * math.sqrt(2.0) / OMEGA_1HZ
    below = RK4(s, limit * (1.0 - 1e-6))
    above = RK4(s, limit * (1.0 + 1e-6))
    assert guards.spectral_radius(below.maps.phi) <= 1.0 + guards.STABILITY_TOLERANCE
    assert guards.spectral_radius(above.maps.phi) > 1.0 + guards.STABILITY_TOLERANCE
    guards.check_time_step(below)
    with pytest.raises(ConfigError) as info:
        guards.check_time_step(above)
    err = info.value
    assert err.key == "run.dt"
    assert err.value == above.dt
    assert "rk4" in err.expected and "1 Hz" in err.expected
    assert _printed_limit(err) == 0.4501  # 2√2/(2π) = 0.450158… rounded down


def test_rk4_damped_sdof_limit_agrees_with_the_real_one_step_map() -> None:
    zeta = 0.02
    s = sdof(248.53e3, 1.0, zeta)
    limit = guards.stability_limit("rk4", guards.highest_frequency(s), zeta)
    assert limit is not None
    rho_below = guards.spectral_radius(RK4(s, limit * (1.0 - 1e-6)).maps.phi)
    rho_above = guards.spectral_radius(RK4(s, limit * (1.0 + 1e-6)).maps.phi)
    assert rho_below <= 1.0 < rho_above
    guards.check_time_step(RK4(s, limit * (1.0 - 1e-6)))
    with pytest.raises(ConfigError):
        guards.check_time_step(RK4(s, limit * (1.0 + 1e-6)))


def test_newmark_and_exact_accept_ten_periods_per_step() -> None:
    s = sdof(248.53e3, 1.0, 0.02)
    dt = 10.0 / 1.0  # 10/f
    guards.check_time_step(Newmark(s, dt))
    guards.check_time_step(ExactDiscretization(s, dt, ground_hold="zoh"))
    guards.check_time_step(ExactDiscretization(s, dt, ground_hold="foh"))
    with pytest.raises(ConfigError):  # the same step with RK4 is far outside its region
        guards.check_time_step(RK4(s, dt))


def test_linear_acceleration_newmark_limit_agrees_with_the_real_map() -> None:
    s = sdof(1.0, 1.0, 0.0)
    limit = guards.stability_limit("newmark", OMEGA_1HZ, beta=1 / 6, gamma=0.5)
    assert limit is not None
    guards.check_time_step(Newmark(s, limit * (1.0 - 1e-6), beta=1 / 6))
    with pytest.raises(ConfigError) as info:
        guards.check_time_step(Newmark(s, limit * (1.0 + 1e-6), beta=1 / 6))
    assert "newmark" in info.value.expected
    assert _printed_limit(info.value) <= limit


def test_newmark_with_gamma_below_one_half_is_refused_at_any_step() -> None:
    with pytest.raises(ConfigError, match="γ >= 1/2"):
        guards.check_time_step(Newmark(sdof(1.0, 1.0, 0.0), 1e-3, gamma=0.4))


def test_jds_like_8_dof_building_at_60_ms_is_refused_with_rk4() -> None:
    building = _jds_like_building()
    omega = guards.highest_frequency(building)
    assert 10.0 < omega / (2.0 * math.pi) < 20.0
    with pytest.raises(ConfigError) as info:
        guards.check_time_step(RK4(building, 0.060))
    printed = _printed_limit(info.value)
    assert printed == pytest.approx(2.0 * math.sqrt(2.0) / omega, rel=1e-3)
    assert f"{omega / (2 * math.pi):.4g} Hz" in info.value.expected
    guards.check_time_step(RK4(building, printed))  # the printed limit itself is safe
    guards.check_time_step(Newmark(building, 0.060))


def test_rk4_limit_is_exact_for_the_non_proportionally_damped_jds() -> None:
    five = shear_building_from_frequencies(163.1e3, [1.75, 5.42, 9.17, 14.35, 18.68], 0.02)
    three = shear_building_from_frequencies(61.17e3, [2.41, 7.23, 13.91], 0.02)
    jds = couple(five, three, "floor3", "floor3")
    joint_damper = 200e3 * np.outer(jds.devices[:, -1], jds.devices[:, -1])  # 200 kN·s/m
    jds = LinearStructure(
        jds.mass, jds.damping + joint_damper, jds.stiffness, jds.influence, jds.devices
    )
    with pytest.raises(ConfigError) as info:
        guards.check_time_step(RK4(jds, 0.060))
    printed = _printed_limit(info.value)
    guards.check_time_step(RK4(jds, printed))
    with pytest.raises(ConfigError):  # rounding down to 4 digits costs at most 0.1 %
        guards.check_time_step(RK4(jds, printed * 1.0011))


def test_rigid_body_and_self_unstable_structures_are_not_blamed_on_the_step() -> None:
    k, m = 1.0e6, 1.0e3
    free = LinearStructure(
        np.eye(3) * m,
        np.zeros((3, 3)),
        np.array([[k, -k, 0.0], [-k, 2 * k, -k], [0.0, -k, k]]),
    )
    for dt in (1e-3, 1e-2, 1e-1):
        guards.check_time_step(Newmark(free, dt))
        guards.check_time_step(ExactDiscretization(free, dt))
    guards.check_time_step(RK4(free, 1e-3))
    with pytest.raises(ConfigError):
        guards.check_time_step(RK4(free, 0.1))  # its elastic modes still limit RK4
    negative = LinearStructure(np.eye(1), np.zeros((1, 1)), -40.0 * np.eye(1))
    for integrator in (
        RK4(negative, 1e-3),
        Newmark(negative, 0.05),
        ExactDiscretization(negative, 0.05),
    ):
        guards.check_time_step(integrator)


# ----------------------------------------------------------------------------- sampling


def test_samples_per_period_warning_at_9_but_not_at_11() -> None:
    text = guards.samples_per_period_warning(OMEGA_1HZ, 1.0 / 9.0)
    assert text is not None
    assert "9 samples per period" in text and "run.dt <= 0.1 s" in text
    assert guards.samples_per_period_warning(OMEGA_1HZ, 1.0 / 11.0) is None


def test_excitation_frequency_at_nyquist_warns_and_a_fine_step_does_not() -> None:
    # a 1 Hz sine sampled at 0.5 s falls on its zeros: the samples cannot show it
    samples = np.sin(2.0 * np.pi * 1.0 * np.arange(41) * 0.5)
    assert np.max(np.abs(samples)) < 1e-13
    text = guards.excitation_frequency_warning(1.0, 0.5)
    assert text is not None
    assert "1 Hz" in text and "Nyquist frequency 1 Hz" in text and "run.dt <=" in text
    assert guards.excitation_frequency_warning(1.0, 1e-3) is None
    few = guards.excitation_frequency_warning(1.0, 1.0 / 3.0)  # 3 samples a period, < 4
    assert few is not None and "3 samples per period" in few


def test_nyquist_warning_on_white_noise_but_not_on_band_limited_records() -> None:
    rng = np.random.default_rng(7)
    text = guards.nyquist_warning(rng.standard_normal((2, 20_000)), 1e-3)
    assert text is not None and "Nyquist frequency 500 Hz" in text and "run.dt" in text
    t = np.arange(20_001) * 1e-3
    assert guards.nyquist_warning(np.sin(2.0 * np.pi * 1.0 * t), 1e-3) is None
    filtered = band_limited_white_noise(1.0, 0.5, 400.0, 20.0, 1e-3, seed=3).acceleration
    assert guards.nyquist_warning(filtered, 1e-3) is None
    near = np.sin(2.0 * np.pi * 475.0 * t)  # 0.95 f_N
    near_text = guards.nyquist_warning(near, 1e-3)
    assert near_text is not None
    peak = float(re.search(r"peak there at ([0-9.]+) Hz", near_text).group(1))
    assert abs(peak - 475.0) < 1.0  # within one bin (1000/1024 Hz) of the tone


# ----------------------------------------------------------------------------- memory


def test_recording_bytes_is_the_product() -> None:
    assert guards.recording_bytes(1000, 4, 3) == 96_000
    assert guards.recording_bytes(1000, 4, 3, itemsize=4) == 48_000
    with pytest.raises(ConfigError):
        guards.recording_bytes(-1, 4, 3)


def test_check_memory_refuses_and_suggests_a_log_interval_that_fits() -> None:
    n, batch, values, dt = 100_001, 64, 12, 1e-3
    available = 200 * 1024**2  # 200 MiB; the full-rate recording is ~0.57 GiB
    assert guards.recording_bytes(n, batch, values) > 0.8 * available
    with pytest.raises(ConfigError) as info:
        guards.check_memory(n, batch, values, dt, available=available)
    err = info.value
    assert err.key == "run.duration"
    assert "GiB" in err.expected
    interval = float(re.search(r"run\.log_interval to ([0-9.eE+-]+) s", err.expected).group(1))
    every = round(interval / dt)
    assert every >= 2 and abs(interval / dt - every) < 1e-9 * every  # a whole multiple of dt
    fits = guards.recording_bytes(-(-n // every), batch, values) <= 0.8 * available
    tighter = guards.recording_bytes(-(-n // (every - 1)), batch, values) <= 0.8 * available
    assert fits and not tighter  # the smallest whole multiple that fits
    guards.check_memory(n, batch, values, dt, available=available, log_interval=interval)
    duration = float(re.search(r"run\.duration to ([0-9.eE+-]+) s", err.expected).group(1))
    ticks = round(duration / dt) + 1
    assert guards.recording_bytes(ticks, batch, values) <= 0.8 * available
    assert guards.recording_bytes(ticks + 1, batch, values) > 0.8 * available


def test_check_memory_with_a_log_interval_names_that_key_and_accepts_what_fits() -> None:
    with pytest.raises(ConfigError) as info:
        guards.check_memory(100_001, 64, 12, 1e-3, available=10 * 1024**2, log_interval=0.002)
    assert info.value.key == "run.log_interval"
    guards.check_memory(100_001, 64, 12, 1e-3, available=1024**3)  # 0.57 GiB of 0.8 GiB
    with pytest.raises(ConfigError, match="whole multiple"):
        guards.check_memory(1000, 1, 1, 1e-3, available=1024**3, log_interval=0.0025)


def test_available_memory_is_positive_here() -> None:
    free = guards.available_memory()
    if free is None:
        pytest.skip("no memory information on this system")
    assert free > 0
