"""Multi-axial RTHS: the maRTHS benchmark's partition, batching, noise and the safe stop."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.methods.multi_axial_rths import InterfaceForce
from hybridlab.report.figures import result_figures
from hybridlab.structures.marths import benchmark_folder

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NOMINAL = EXAMPLES / "marths_nominal.toml"
CHECK = EXAMPLES / "marths_partition_check.toml"  # the subtracted model, one step late


@pytest.fixture(autouse=True)
def _benchmark(records_dir: Path) -> None:
    if not (benchmark_folder() / "K_matrix.csv").is_file():
        pytest.skip(f"the maRTHS benchmark folder {benchmark_folder()} is absent")


def nrms(x: np.ndarray, r: np.ndarray) -> float:
    return 100 * float(np.std(x - r, ddof=1) / np.std(r, ddof=1))


def _errors(result) -> list[float]:
    names = [(f"trial_displacement_{j}", f"reference_trial_displacement_{j}") for j in (1, 3)]
    names += [
        (f"response_displacement_{j}", f"reference_response_displacement_{j}") for j in (1, 3)
    ]
    return [nrms(result[a][0], result[b][0]) for a, b in names]


def _run(overrides: dict, force: InterfaceForce | None = None):
    test = load_test(CHECK, overrides).method
    if force is not None:
        test.members[0].force = force
    return run_virtual(test)


def test_the_partition_reproduces_the_reference_within_1_percent() -> None:
    base = {"run": {"duration": "12 s"}}
    coarse = _errors(_run(base))
    assert max(coarse) < 1.0, coarse  # x (U27), θ21 and two story DOFs
    # one step late is a first-order coupling: half the step, half the error
    fine = _errors(_run({**base, "run": {"duration": "12 s", "dt": "0.48828125 ms"}}))
    np.testing.assert_allclose(np.array(fine) / np.array(coarse), 0.5, atol=0.08)


def test_the_check_sees_a_bay_1_percent_off_and_a_missing_force() -> None:
    short = {"run": {"duration": "12 s"}}
    exact = _errors(_run(short))
    f = load_test(CHECK, short).method.members[0].force
    stiffer = InterfaceForce(1.01 * f.stiffness, f.damping, f.mass)
    assert np.all(np.array(_errors(_run(short, stiffer))) > 1.1 * np.array(exact))
    nothing = InterfaceForce(0 * f.stiffness, 0 * f.damping, 0 * f.mass)
    assert min(_errors(_run(short, nothing))) > 20.0


def test_a_batch_of_trials_equals_the_trials_run_one_by_one() -> None:
    trials = [0, 3, 11]
    run = {"duration": "6 s"}
    batched = run_virtual(load_test(NOMINAL, {"run": run, "lab": {"trial": trials}}).method)
    assert batched.batch == 3
    names = ["trial_displacement_1", "trial_displacement_2", "stroke_command_1",
             "measured_displacement_2", "command_voltage_1"]  # fmt: skip
    for b, trial in enumerate(trials):
        alone = run_virtual(load_test(NOMINAL, {"run": run, "lab": {"trial": trial}}).method)
        for name in names:
            np.testing.assert_allclose(batched[name][b], alone[name][0], rtol=1e-12, atol=1e-18)
    # the trials are different plants
    assert np.max(np.abs(batched["stroke_command_1"][1] - batched["stroke_command_1"][0])) > 1e-6


def test_the_seeded_noise_repeats_and_noise_off_is_clean() -> None:
    run = {"duration": "4 s"}
    on = run_virtual(load_test(NOMINAL, {"run": run}).method)
    again = run_virtual(load_test(NOMINAL, {"run": run}).method)
    off = run_virtual(load_test(NOMINAL, {"run": run, "lab": {"noise": False}}).method)
    np.testing.assert_array_equal(on["stroke_command_1"], again["stroke_command_1"])
    noise = on["measured_displacement_1"][0] - on["actuator_displacement_1"][0]
    assert np.std(noise) == pytest.approx(np.sqrt(1.5e-7 * 1024) * 1e-3, rel=0.05)
    np.testing.assert_array_equal(
        off["measured_displacement_1"][0], off["actuator_displacement_1"][0]
    )
    drawn = result_figures(on)
    assert "marths_tracking.png" in [name for name, _ in drawn]


def test_a_trip_of_one_actuator_ramps_both_to_rest_together() -> None:
    limits = {"actuator_stroke": "1.5 mm", "ramp_time": "50 ms"}
    result = run_virtual(load_test(NOMINAL, {"run": {"duration": "8 s"}, "limits": limits}).method)
    trips = [e for e in result.events if e.kind == "limit_trip"]
    assert len(trips) == 1 and "actuator stroke 2" in trips[0].message
    a1, a2 = result["actuator_displacement_1"][0], result["actuator_displacement_2"][0]
    c1, c2 = result["stroke_command_1"][0], result["stroke_command_2"][0]
    k = int(np.argmax(np.abs(a2) > 1.5e-3))
    assert np.all(np.abs(a1[: k + 1]) < 1.5e-3)  # actuator 1 was within its limit
    end = np.flatnonzero(np.isfinite(c1))[-1]
    ramp = slice(k + 2, end)
    assert end - k > 40  # 50 ms at 1024 Hz
    # one ramp for both: the commands keep their ratio on the way to rest
    ratio = c1[ramp] / c2[ramp]
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)
    assert abs(c1[end]) < 1e-12 and abs(c2[end]) < 1e-12


def test_the_nominal_run_prints_j1_to_j10_with_units_noise_on_and_off(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    off = tmp_path / "off.toml"
    off.write_text(NOMINAL.read_text().replace("noise = true", "noise = false"))
    values = {}
    for name, path in (("on", NOMINAL), ("off", off)):
        out = tmp_path / f"{name}.h5"
        assert main(["run", str(path), "-o", str(out)]) == 0
        printed = capsys.readouterr().out
        assert "command voltage 1" in printed and "command voltage 2" in printed
        assert main(["indices", str(out), "--criteria", "marths", "--json"]) == 0
        values[name] = json.loads(capsys.readouterr().out)
    for v in values.values():
        prefixes = {k.split("_")[0] for k in v}
        assert {f"J{i}" for i in range(1, 11)} <= prefixes
        assert v["J1_1"]["unit"] == "ms" and v["J2_1"]["unit"] == "%"
        assert v["V1"]["unit"] == "V" and 0 < v["V1"]["value"] < 3.8
        assert v["realisable"]["value"] == 1.0
    # the noise adds tracking error; the model errors against the reference hardly change
    assert values["on"]["J2_1"]["value"] > values["off"]["J2_1"]["value"]
    assert values["on"]["J8_U26"]["value"] == pytest.approx(
        values["off"]["J8_U26"]["value"], abs=0.5
    )
