"""The damping error of the force-feedback loop (004 Eq. 30–31, Fig. 7) and its correction."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hybridlab.analysis.damping_error import fit_line, model_damping_error
from hybridlab.cli import main
from hybridlab.control.virtual_dynamics import (
    REFERENCE_ROLL_OFFS,
    DesiredSystem,
    LoopShapingDesign,
)
from hybridlab.plants.linear_drive import REFERENCE_DRIVE, REFERENCE_RIG, LinearDrivePlant

DT = 1e-3
TAU = 1 / 180
OMEGA_F = 2 * np.pi * 33
VOLUME = np.pi / 4 * 0.0762**2 * 0.6
OMEGA = np.linspace(2.0, 8.0, 25)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def line(wn: float, zeta: float = 0.01, mc: float | None = None, lead: float | None = None):
    rig = REFERENCE_RIG if mc is None else replace(REFERENCE_RIG, cylinder_mass=mc)
    plant = LinearDrivePlant(REFERENCE_DRIVE, rig, TAU, OMEGA_F)
    desired = DesiredSystem.from_viv(4, zeta, wn, VOLUME)
    design = LoopShapingDesign(desired, OMEGA_F, rig.cylinder_mass, lead=lead)
    return plant, design, fit_line(OMEGA, model_damping_error(plant, design, DT, OMEGA), zeta, wn)


def lag() -> float:
    """τ_L: the delay and the two roll-offs' low-frequency lags 2ζ_r/ω_r."""
    return TAU + sum(r.lag for r in REFERENCE_ROLL_OFFS)


@pytest.mark.parametrize("wn", [3.0, 5.0, 7.0])
def test_damping_error_is_a_line_with_the_derived_slope_and_intercept(wn: float) -> None:
    """a = (τ_L − (M_c/M) τ)/2, b = (M_c/M) τ ω_n/2 (docs/force_feedback.md)."""
    _, design, fit = line(wn)
    ratio = REFERENCE_RIG.cylinder_mass / design.desired.mass
    assert fit.residual < 2e-5
    assert fit.slope == pytest.approx((lag() - ratio * TAU) / 2, rel=0.01)
    assert fit.intercept == pytest.approx(ratio * TAU * wn / 2, rel=0.01)


def test_without_cylinder_mass_the_intercept_vanishes() -> None:
    _, _, fit = line(5.0, mc=1e-9)
    assert abs(fit.intercept) < 1e-5
    assert fit.slope == pytest.approx(lag() / 2, rel=0.01)


def test_the_lead_removes_the_intercept_and_most_of_the_slope() -> None:
    _, _, plain = line(5.0)
    _, _, lead = line(5.0, lead=180.0)
    assert abs(lead.intercept) < 1e-5
    assert lead.slope < 0.35 * plain.slope
    assert lead.slope == pytest.approx(sum(r.lag for r in REFERENCE_ROLL_OFFS) / 2, rel=0.02)


@pytest.mark.parametrize("wn", [3.0, 5.0, 7.0])
def test_correction_per_omega_n_hits_the_target(wn: float) -> None:
    plant, design, fit = line(wn)
    omega = np.linspace(2.0, 8.0, 13)
    for target in (0.0018, 0.01, 0.05):
        for w, zeta_c in zip(omega, fit.corrected_command(target, omega), strict=True):
            d = replace(design, desired=design.desired.with_damping_ratio(float(zeta_c)))
            zeta_s = model_damping_error(plant, d, DT, np.array([w]))[0]
            assert abs(zeta_s - target) <= 2.5e-4


def test_one_line_over_all_runs_within_1_2e_3() -> None:
    fits = [line(wn) for wn in (3.0, 5.0, 7.0)]
    a = np.mean([f.slope for _, _, f in fits])
    b = np.mean([f.intercept for _, _, f in fits])
    omega = np.linspace(2.0, 8.0, 13)
    worst = 0.0
    for plant, design, _ in fits:
        wn = design.desired.natural_frequency
        for target in (0.0018, 0.01, 0.05):
            for w in omega:
                zeta_c = target - (a * wn * (1 - (w / wn) ** 2) + b)
                d = replace(design, desired=design.desired.with_damping_ratio(zeta_c))
                worst = max(
                    worst, abs(model_damping_error(plant, d, DT, np.array([w]))[0] - target)
                )
    assert worst <= 1.2e-3


def test_viv_calibrate_model_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["viv-calibrate", str(EXAMPLES / "force_feedback_calibration.toml"),
                 "--model", "--json"]) == 0  # fmt: skip
    rep = json.loads(capsys.readouterr().out)
    assert [r["natural_frequency"] for r in rep["lines"]] == [3.0, 5.0, 7.0]
    for r in rep["lines"]:
        ratio = REFERENCE_RIG.cylinder_mass / (4 * 1000 * VOLUME)
        assert r["intercept"] == pytest.approx(ratio * TAU * r["natural_frequency"] / 2, rel=0.02)
        assert r["residual"] < 2e-5
    assert rep["units"]["slope"] == "s"


def test_viv_calibrate_bad_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[calibration]\nnatural_frequencies = "5 rad/s"\n')
    assert main(["viv-calibrate", str(bad), "--model"]) == 2
    err = capsys.readouterr().err
    assert "calibration.natural_frequencies" in err and "Traceback" not in err
