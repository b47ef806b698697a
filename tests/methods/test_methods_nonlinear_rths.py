"""Actuator RTHS with a yielding numerical substructure: the loop, the energy balance,
the interface energy as the online sign of a destabilising delay, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab import cli
from hybridlab.analysis import criteria
from hybridlab.analysis.energy import energy_criteria
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.errors import ConfigError
from hybridlab.integrators.nonlinear import nonlinear_advance, nonlinear_reset

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE = EXAMPLES / "nonlinear_shear_building_elcentro.toml"
SPRING = 20e6  # N/m, the example's specimen


def member(test):  # type: ignore[no-untyped-def]
    return test.members[0] if hasattr(test, "members") else test


def run(overrides: dict) -> tuple[object, object]:
    test = load_test(EXAMPLE, overrides).method
    return run_virtual(test), member(test)


@pytest.mark.records
@pytest.mark.parametrize("integrator", ["cr", "kr_alpha", "central_difference", "hht"])
def test_the_loop_holds_the_spring_force_of_the_last_command_over_each_step(
    records_dir: Path, integrator: str
) -> None:
    """With the ideal actuator the step ``t_k → t_{k+1}`` holds ``k_s d(t_k)`` (the force
    the command of tick ``k`` produced, read at ``t_{k+1}``): the same integrator stepped
    here in a loop of its own."""
    result, test = run({"run": {"duration": "4 s", "integrator": integrator}})
    integ = test.numerical
    p, ag = integ.parameters, test.excitation[0]
    s = np.zeros(integ.state_size)
    nonlinear_reset(p, s, ag[0])
    x = np.zeros((ag.size, integ.n))
    for k in range(1, ag.size):
        nonlinear_advance(p, s, ag[k - 1], ag[k], np.array([SPRING * s[0]]))
        x[k] = s[: integ.n]
    got = np.stack([result[f"floor_displacement_{i + 1}"][0] for i in range(integ.n)], 1)
    assert np.abs(got - x).max() < 1e-12 * np.abs(x).max()
    assert criteria.applicable(result) == ["energy", "rths-tracking"]


@pytest.mark.records
def test_the_energy_balance_of_the_example_with_the_ideal_side_closes(records_dir: Path) -> None:
    for integrator in ("cr", "kr_alpha", "central_difference"):
        result, _ = run({"run": {"integrator": integrator}})
        index = energy_criteria(result)
        assert index["balance_error_pct"][0] < 0.5, integrator
        assert index["hysteretic_pct"][0] > 30.0  # the stories yield
        e = {k: result[f"energy_{k}"][0] for k in
             ("input", "kinetic", "damping", "strain", "hysteretic", "interface")}  # fmt: skip
        rest = e["input"] - e["kinetic"] - e["damping"] - e["strain"] - e["hysteretic"]
        rest -= e["interface"]
        peak = np.abs(e["input"]).max()
        assert np.abs(rest - result["energy_balance_error"][0]).max() < 1e-9 * peak


def onset(series: np.ndarray, threshold: float, dt: float) -> float:
    """First time (s) ``series`` exceeds ``threshold``; inf if never."""
    over = np.flatnonzero(series > threshold)
    return over[0] * dt if over.size else np.inf


@pytest.mark.records
def test_a_destabilising_delay_shows_in_the_interface_energy_before_the_response(
    records_dir: Path,
) -> None:
    """A 200 MN/m specimen behind a 25-sample (50 ms) actuator delay, whose response keeps
    growing after the strong motion: the energy the loop pumps into the structure,
    ``−E_F``, passes 5 % of the delay-free run's input energy (where the delay-free
    interface stays below 1 %) seconds before any floor exceeds 1.5 × its delay-free peak."""
    base = {"run": {"duration": "20 s"}, "specimen": {"stiffness": "200 MN/m"},
            "excitation": {"peak": "0.5 m/s^2"},
            "limits": {"actuator_stroke": "1 m", "actuator_force": "1 GN"}}  # fmt: skip
    ideal, _ = run(base)
    delayed, _ = run({**base, "lab": {"type": "delayed_actuator", "delay_samples": 25}})
    dt = ideal.dt
    e0 = np.abs(ideal["energy_input"][0]).max()
    t_energy = onset(-delayed["energy_interface"][0], 0.05 * e0, dt)
    floors = [f"floor_displacement_{i + 1}" for i in range(10)]
    t_response = min(
        onset(np.abs(delayed[f][0]), 1.5 * np.abs(ideal[f][0]).max(), dt) for f in floors
    )
    assert t_response < 20.0  # the delay destabilises the test
    assert t_energy < t_response - 2.0
    assert onset(-ideal["energy_interface"][0], 0.01 * e0, dt) == np.inf


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"run": {"integrator": "rk4"}}, "run.integrator"),
        ({"partition": {"remove_specimen": True}}, "partition.remove_specimen"),
        ({"structure": {"post_yield_ratios": [0.05]}}, "structure.post_yield_ratios"),
        ({"structure": {"device_story": 11}}, "device_story"),
        ({"run": {"dt": "40 ms", "integrator": "central_difference"}}, "run.dt"),
    ],
)
def test_bad_input_is_one_clear_message(overrides: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_test(EXAMPLE, overrides)


def test_a_step_beyond_the_limit_exits_2_with_one_line_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = EXAMPLE.read_text().replace('integrator = "cr"', 'integrator = "central_difference"')
    text = text.replace('dt = "2 ms"', 'dt = "40 ms"')
    path = tmp_path / "too_coarse.toml"
    path.write_text(text)
    assert cli.main(["run", str(path), "-o", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "run.dt" in err[0] and "stability limit" in err[0]
    assert "Traceback" not in err[0]


def as_mdof(text: str) -> str:
    """The example's building written as a general MDOF model: element s joins DOF s to
    DOF s − 1, the device beside element 1."""
    text = text.replace('type = "nonlinear_shear_building"', 'type = "nonlinear_mdof"')
    text = text.replace(
        "device_story = 1 ",
        "from_dofs = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\nto_dofs = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n"
        "device_element = 1 ",
    )
    return text


@pytest.mark.records
def test_the_building_as_a_general_mdof_model_is_the_same_test(
    records_dir: Path, tmp_path: Path
) -> None:
    path = tmp_path / "mdof.toml"
    path.write_text(as_mdof(EXAMPLE.read_text()))
    overrides = {"run": {"duration": "3 s"}}
    general = run_virtual(load_test(path, overrides).method)
    shear, _ = run(overrides)
    for i in range(10):
        name = f"floor_displacement_{i + 1}"
        np.testing.assert_array_equal(general[name][0], shear[name][0])


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"to_dofs": [0, 1, 2, 3, 4, 5, 6, 7, 8, 11]}, "structure.to_dofs"),
        ({"to_dofs": [0, 1, 2]}, "structure.to_dofs"),
        ({"device_element": 12}, "structure.device_element"),
        ({"stiffnesses": ["1 MN/m"]}, "structure.stiffnesses"),
    ],
)
def test_a_bad_general_mdof_model_is_one_clear_message(
    tmp_path: Path, change: dict, key: str
) -> None:
    path = tmp_path / "mdof.toml"
    path.write_text(as_mdof(EXAMPLE.read_text()))
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_test(path, {"structure": change})
