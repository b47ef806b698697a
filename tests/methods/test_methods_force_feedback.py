"""The force-feedback method (004) in the time domain against its sampled loop model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hybridlab.analysis.viv import viv_coefficients
from hybridlab.cli import main
from hybridlab.config import prepare
from hybridlab.control.virtual_dynamics import discrete_closed_loop
from hybridlab.engine.executor import run_virtual
from hybridlab.errors import ConfigError
from hybridlab.identify.damping import logarithmic_decrement

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def config(excitation: dict, **dynamics: object) -> dict:
    return {
        "run": {"method": "force_feedback", "dt": "1 ms"},
        "virtual_dynamics": {"mass_ratio": 4, "natural_frequency": "5 rad/s", **dynamics},
        "lab": {"type": "linear_drive"},
        "excitation": excitation,
    }


def member_loop(test, b: int):
    m = test.method.members[b]
    return discrete_closed_loop(m.side.plant.sampled, m.controller)


def pole_damping(loop) -> float:
    s = np.log(loop.poles().astype(complex)) / loop.dt
    p = s[np.argmin(np.abs(s - 5j))]
    return float(-p.real / abs(p))


@pytest.mark.slow
def test_time_domain_run_is_the_sampled_loop_model(tmp_path: Path) -> None:
    """Sample by sample, the compiled method equals the linear model of the analysis."""
    test = prepare(
        config(
            {
                "type": "sine_force",
                "amplitude": "1 N",
                "frequency": ["3 rad/s", "5 rad/s"],
                "duration": "8 s",
            },
            damping_ratio=0.05,
        ),
        tmp_path,
    )
    result = run_virtual(test.method)
    for b in range(2):
        loop = member_loop(test, b)
        force = result["software_force"][b]
        x = np.zeros(loop.a.shape[0])
        y = np.empty(force.size)
        for k, f in enumerate(force):  # recorded sample k is the state after tick k
            x = loop.a @ x + loop.b[:, 0] * f
            y[k] = loop.c[0] @ x
        got = result["cylinder_displacement"][b]
        assert np.max(np.abs(got - y)) < 1e-9 * np.max(np.abs(y))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("dynamics", "lab", "offset"),
    [({}, {}, None), ({"lead": "180 rad/s"}, {}, 0.0), ({}, {"cylinder_mass": "0 kg"}, 0.0)],
)
def test_pluck_log_decrement_is_the_closed_loop_pole_damping(
    tmp_path: Path, dynamics: dict, lab: dict, offset: float | None
) -> None:
    cfg = config({"type": "pluck", "deflection": "10 mm", "ramp": "2 s", "hold": "1 s",
                  "duration": "30 s"}, damping_ratio=[0.0, 0.01], **dynamics)  # fmt: skip
    cfg["lab"].update(lab)
    test = prepare(cfg, tmp_path)
    result = run_virtual(test.method)
    release = test.method.attributes["release_time"]
    start = round(release / result.dt) + 50
    y = result["cylinder_displacement"][:, start:]
    zeta, _ = logarithmic_decrement(y, result.dt, threshold=0.01)
    cycles = (y.shape[1] * result.dt) * 5.0 / (2 * np.pi)
    assert cycles >= 19
    found = []
    for b, zeta_c in enumerate((0.0, 0.01)):
        expected = pole_damping(member_loop(test, b))
        assert zeta[b] == pytest.approx(expected, abs=2e-5)
        found.append(zeta[b] - zeta_c)
    assert found[1] == pytest.approx(found[0], abs=2e-5)
    if offset is not None:
        assert found[0] == pytest.approx(offset, abs=1e-5)
        assert found[1] == pytest.approx(offset, abs=1e-5)
    else:
        assert found[0] == pytest.approx(0.15 * (1 / 180) * 5.0 / 2, rel=0.02)


def test_bad_input_names_the_key(tmp_path: Path) -> None:
    cfg = config({"type": "sine_force", "frequency": "5 rad/s", "duration": "1 s"})
    with pytest.raises(ConfigError, match=r"excitation\.amplitude"):
        prepare(cfg, tmp_path)
    cfg = config({"type": "none", "duration": "1 s"}, reduced_velocity=6.0)
    with pytest.raises(ConfigError, match="natural_frequency or reduced_velocity"):
        prepare(cfg, tmp_path)
    cfg = config({"type": "none", "duration": "1 s"})
    cfg["lab"]["rigid"] = False
    with pytest.raises(ConfigError, match=r"lab\.rigid.*unstable.*rad/s"):
        prepare(cfg, tmp_path)


@pytest.mark.slow
def test_example_through_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fr.h5"
    src = (EXAMPLES / "force_feedback_frequency_response_wn5_zeta005.toml").read_text()
    short = tmp_path / "fr.toml"
    short.write_text(src.replace('duration = "200 s"', 'duration = "60 s"'))
    assert main(["run", str(short), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    assert main(["indices", str(out), "--criteria", "viv", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    zeta = np.array(rep["zeta_energy"]["value"])
    omega = np.array(rep["omega"]["value"])
    assert zeta.size == 13
    np.testing.assert_allclose(omega, np.arange(2.0, 8.01, 0.5), rtol=1e-4)
    # the damping error line of 004 Fig. 7: about 0.0034 s per rad/s of ω_mod
    slope = np.polyfit(5.0 * (1 - (omega / 5.0) ** 2), zeta, 1)[0]
    assert slope == pytest.approx(0.0034, rel=0.05)


@pytest.mark.slow
def test_forced_vibration_energy_crossing_brackets_the_free_amplitude(tmp_path: Path) -> None:
    """004 Fig. 15: at V_r = 6 the forced C_lv changes sign between A/D 0.5 and 0.8, where
    free vibration settles (A/D ≈ 0.66 for ζ = 0.01); C_lv > 0 feeds the motion."""
    cfg = config(
        {
            "type": "sine_motion",
            "amplitude": ["38.1 mm", "60.96 mm"],
            "frequency": "3.4355 rad/s",
            "ramp": "10 s",
            "duration": "80 s",
        },
    )
    cfg["virtual_dynamics"] = {"mass_ratio": 4, "reduced_velocity": 6.0}
    cfg["specimen"] = {"type": "wake_oscillator"}
    test = prepare(cfg, tmp_path)
    c = viv_coefficients(run_virtual(test.method, config=test.config_text), 0.4)
    np.testing.assert_allclose(c["A_D"], [0.5, 0.8], rtol=2e-3)
    np.testing.assert_allclose(c["omega"], 3.4355, rtol=1e-4)
    assert c["C_lv"][0] > 0.0 > c["C_lv"][1]


@pytest.mark.slow
def test_viv_calibrate_runs_agree_with_the_model(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path) -> None:  # fmt: skip
    src = (EXAMPLES / "force_feedback_calibration.toml").read_text()
    small = src.replace(
        'natural_frequencies = ["3 rad/s", "5 rad/s", "7 rad/s"]',
        'natural_frequencies = ["7 rad/s"]\n'
        'forcing_frequencies = ["4 rad/s", "5.5 rad/s", "8 rad/s", "9.5 rad/s"]',
    )
    small = small.replace('settle = "120 s"', 'settle = "40 s"').replace(
        "cycles = 20", "cycles = 8"
    )
    path = tmp_path / "cal.toml"
    path.write_text(small)
    reports = []
    for extra in ([], ["--model"]):
        assert main(["viv-calibrate", str(path), "--json", *extra]) == 0
        reports.append(json.loads(capsys.readouterr().out)["lines"][0])
    runs, model = reports
    assert runs["slope"] == pytest.approx(model["slope"], rel=0.01)
    assert runs["intercept"] == pytest.approx(model["intercept"], abs=5e-5)


@pytest.mark.slow
def test_report_figure_of_a_sweep(tmp_path: Path) -> None:
    from hybridlab.report.figures import write_figures

    cfg = config({"type": "none", "duration": "20 s"}, damping_ratio=0.05)
    cfg["virtual_dynamics"] = {"mass_ratio": 4, "reduced_velocity": [5.0, 6.0]}
    cfg["specimen"] = {"type": "wake_oscillator"}
    test = prepare(cfg, tmp_path)
    result = run_virtual(test.method, config=test.config_text)
    written = write_figures(result, tmp_path)
    assert (tmp_path / "viv_response.png") in written
    assert (tmp_path / "viv_response.png").stat().st_size > 10_000
