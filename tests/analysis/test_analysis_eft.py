"""The linearised EFT loop (003) and its check against simulations of the nonlinear one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.signal import find_peaks

from hybridlab.analysis.eft import (
    EFTLoop,
    comparison,
    gain_range,
    routh_unstable_count,
    simulated_force_tracking,
    stability_map,
)
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.plants.force_actuator import ServoHydraulics

H = ServoHydraulics()
M = 1.02 * 4590
BARE = EFTLoop(H, M, 0.35e3, 1533e3)
DAMPED = EFTLoop(H, M, 13.84e3, 1519e3)
EXAMPLES = Path(__file__).parents[2] / "examples"


@pytest.mark.parametrize(("loop", "f_n", "depth"), [(BARE, 2.880, -50.0), (DAMPED, 2.867, -19.0)])
def test_anti_resonance_of_the_natural_velocity_feedback(loop, f_n, depth):
    assert np.all(loop.poles("none").real < 0)  # stable at G_p = 1
    assert routh_unstable_count(loop.characteristic("none")) == 0
    f = np.linspace(2.5, 3.3, 80001)
    mag = np.abs(loop.force_tracking(f, "none"))
    static = abs(loop.force_tracking(np.array([1e-4]), "none")[0])
    f_min = f[np.argmin(mag)]
    assert f_min == pytest.approx(f_n, abs=0.01)
    assert f_min == pytest.approx(loop.natural_frequency, abs=0.01)
    c, c_nat = loop.damping, H.natural_velocity_damping
    got = 20 * np.log10(mag.min() / static)
    assert got == pytest.approx(20 * np.log10(c / (c + c_nat)), abs=0.2)
    assert got == pytest.approx(depth, abs=1.0)


def test_tracking_with_003_compensation_two_dampers():
    f = np.linspace(0.5, 10.0, 400)
    h = DAMPED.force_tracking(f, "003") / DAMPED.force_tracking(np.array([1e-3]), "003")[0]
    assert np.all(np.abs(20 * np.log10(np.abs(h))) <= 1.0)
    assert np.all(np.abs(np.degrees(np.angle(h))) <= 10.0)


def test_routh_agrees_with_the_roots():
    for kind in ("none", "exact", "003"):
        for gain in (0.3, 1.0, 1.2, 2.0):
            loop = EFTLoop(H.with_(p_gain=gain), M, 13.84e3, 1519e3)
            poly = loop.characteristic(kind)
            assert routh_unstable_count(poly) == int(np.sum(np.roots(poly).real > 0))


def test_stability_needs_damping_under_over_compensation():
    zetas = np.array([0.005, 0.01, 0.015, 0.02, 0.03, 0.05, 0.08])
    smap = stability_map(BARE, zetas, np.array([0.0, 0.02, 0.05]))
    row = smap.mode_damping[1]  # ε = +2 %
    assert np.all(row[zetas <= 0.015] < 0) and np.all(row[zetas >= 0.02] > 0)
    assert 0.015 < smap.boundary[1] < 0.02
    assert np.all(np.diff(smap.boundary) > 0)  # more over-compensation, more damping needed
    # the batched map equals the one-by-one poles
    one = EFTLoop(H, M, 0.015 * 2 * np.sqrt(1533e3 * M), 1533e3, epsilon=0.02).frame_mode("003")
    assert smap.mode_damping[1, 2] == pytest.approx(-one.real / abs(one), rel=1e-9)


def test_gain_ranges_and_leakage():
    dry = EFTLoop(H.with_(leakage=0.0), M, 13.84e3, 1519e3)
    for kind in ("none", "exact", "003"):
        wet = gain_range(DAMPED, kind)
        low = gain_range(dry, kind)
        assert wet.gain_min < 1.0 < wet.gain_max  # 003's G_p = 1 is in range
        assert low.gain_max < wet.gain_max  # less leakage, lower P gain (003)
        assert 60.0 <= wet.frequency_at_max <= 72.0  # 003's "high-frequency component"
        poles = EFTLoop(H.with_(p_gain=wet.gain_max * 1.01), M, 13.84e3, 1519e3).poles(kind)
        worst = poles[np.argmax(poles.real)]
        assert worst.real > 0 and abs(worst.imag) / (2 * np.pi) == pytest.approx(
            wet.frequency_at_max, rel=0.02
        )


def _decay_damping(x: np.ndarray, dt: float, f_n: float, start: float = 3.0) -> np.ndarray:
    """Damping ratio of a free decay from the slope of its log peaks (per row)."""
    out = []
    for row in x:
        seg = row[int(start / dt) :]
        peaks, _ = find_peaks(seg, distance=int(0.8 / (f_n * dt)))
        slope = np.polyfit(peaks * dt, np.log(seg[peaks]), 1)[0]
        out.append(-slope / (2 * np.pi * f_n))
    return np.array(out)


def _decay_test(tmp_path: Path, zetas: list[float], extra: str = "") -> tuple[np.ndarray, float]:
    text = f"""
