"""The energy balance of the linear numerical substructure in rths, shake-table RTHS and
IFDL: each recorded energy against its definition evaluated here with numpy on the
recorded signals, the balance error's order in dt, the index of ``hybridlab indices``,
and the interface energy as the early sign of a destabilising coupling delay."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hybridlab import cli
from hybridlab.analysis import criteria
from hybridlab.analysis.energy import energy_criteria
from hybridlab.config import load_test
from hybridlab.devices.specimen import LinearSpring
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.integrators import RK4, Newmark
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import LinearStructure, modal_damping
from hybridlab.structures.builders import sdof

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MASS = 2000.0  # kg per floor
K1, K2 = 8.0e5, 6.0e5  # story stiffnesses (N/m); the specimen is half of story 1
SPRING = 0.5 * K1


def frame(classical: bool) -> LinearStructure:
    """The two-story numerical substructure (story 1 without the specimen): classically
    damped (2 % in both modes: the modal form) or with dampers at the floors (dense)."""
    m = np.diag([MASS, MASS])
    k = np.array([[K1 + K2 - SPRING, -K2], [-K2, K2]])
    c = modal_damping(m, k, [0.02, 0.02]) if classical else np.diag([3000.0, 100.0])
    return LinearStructure(mass=m, damping=c, stiffness=k, devices=np.array([1.0, 0.0]))


def ground(dt: float, duration: float = 4.0) -> np.ndarray:
    """A 2.5 Hz ground acceleration (m/s²) with a smooth start."""
    t = np.arange(round(duration / dt) + 1) * dt
    return 1.5 * np.sin(2 * np.pi * 2.5 * t) * (1.0 - np.exp(-t / 0.3)) ** 2


def rths(structure: LinearStructure, dt: float, integrator=RK4, delay: int = 0) -> Result:  # type: ignore[no-untyped-def]
    """RTHS of ``structure`` with the ideal actuator and the ``SPRING`` specimen."""
    lab = VirtualLab(IdealActuator(dt), LinearSpring(SPRING))
    test = RTHSTest([integrator(structure, dt)], ground(dt), lab, coupling_delay=delay)
    return run_virtual(test)


def floors(result: Result, kind: str, n: int) -> np.ndarray:
    return np.stack([result[f"floor_{kind}_{i + 1}"][0] for i in range(n)], axis=1)


def energy(result: Result, name: str) -> np.ndarray:
    return result[f"energy_{name}"][0]


def balance_error_pct(result: Result) -> float:
    """Peak |balance error| over the peak input energy (%), from the signals."""
    return (
        100.0
        * np.abs(energy(result, "balance_error")).max()
        / np.abs(energy(result, "input")).max()
    )


def input_energy(ag: np.ndarray, x: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """``−∫ ẍ_g 1ᵀM dx`` by the trapezoid of ``ẍ_g`` over each increment of ``x`` (J)."""
    steps = np.diff(x, axis=0) @ (mass @ np.ones(x.shape[1]))
    return -np.concatenate(([0.0], np.cumsum(0.5 * (ag[1:] + ag[:-1]) * steps)))


def assert_state_energies(result: Result, structure: LinearStructure, x, v, ag) -> None:  # type: ignore[no-untyped-def]
    """Kinetic, strain and input energy equal their definitions at every step."""
    m, k = structure.mass, structure.stiffness
    kinetic = 0.5 * np.einsum("ki,ij,kj->k", v, m, v)
    strain = 0.5 * np.einsum("ki,ij,kj->k", x, k, x)
    np.testing.assert_allclose(
        energy(result, "kinetic"), kinetic, rtol=0, atol=1e-12 * kinetic.max()
    )
    np.testing.assert_allclose(energy(result, "strain"), strain, rtol=0, atol=1e-12 * strain.max())
    e_in = input_energy(ag, x, m)
    np.testing.assert_allclose(
        energy(result, "input"), e_in, rtol=0, atol=1e-12 * np.abs(e_in).max()
    )


@pytest.mark.parametrize("classical", [True, False], ids=["modal", "dense"])
def test_rths_energies_are_their_definitions_and_the_balance_closes_to_second_order(
    classical: bool,
) -> None:
    structure = frame(classical)
    errors = []
    for dt in (2e-3, 1e-3):
        result = rths(structure, dt)
        x, v = floors(result, "displacement", 2), floors(result, "velocity", 2)
        assert_state_energies(result, structure, x, v, result["ground_acceleration"][0])
        # the interface: the spring force of the command of tick k − 1, read at t_k and
        # held over t_{k−1} → t_k, on the increment of the story-1 deformation
        d, u = result["target_displacement_1"][0], result["displacement_command_1"][0]
        work = np.concatenate(([0.0], np.cumsum(np.diff(d) * SPRING * u[:-1])))
        face = energy(result, "interface")
        np.testing.assert_allclose(face, work, rtol=0, atol=1e-12 * np.abs(work).max())
        rest = energy(result, "input") - energy(result, "kinetic") - energy(result, "damping")
        rest -= energy(result, "strain") + face
        np.testing.assert_allclose(energy(result, "balance_error"), rest, atol=1e-9 * x.max())
        errors.append(balance_error_pct(result))
    assert errors[0] < 0.5
    assert 3.5 < errors[0] / errors[1] < 4.5  # RK4's trapezoid balance: second order in dt


def test_newmark_closes_the_balance_to_round_off() -> None:
    """Average acceleration moves ``Δx = h (v_k + v_{k+1})/2``: the trapezoid energy
    identity holds exactly, so the balance error is round-off, not quadrature."""
    result = rths(frame(classical=False), 2e-3, integrator=Newmark)
    assert balance_error_pct(result) < 1e-8
    assert criteria.family(result) == "rths"
    assert "energy" in criteria.applicable(result)


def onset(series: np.ndarray, threshold: float, dt: float) -> float:
    """First time (s) ``series`` exceeds ``threshold``; inf if never."""
    over = np.flatnonzero(series > threshold)
    return over[0] * dt if over.size else np.inf


def test_a_destabilising_coupling_delay_shows_in_the_interface_energy_before_the_response() -> (
    None
):
    """SDOF at 1 Hz, 2 %, half its stiffness the specimen (critical delay 12.75 ms,
    docs/rths.md), loaded by a 2 s sine burst; 30 samples (30 ms) of coupling delay. The
    energy the loop feeds into the structure, ``−E_F``, passes 10 % of the delay-free
    input energy more than 1 s before the displacement passes 1.5 × its delay-free peak;
    the delay-free run's ``−E_F`` stays below 10 %."""
    m, f, dt = 1000.0, 1.0, 1e-3
    numerical = sdof(m, f * np.sqrt(0.5), 0.02 * np.sqrt(2.0))  # c = 2 ζ √(k m) of the whole
    spring = 0.5 * m * (2 * np.pi * f) ** 2
    t = np.arange(round(20.0 / dt) + 1) * dt
    ag = np.where(t < 2.0, np.sin(2 * np.pi * f * t), 0.0)

    def run(delay: int) -> Result:
        lab = VirtualLab(IdealActuator(dt), LinearSpring(spring))
        return run_virtual(RTHSTest([RK4(numerical, dt)], ag, lab, coupling_delay=delay))

    ideal, delayed = run(0), run(30)
    e0 = np.abs(energy(ideal, "input")).max()
    x0 = np.abs(ideal["floor_displacement_1"][0]).max()
    t_energy = onset(-energy(delayed, "interface"), 0.1 * e0, dt)
    t_response = onset(np.abs(delayed["floor_displacement_1"][0]), 1.5 * x0, dt)
    assert t_response < 20.0  # the delay destabilises the test
    assert t_energy < t_response - 1.0
    assert onset(-energy(ideal, "interface"), 0.1 * e0, dt) == np.inf
    assert balance_error_pct(delayed) < 0.5  # the integrator's balance, whatever the loop


