"""The EFT method, its shake-table twin and the identification tests, from their files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.errors import ConfigError
from hybridlab.identify.servovalve import fit_flow_curve, fit_servovalve
from hybridlab.plants.force_actuator import ServoHydraulics

EXAMPLES = Path(__file__).parents[2] / "examples"
H = ServoHydraulics()


def test_bad_inputs_name_the_key(tmp_path):
    text = (EXAMPLES / "eft_two_dampers_chirp.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('preset = "reference"', 'preset = "reference"\nmode = "stroke"'))
    with pytest.raises(ConfigError, match=r"lab\.type"):
        load_test(bad)
    bad.write_text(text.replace("alpha = 0.1", "alpha = 1.5"))
    with pytest.raises(ConfigError, match=r"compensation\.alpha"):
        load_test(bad)
    bad.write_text(
        text.replace('case = "eft_two_dampers"', 'case = "eft_two_dampers"\nmass = "-1 kg"')
    )
    with pytest.raises(ConfigError, match=r"frame\.mass"):
        load_test(bad)
    out = tmp_path / "x.h5"
    bad.write_text(text.replace('type = "eft_actuator"', 'type = "eft_actuator"\nleakage = "5"'))
    assert main(["run", str(bad), "-o", str(out)]) == 2
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("eft_*.toml")))
def test_every_example_builds_and_runs_briefly(name):
    test = load_test(EXAMPLES / name, {"run": {"duration": "1 s"}} if "ident" not in name else {})
    result = run_virtual(test.method, n_steps=min(test.n_steps, 2000))
    x = result.signals.get("frame_displacement", result.signals.get("floor_displacement_1"))
    assert x is not None and np.all(np.isfinite(x))


@pytest.mark.slow
def test_cli_runs_an_example(tmp_path):
    out = tmp_path / "table.h5"
    assert main(["run", str(EXAMPLES / "eft_table_two_dampers_chirp.toml"), "-o", str(out)]) == 0
    assert out.exists()


@pytest.mark.slow
def test_identification_from_virtual_tests_with_noise():
    flow = run_virtual(load_test(EXAMPLES / "eft_identification_flow_curve.toml").method)
    fit = fit_flow_curve(
        flow.signals["measured_frame_displacement"],
        flow.signals["measured_spool_opening"],
        flow.dt,
        H.piston_area,
    )
    true = H.no_load_flow * np.asarray(H.flow_curve)
    assert np.max(np.abs(fit.flow - true)) <= 0.01 * H.no_load_flow
    sweep = run_virtual(load_test(EXAMPLES / "eft_identification_valve_sweep.toml").method)
    valve = fit_servovalve(
        sweep.signals["stroke_command_voltage"][0], sweep.signals["measured_spool_opening"][0],
        sweep.dt,
    )  # fmt: skip
    assert valve.valve_gain == pytest.approx(0.1, rel=0.005)
    assert valve.frequency == pytest.approx(57.5, rel=0.005)
    assert valve.damping == pytest.approx(0.8, rel=0.005)
    assert valve.delay == pytest.approx(4.43e-3, rel=0.01)


@pytest.mark.slow
def test_plot_writes_the_force_figure(tmp_path):
    from hybridlab.report.figures import write_figures

    test = load_test(EXAMPLES / "eft_two_dampers_chirp.toml", {"run": {"duration": "2 s"}})
    written = write_figures(run_virtual(test.method), tmp_path)
    assert (tmp_path / "eft_forces.png") in written
    assert (tmp_path / "frame_response.png") in written
    table = load_test(EXAMPLES / "eft_table_two_dampers_chirp.toml", {"run": {"duration": "2 s"}})
    table_result = run_virtual(table.method)
    written = write_figures(table_result, tmp_path / "table")
    assert [p.name for p in written] == ["frame_response.png"]
    # hybridlab plot EFT.h5 --reference TABLE.h5 adds the comparison of the two
    eft_path = run_virtual(test.method).save(tmp_path / "eft.h5")
    table_path = table_result.save(tmp_path / "table.h5")
    out = tmp_path / "compared"
    assert main(["plot", str(eft_path), "--reference", str(table_path), "-o", str(out)]) == 0
    assert (out / "eft_vs_shake_table.png").stat().st_size > 10_000


def test_eft_stability_report_keys(capsys):
    """``hybridlab stability FILE.toml --json`` on an EFT file: the P-gain range per
    compensation around the file's G_p = 1."""
    import json

    assert main(["stability", str(EXAMPLES / "eft_two_dampers_chirp.toml"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    for kind in ("none", "exact", "003"):
        assert rep[kind]["gain_min"] < 1.0 < rep[kind]["gain_max"]
        assert rep[kind]["stable_at_gain"]
    assert rep["natural_velocity_damping"] == pytest.approx(H.natural_velocity_damping)


@pytest.mark.slow
def test_eft_identify_from_the_command_line(tmp_path, capsys):
    import json

    out = tmp_path / "sweep.h5"
    assert (
        main(["run", str(EXAMPLES / "eft_identification_valve_sweep.toml"), "-o", str(out)]) == 0
    )
    capsys.readouterr()
    assert main(["identify", "servovalve", str(out), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["valve_frequency"] == pytest.approx(57.5, rel=0.005)
    assert fit["delay"] == pytest.approx(4.43e-3, rel=0.01)
    assert main(["identify", "servovalve", str(tmp_path / "missing.h5")]) == 2


def test_identification_needs_the_matching_setup(tmp_path):
    text = (EXAMPLES / "eft_identification_valve_sweep.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('mode = "blocked"', 'mode = "stroke"'))
    with pytest.raises(ConfigError, match=r"lab\.mode"):
        load_test(bad)
    bad.write_text(text.replace("amplitude = 0.2", "amplitude = 1.5"))
    with pytest.raises(ConfigError, match=r"command\.amplitude"):
        load_test(bad)
    bad.write_text(text.replace("[lab]", "[compensation]\ntype = 'none'\n[lab]"))
    with pytest.raises(ConfigError, match="compensation"):
        load_test(bad)


def test_frame_or_shear_frame_not_both(tmp_path):
    text = (EXAMPLES / "eft_two_story_chirp.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text + '\n[frame]\ncase = "eft_two_dampers"\n')
    with pytest.raises(ConfigError, match="shear_frame"):
        load_test(bad)
    bad.write_text(text.replace('"2000 kN/m"]', '"2000 kN/m", "1 kN/m"]'))
    with pytest.raises(ConfigError, match=r"shear_frame\.stiffnesses"):
        load_test(bad)