[run]
method = "eft"
dt = "0.5 ms"
duration = "12 s"
[excitation]
type = "sine"
amplitude = "0.2 m/s^2"
frequency = "2.88 Hz"
duration = "1 s"
[frame]
case = "eft_no_damper"
friction = "0 N"
damping_ratio = {zetas}
[lab]
type = "eft_actuator"
{extra}
[compensation]
type = "nonlinear"
epsilon = 0.02
"""
    path = tmp_path / "decay.toml"
    path.write_text(text)
    r = run_virtual(load_test(path).method)
    return r.signals["frame_displacement"], r.dt


@pytest.mark.slow
def test_boundary_agrees_with_free_decay_simulations(tmp_path):
    zetas = [0.014, 0.015, 0.016, 0.017]
    x, dt = _decay_test(tmp_path, zetas)
    measured = _decay_damping(x, dt, BARE.natural_frequency)
    assert measured[0] < 0 < measured[-1]
    crossing = np.interp(0.0, measured, zetas)
    boundary = stability_map(BARE, np.array(zetas), np.array([0.02])).boundary[0]
    assert crossing == pytest.approx(boundary, abs=0.0005)


@pytest.mark.slow
def test_zero_mean_scatter_destabilises_no_frame(tmp_path):
    """Flow scattering about the curve by σ = 10 % per sample (003 Fig. 3's grey dots):
    the frames the map says are stable at ε = +2 % stay stable."""
    zetas = [0.02, 0.03, 0.05, 0.08]
    x, dt = _decay_test(tmp_path, zetas, "flow_scatter = 0.10\nscatter_seed = 7")
    measured = _decay_damping(x, dt, BARE.natural_frequency)
    assert np.all(measured > 0)
    mapped = stability_map(BARE, np.array(zetas), np.array([0.02])).mode_damping[0]
    assert np.all(mapped > 0)


@pytest.mark.slow
def test_time_domain_tracking_matches_the_linear_loop(tmp_path):
    path = tmp_path / "frf.toml"
    path.write_text("""
[run]
method = "eft"
dt = "0.5 ms"
[excitation]
type = "white_noise"
rms = "0.1 m/s^2"
f_low = "0.2 Hz"
f_high = "20 Hz"
duration = "120 s"
seed = 3
[frame]
case = "eft_two_dampers"
[lab]
type = "eft_actuator"
[compensation]
type = "nonlinear"
""")
    r = run_virtual(load_test(path).method)
    f, h, _ = simulated_force_tracking(
        r.signals["effective_force_command"][0], r.signals["applied_force"][0], r.dt
    )
    band = (f >= 0.5) & (f <= 10.0)
    static = DAMPED.force_tracking(np.array([1e-3]), "003")[0]
    rel = h[band] / static
    assert np.all(np.abs(20 * np.log10(np.abs(rel))) <= 1.0)
    assert np.all(np.abs(np.degrees(np.angle(rel))) <= 10.0)
    away = band & (np.abs(f - DAMPED.natural_frequency) > 0.3)
    d = h[away] / DAMPED.force_tracking(f[away], "003")
    assert np.all(np.abs(20 * np.log10(np.abs(d))) <= 0.3)
    assert np.all(np.abs(np.degrees(np.angle(d))) <= 2.0)


@pytest.mark.slow
def test_eft_against_the_shake_table():
    table = run_virtual(load_test(EXAMPLES / "eft_table_two_dampers_chirp.toml").method)
    x_t = table.signals["frame_displacement"][0]

    def eft(**compensation: object) -> dict[str, float]:
        test = load_test(EXAMPLES / "eft_two_dampers_chirp.toml", {"compensation": compensation})
        return comparison(run_virtual(test.method).signals["frame_displacement"][0], x_t)

    full = eft()
    assert full["correlation"] >= 0.99
    assert full["peak_ratio"] == pytest.approx(0.92, abs=0.05)
    assert full["normalised_rms_error"] <= 0.12
    assert eft(load_pressure_correction=False)["peak_ratio"] == pytest.approx(0.79, abs=0.04)
    assert eft(type="none")["correlation"] == pytest.approx(0.6, abs=0.1)
