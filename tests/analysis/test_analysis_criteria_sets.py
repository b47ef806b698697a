"""The criteria of every test method on synthetic signals with a known answer.

Each expected value is written here from the definition (closed forms, numpy), never from
the code under test.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from hybridlab import cli
from hybridlab.analysis import criteria
from hybridlab.analysis.base_isolation import response_criteria, twin_correlations
from hybridlab.analysis.component import bingham_fit, component_criteria, energy_per_cycle
from hybridlab.analysis.eft import eft_criteria
from hybridlab.analysis.pns import force_norm_error, pns_loading_criteria
from hybridlab.analysis.tracking import (
    frequency_evaluation_index,
    interface_energy,
    rths_tracking_criteria,
    tracking_indicator,
)
from hybridlab.analysis.truss import inertance, modal_damping, settling_time
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError

DT = 1e-3


def _sine(freq: float, cycles: int, dt: float = DT) -> tuple[np.ndarray, float]:
    """Time of ``cycles`` whole periods (last sample included) and ω."""
    t = np.arange(round(cycles / freq / dt) + 1) * dt
    return t, 2 * math.pi * freq


def _result(signals: dict[str, np.ndarray], units: dict[str, str], **kw: object) -> Result:
    return Result(
        dt=kw.pop("dt", DT),
        signals={k: np.atleast_2d(v) for k, v in signals.items()},
        units=units,
        **kw,
    )


# ------------------------------------------------------------------ actuator tracking


@pytest.mark.parametrize("tau", [2e-3, 10e-3])
def test_tracking_indicator_of_a_delayed_sine_is_the_enclosed_ellipse(tau: float) -> None:
    """x_m = X sin ω(t − τ) encloses π X² sin ωτ per cycle (positive: a lag)."""
    t, w = _sine(2.0, 5)
    x_amp = 3.0
    d = x_amp * np.sin(w * t)
    ti = tracking_indicator(d, x_amp * np.sin(w * (t - tau)))
    assert ti[0] == 0.0
    assert ti[-1] == pytest.approx(5 * math.pi * x_amp**2 * math.sin(w * tau), rel=1e-3)
    # a lead encloses the same area the other way; an amplitude error encloses none
    assert tracking_indicator(d, x_amp * np.sin(w * (t + tau)))[-1] == pytest.approx(
        -ti[-1], rel=1e-3
    )
    assert abs(tracking_indicator(d, 1.2 * d)[-1]) < 1e-9


@pytest.mark.parametrize(("gain", "tau", "freq"), [(0.9, 8e-3, 2.0), (1.05, 3e-3, 5.0)])
def test_fei_of_a_scaled_delayed_sine_gives_its_amplitude_and_delay(
    gain: float, tau: float, freq: float
) -> None:
    t, w = _sine(freq, 20)
    t = t[:-1]  # whole periods in the DFT window
    d = 0.01 * np.sin(w * t)
    x = gain * 0.01 * np.sin(w * (t - tau)) + 0.004  # an offset: the means are removed
    amplitude, delay, f_eq = frequency_evaluation_index(d, x, DT)
    assert amplitude == pytest.approx(gain, rel=1e-6)
    assert delay == pytest.approx(tau, rel=1e-6)
    assert f_eq == pytest.approx(freq, rel=1e-9)


def test_fei_refuses_a_constant_target() -> None:
    with pytest.raises(DataFileError, match="constant"):
        frequency_evaluation_index(np.ones(100), np.ones(100), DT)


def test_interface_energy_of_a_delayed_spring_is_the_negative_damping_of_the_delay() -> None:
    """f = k x_m with x_m = X sin ω(t − τ): ΔE = ∫ f d(x_m − d) = π k X² sin ωτ per cycle,
    and the energy into the spring, ∫ f dx_m, returns to zero over whole cycles."""
    t, w = _sine(1.0, 4)
    k, x_amp, tau = 2.0e6, 0.01, 0.02
    d = x_amp * np.sin(w * t)
    xm = x_amp * np.sin(w * (t - tau))
    into, error, total = interface_energy(d, xm, k * xm)
    assert abs(into) < 1e-6 * total
    assert error == pytest.approx(4 * math.pi * k * x_amp**2 * math.sin(w * tau), rel=1e-4)
    assert total == pytest.approx(4 * 2 * k * x_amp**2, rel=1e-3)  # ∮|k x dx| = 2kX² a cycle


def test_rths_tracking_of_a_result_moves_the_reading_back_one_sample() -> None:
    """The recorded reading of sample k is at t_{k+1}: a recording one sample ahead of the
    target is perfect tracking (TI 0, FEI 1 with no delay)."""
    t, w = _sine(2.0, 4)
    d = 0.01 * np.sin(w * t)
    ahead = 0.01 * np.sin(w * (t + DT))
    r = _result(
        {"target_displacement_1": d, "measured_actuator_displacement": ahead,
         "measured_specimen_force": 1e5 * ahead},
        {"target_displacement_1": "m", "measured_actuator_displacement": "m",
         "measured_specimen_force": "N"},
        method="rths",
    )  # fmt: skip
    values = rths_tracking_criteria(r)
    # the first sample (at rest, 0) against d_0 = 0: exact from sample 1 on
    assert abs(values["TI"][0]) < 1e-6
    assert values["FEI_A"][0] == pytest.approx(1.0, abs=2e-3)
    assert abs(values["FEI_delay"][0]) < 0.01  # ms
    assert abs(values["E_error_pct"][0]) < 0.1


# ------------------------------------------------------------------ base isolation (001)


def _isolation(x: np.ndarray, a: np.ndarray, f: np.ndarray, **kw: object) -> Result:
    return _result(
        {"isolation_displacement": x, "absolute_acceleration": a, "damper_force": f},
        {"isolation_displacement": "m", "absolute_acceleration": "m/s^2", "damper_force": "N"},
        method="shake_table_rths",
        **kw,
    )


def test_base_isolation_rms_is_not_mean_removed_and_peaks_are_absolute() -> None:
    """001 Figs. 13, 15, 17: RMS √mean(y²) — an offset c adds c² to the mean square."""
    t, w = _sine(0.5, 10)
    x = 0.02 + 0.1 * np.sin(w * t)  # a residual 2 cm offset
    a = -0.8 * np.sin(w * t) + 0.05 * t  # a drift
    f = 3e3 * np.cos(w * t)
    v = response_criteria(_isolation(x, a, f))
    assert v["x_rms"][0] == pytest.approx(100 * math.sqrt(0.02**2 + 0.1**2 / 2), rel=1e-3)
    assert v["x_rms"][0] > 100 * np.std(x) * 1.01  # not the standard deviation
    assert v["a_rms"][0] == pytest.approx(float(np.sqrt(np.mean(a**2))), rel=1e-12)
    assert v["x_peak"][0] == pytest.approx(12.0, rel=1e-6)
    assert v["a_peak"][0] == pytest.approx(float(np.max(np.abs(a))), rel=1e-12)
    assert v["f_peak"][0] == pytest.approx(3.0, rel=1e-9)


def test_twin_correlations_are_numpy_corrcoef_over_the_common_samples() -> None:
    rng = np.random.default_rng(1)
    n = 3000
    x, a, f = (rng.standard_normal(n).cumsum() for _ in range(3))
    xt, at, ft = x + rng.standard_normal(n), 5.0 + a * 2, f[::-1].copy()
    run = _isolation(x, a, f)
    twin = _isolation(np.append(xt, [1.0] * 10), np.append(at, [1.0] * 10),
                      np.append(ft, [1.0] * 10))  # fmt: skip
    rho = twin_correlations(run, twin)
    assert rho["rho_x"][0] == pytest.approx(np.corrcoef(x, xt)[0, 1], rel=1e-12)
    assert rho["rho_a"][0] == pytest.approx(1.0, rel=1e-12)  # an offset and a scale
    assert rho["rho_f"][0] == pytest.approx(np.corrcoef(f, ft)[0, 1], rel=1e-12)
    with pytest.raises(DataFileError, match="sampled"):
        twin_correlations(run, _isolation(x, a, f, dt=2 * DT))


# ------------------------------------------------------------------ component test


def test_energy_per_cycle_of_a_viscous_loop_is_pi_c_omega_x2_with_a_stroke_offset() -> None:
    freq, c, x_amp = 1.5, 4.0e4, 0.01
    t, w = _sine(freq, 6)
    t = t + 0.13  # not starting on a crossing
    x = 0.003 + x_amp * np.sin(w * t)  # an offset stroke: the cycles are about its mean
    f = c * x_amp * w * np.cos(w * t)
    assert energy_per_cycle(x, f) == pytest.approx(math.pi * c * w * x_amp**2, rel=1e-3)


def test_bingham_fit_recovers_its_parameters_and_the_error_ignores_a_force_offset() -> None:
    t, w = _sine(1.0, 4)
    v = 0.06 * np.cos(w * t)
    f = 1.2e3 * np.sign(v) + 2.0e4 * v + 300.0
    f_y, c, f0, error = bingham_fit(v, f)
    assert (f_y, c, f0) == pytest.approx((1.2e3, 2.0e4, 300.0), rel=1e-9)
    assert error < 1e-9
    noisy = f + 100.0 * np.sin(7 * w * t)
    expected = 100 * (100.0 / math.sqrt(2)) / float(np.std(noisy))  # rms residual / std f
    assert bingham_fit(v, noisy)[3] == pytest.approx(expected, rel=0.02)


def test_component_criteria_per_member_current() -> None:
    freq, x_amp = 1.0, 0.01
    t, w = _sine(freq, 3)
    x = x_amp * np.sin(w * t + 0.3)  # upward crossings at 0.95, 1.95 and 2.95 s
    v = x_amp * w * np.cos(w * t + 0.3)
    c = np.array([[1e4], [3e4]])
    r = _result(
        {"table_displacement": np.tile(x, (2, 1)), "table_velocity": np.tile(v, (2, 1)),
         "damper_force": c * v, "damper_current": np.array([[0.0], [1.5]]) + 0 * t},
        {"table_displacement": "m", "table_velocity": "m/s", "damper_force": "N",
         "damper_current": "A"},
        method="component_test",
    )  # fmt: skip
    values = component_criteria(r)
    assert values["current"] == pytest.approx([0.0, 1.5])
    assert values["E_cycle"] == pytest.approx(math.pi * c[:, 0] * w * x_amp**2, rel=1e-3)
    assert values["f_peak"] == pytest.approx(c[:, 0] * x_amp * w * 1e-3, rel=1e-5)
    assert values["cycles"] == pytest.approx([2.0, 2.0])  # first to last upward crossing


# ------------------------------------------------------------------ PNS (000 Ch. 6)


def _pns_result(f_scale: float) -> tuple[Result, np.ndarray, np.ndarray, float, float]:
    t, w = _sine(0.5, 4)
    x = 0.01 * np.sin(w * t)
    v = 0.01 * w * np.cos(w * t)
    k_d, c_d = -1.8e6, 5.0e5
    raw = k_d * x + c_d * v
    target = np.where(raw * v > 0, raw, 0.0)  # 000 Eq. (6.16), written out here
    config = (
        '[run]\nmethod = "component_test"\n[control_law]\ntype = "pns"\n'
        'stiffness = "-1800 kN/m"\ndamping = "500 kN*s/m"\n'
    )
    r = _result(
        {"table_displacement": x, "table_velocity": v, "damper_force": f_scale * target},
        {"table_displacement": "m", "table_velocity": "m/s", "damper_force": "N"},
        method="component_test",
        config=config,
    )
    return r, x, v, k_d, c_d


def test_pns_criteria_against_the_eq_6_16_target() -> None:
    r, x, v, k_d, c_d = _pns_result(0.8)
    assert criteria.family(r) == "pns"
    values = pns_loading_criteria(r)
    assert values["E_6_19"][0] == pytest.approx(100 * (0.8 - 1) / 0.8, rel=1e-9)  # Eq. 6.19
    raw = k_d * x + c_d * v
    assert values["realisable"][0] == pytest.approx(100 * np.mean(raw * v > 0), rel=1e-12)
    assert values["F_c_peak"][0] == pytest.approx(
        1e-3 * np.max(np.abs(np.where(raw * v > 0, raw, 0))), rel=1e-12
    )
    f = 0.8 * np.where(raw * v > 0, raw, 0.0)
    assert values["E_damper"][0] == pytest.approx(np.trapezoid(f * v, dx=DT), rel=1e-3)
    assert values["N_f"][0] == pytest.approx(1e-3 * np.trapezoid(np.abs(f), dx=DT), rel=1e-9)


def test_pns_share_of_a_pure_negative_stiffness_is_half_the_time() -> None:
    """C_D = 0: K_D x ẋ > 0 ⇔ x ẋ < 0 — half of every cycle."""
    t, w = _sine(1.0, 4)
    x = 0.01 * np.sin(w * t + 0.1)
    v = np.gradient(x, DT)
    r = _result(
        {"table_displacement": x, "table_velocity": v, "damper_force": 0 * x},
        {"table_displacement": "m", "table_velocity": "m/s", "damper_force": "N"},
        method="component_test",
        config='[control_law]\ntype = "pns"\nstiffness = "-1800 kN/m"\n',
    )
    assert pns_loading_criteria(r)["realisable"][0] == pytest.approx(50.0, abs=0.1)


def test_force_norm_error_eq_6_19_is_signed() -> None:
    f = np.sin(np.linspace(0, 20, 2001))
    assert force_norm_error(f, 0.9 * f, 0.01) == pytest.approx(0.1, rel=1e-9)
    assert force_norm_error(f, 1.1 * f, 0.01) == pytest.approx(-0.1, rel=1e-9)


# ------------------------------------------------------------------ EFT (003)


def test_eft_force_tracking_of_a_delayed_scaled_force() -> None:
    """F(t) = 0.95 F_c(t − τ), its sample k recorded as read at t_{k+1}."""
    t, w = _sine(2.0, 10)
    tau, g = 4e-3, 0.95

    def command(time: np.ndarray) -> np.ndarray:
        return np.where(time > 0, 1e3 * np.sin(w * time) * (1 - np.exp(-time)), 0.0)

    fc = command(t)
    applied = g * command(t - tau)  # F(t_k)
    recorded = np.append(applied[1:], 0.0)  # sample k: F(t_{k+1}); the last is never used
    x = 1e-3 * np.sin(w * t)
    r = _result(
        {"effective_force_command": fc, "applied_force": recorded, "frame_displacement": x,
         "frame_velocity": w * 1e-3 * np.cos(w * t), "frame_acceleration": -w * w * x},
        {"effective_force_command": "N", "applied_force": "N", "frame_displacement": "m",
         "frame_velocity": "m/s", "frame_acceleration": "m/s^2"},
        method="eft",
    )  # fmt: skip
    v = eft_criteria(r)
    err = applied - fc
    assert v["F_nrms"][0] == pytest.approx(
        100 * np.sqrt(np.mean(err**2) / np.mean(fc**2)), rel=1e-9
    )
    assert v["F_peak_error"][0] == pytest.approx(
        100 * np.max(np.abs(err)) / np.max(np.abs(fc)), rel=1e-9
    )
    assert v["F_delay"][0] == pytest.approx(1e3 * tau, abs=0.05)
    assert v["F_peak"][0] == pytest.approx(1e-3 * np.max(np.abs(applied)), rel=1e-9)
    assert v["x_peak"][0] == pytest.approx(1.0, rel=1e-6)
    assert criteria.family(r) == "eft"


# ------------------------------------------------------------------ truss (002)


def test_modal_damping_and_inertance_of_an_sdof() -> None:
    m, k, zeta = 2.0, 8.0e4, 0.03
    c = 2 * zeta * math.sqrt(k * m)
    a = np.array([[0.0, 1.0], [-k / m, -c / m]])
    z, f = modal_damping(a, 1)
    assert z[0] == pytest.approx(zeta, rel=1e-9)
    assert f[0] == pytest.approx(math.sqrt(k / m) / (2 * math.pi), rel=1e-9)
    f_hz = np.array([5.0, 31.8, 80.0])
    w = 2 * math.pi * f_hz
    h = inertance(a, 1, np.array([[m]]), 0, 0, f_hz)
    assert h == pytest.approx(-(w**2) / (k - m * w**2 + 1j * c * w), rel=1e-9)


def test_settling_time_of_a_decaying_sine() -> None:
    """e^{−σt} sin ωt: the last sample at 2 % of the peak lies within the half period
    before the envelope falls to 2 % of the peak."""
    t = np.arange(20001) * 1e-3
    sigma, freq = 1.5, 8.0
    y = np.exp(-sigma * t) * np.sin(2 * math.pi * freq * t)
    ts = settling_time(t, y, 0.0)
    t_envelope = math.log(1 / (0.02 * np.max(np.abs(y)))) / sigma
    assert t_envelope - 0.5 / freq <= ts <= t_envelope
    assert settling_time(t, y, 0.5) == pytest.approx(ts - 0.5, rel=1e-12)
    assert math.isnan(settling_time(t[:500], y[:500], 0.0))


# ------------------------------------------------------------------ the sets and the CLI


def test_every_family_has_its_default_set() -> None:
    families = {fam for _, _, fams in criteria.listing() for fam in fams}
    assert {"ifdl", "rths", "shake_table_rths", "pns", "component_test", "eft",
            "shake_table_frame", "proof_mass_control", "force_feedback"} <= families  # fmt: skip
    r = _pns_result(1.0)[0]
    assert criteria.get(None, r).name == "pns"
    rths = _result({"x": np.zeros(3)}, {}, method="rths")
    assert criteria.get(None, rths).name == "rths-benchmark+rths-tracking"
    with pytest.raises(HybridlabError, match="no criteria set is the default"):
        criteria.get(None, _result({"x": np.zeros(3)}, {}, method="shaker_characterisation"))


def test_a_missing_signal_names_the_method_and_its_sets(tmp_path, capsys) -> None:
    r, *_ = _pns_result(1.0)
    path = r.save(tmp_path / "pns.h5")
    assert cli.main(["indices", str(path), "--criteria", "table-5.4"]) == 2
    err = capsys.readouterr().err
    assert "pns result" in err and "the sets for pns results: pns" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_criteria_list_names_every_set_and_its_methods(capsys) -> None:
    assert cli.main(["indices", "--criteria", "list"]) == 0
    out = capsys.readouterr().out
    for name in criteria.names():
        assert name in out
    assert "shake_table_rths" in out and "proof_mass_control" in out
    assert cli.main(["indices"]) == 2
    assert "--criteria list" in capsys.readouterr().err


def test_a_member_stopped_at_once_gives_nan_and_the_others_their_values() -> None:
    """A sweep's batch keeps going when one member trips at its first sample."""
    t, w = _sine(1.0, 3)
    y = np.sin(w * t + 0.3)
    stopped = np.full_like(y, np.nan)
    iso = _isolation(np.stack([0.1 * y, stopped]), np.stack([y, stopped]),
                     np.stack([1e3 * y, stopped]))  # fmt: skip
    v = response_criteria(iso)
    assert v["x_peak"][0] == pytest.approx(10.0, rel=1e-4) and math.isnan(v["x_peak"][1])
    rths = _result(
        {"target_displacement_1": np.stack([y, y]),
         "measured_actuator_displacement": np.stack([y, stopped]),
         "measured_specimen_force": np.stack([y, stopped])},
        {},
        method="rths",
    )  # fmt: skip
    values = rths_tracking_criteria(rths)
    assert all(math.isnan(v[1]) and math.isfinite(v[0]) for v in values.values())


def test_a_run_before_its_excitation_starts_has_undefined_criteria(tmp_path, capsys) -> None:
    """J1 correlates and J2–J9 divide by spreads and peaks that are zero before the record
    starts: every criterion is undefined, written as ``null`` by ``--json`` (exit 0, no
    warning, no error), as a short dry run of a benchmark case is before its record."""
    names = ["actuator_displacement", "target_displacement_1", "specimen_force",
             *(f"floor_displacement_{i}" for i in (1, 2, 3)),
             *(f"reference_displacement_{i}" for i in (1, 2, 3))]  # fmt: skip
    r = _result({n: np.zeros(50) for n in names}, {n: "m" for n in names}, method="rths")
    path = r.save(tmp_path / "rest.h5")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status = cli.main(["indices", str(path), "--criteria", "rths-benchmark", "--json"])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    values = json.loads(out)
    assert sorted(values) == [f"J{i}" for i in range(1, 10)]
    assert all(v["value"] is None for v in values.values())