def test_ifdl_energies_and_the_balance_error_index_of_hybridlab_indices(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The IFDL SDOF (248.53 t, 1 Hz, 2 %, RK4 at 1 ms) under the sine: the state energies
    and the input energy by their definitions; ``indices`` reports the balance error in %
    as defined here."""
    out = tmp_path / "ifdl.h5"
    args = ["run", str(EXAMPLES / "ifdl_sdof_sine.toml"), "--duration", "4 s", "-q", "-o"]
    assert cli.main([*args, str(out)]) == 0
    result = Result.load(out)
    mass = 248.53e3
    structure = sdof(mass, 1.0, 0.02)
    x = result["structure_displacement"][0][:, None]
    v = result["structure_velocity"][0][:, None]
    assert_state_energies(result, structure, x, v, result["ground_acceleration"][0])
    capsys.readouterr()
    assert cli.main(["indices", str(out), "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    entry = table["balance_error_pct"]
    assert entry["unit"] == "%"
    value = float(entry["value"][0] if isinstance(entry["value"], list) else entry["value"])
    assert value == pytest.approx(balance_error_pct(result), rel=1e-12)
    assert 0.0 < value < 0.5
    assert "E_s" in table  # the method's own indices are still there


SHAKE_TABLE = """
[run]
method = "shake_table_rths"
dt = "{dt}"
integrator = "rk4"

[structure]
type = "base_isolation"

[friction]
force = "0.3 kN"
alpha = 200

[excitation]
type = "sine"
amplitude = "1 m/s^2"
frequency = "0.8 Hz"
duration = "4 s"

[control_law]
type = "passive"
current = "1 A"

[specimen]
type = "bingham"

[lab]
type = "numerical"
"""


def test_shake_table_rths_energies_and_balance_with_the_damper_and_the_slider(
    tmp_path: Path,
) -> None:
    """001 §2.2's isolated mass (14.863 t, 42.3 kN/m, 3.58 %) stroking the MR damper and
    the slider: state energies by definition, the balance below 0.5 % and falling as
    dt²."""
    errors = []
    for dt in ("2 ms", "1 ms"):
        path = tmp_path / "table.toml"
        path.write_text(SHAKE_TABLE.format(dt=dt))
        result = run_virtual(load_test(path).method)
        structure = sdof(14.863e3, np.sqrt(42.3e3 / 14.863e3) / (2 * np.pi), 0.0358)
        x = result["isolation_displacement"][0][:, None]
        v = result["isolation_velocity"][0][:, None]
        assert_state_energies(result, structure, x, v, result["ground_acceleration"][0])
        index = energy_criteria(result)
        assert index["balance_error_pct"][0] == pytest.approx(balance_error_pct(result))
        assert index["interface_pct"][0] > 10.0  # the damper and slider take energy out
        errors.append(index["balance_error_pct"][0])
    assert errors[0] < 0.5
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_run_energy_false_leaves_the_energies_out_and_every_other_signal_as_it_was() -> None:
    overrides = {"run": {"duration": "1 s"}}
    path = EXAMPLES / "ifdl_sdof_sine.toml"
    on = run_virtual(load_test(path, overrides).method)
    off = run_virtual(load_test(path, {"run": {"duration": "1 s", "energy": False}}).method)
    energies = {name for name in on.signals if name.startswith("energy_")}
    assert len(energies) == 6
    assert set(off.signals) == set(on.signals) - energies
    for name in off.signals:
        np.testing.assert_array_equal(off[name], on[name])
    assert "energy" not in criteria.applicable(off)
