"""The energy records of the multi-axial RTHS and of RTHS on an OpenSees model.

The multi-axial test's energies are checked against a second Newmark integration of its
numerical substructure written here with numpy (the incremental effective-stiffness
form, Chopra, *Dynamics of Structures*, Table 5.4.2), driven by the recorded ground
acceleration and interface forces; the OpenSees test's interface energy against the sum
of the recorded force and displacement, and against the native substructure's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_rths_opensees import EXAMPLE as OPENSEES_EXAMPLE  # the test folder, rootdir
from test_rths_opensees import native_twin

from hybridlab.analysis import criteria
from hybridlab.analysis.energy import energy_criteria
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.methods.multi_axial_rths import MultiAxialRTHS, NewmarkSubstructure
from hybridlab.structures.marths import benchmark_folder

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CHECK = EXAMPLES / "marths_partition_check.toml"  # the ideal actuators, one step late
NINE = {"run": {"duration": "9 s"}}  # El Centro starts after 5 s of zeros
FINE = {"run": {"duration": "9 s", "dt": "0.48828125 ms"}}
OPENSEES_IMPOSED = EXAMPLES / "rths_opensees_frame_imposed.toml"
ONE_SECOND = {"excitation": {"duration": "1 s"}}
SPRING = 1.19e6  # N/m, the examples' linear specimen


def newmark(sub: NewmarkSubstructure, dt: float, ag: np.ndarray, force: np.ndarray):  # type: ignore[no-untyped-def]
    """``U, U̇`` (N × n) of ``M Ü + C U̇ + K U = −M_g ι ẍ_g,k − Γ F_k`` by Newmark's
    average acceleration from rest, the load of step ``k`` at its end (``k ≥ 1``)."""
    m, c, k = sub.mass, sub.damping, sub.stiffness
    n, steps = m.shape[0], ag.size
    beta, gamma = 0.25, 0.5
    a1 = m / (beta * dt**2) + gamma / (beta * dt) * c
    a2 = m / (beta * dt) + (gamma / beta - 1.0) * c
    a3 = (1.0 / (2 * beta) - 1.0) * m + dt * (gamma / (2 * beta) - 1.0) * c
    k_hat = k + a1
    u, v, a = np.zeros((steps, n)), np.zeros((steps, n)), np.zeros((steps, n))
    for i in range(1, steps):
        p = -sub.ground_load * ag[i]
        p[list(sub.force_dofs)] -= force[i]
        u[i] = np.linalg.solve(k_hat, p + a1 @ u[i - 1] + a2 @ v[i - 1] + a3 @ a[i - 1])
        v[i] = (gamma / (beta * dt)) * (u[i] - u[i - 1]) + (1 - gamma / beta) * v[i - 1]
        v[i] += dt * (1 - gamma / (2 * beta)) * a[i - 1]
        a[i] = (u[i] - u[i - 1]) / (beta * dt**2) - v[i - 1] / (beta * dt)
        a[i] -= (1 / (2 * beta) - 1) * a[i - 1]
    return u, v


def trapezoid(increments: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``Σ Δx (y_{k−1} + y_k)/2`` from 0, per row of ``(N, m)`` arrays summed over ``m``."""
    steps = np.sum(np.diff(increments, axis=0) * 0.5 * (values[1:] + values[:-1]), axis=1)
    return np.concatenate(([0.0], np.cumsum(steps)))


def _marths(overrides: dict) -> tuple[MultiAxialRTHS, Result]:
    if not (benchmark_folder() / "K_matrix.csv").is_file():
        pytest.skip(f"the maRTHS benchmark folder {benchmark_folder()} is absent")
    test = load_test(CHECK, overrides).method
    return test.members[0], run_virtual(test)


def _close(recorded: np.ndarray, expected: np.ndarray, scale: float) -> None:
    assert np.abs(recorded - expected).max() <= 1e-9 * scale


def test_multi_axial_energies_equal_their_definitions(records_dir: Path) -> None:
    member, r = _marths(NINE)
    sub = member.numerical
    ag = r["ground_acceleration"][0]
    n_f = len(sub.force_dofs)
    force = np.stack([r[f"interface_force_{j + 1}"][0] for j in range(n_f)], axis=1)
    u, v = newmark(sub, member.dt, ag, force)
    trial = np.stack([r[f"trial_displacement_{j + 1}"][0] for j in range(n_f)], axis=1)
    _close(trial, u[:, list(sub.force_dofs)], np.abs(trial).max())  # the same motion
    e_in = r["energy_input"][0]
    peak = np.abs(e_in).max()
    assert peak > 100.0  # El Centro at 40 % puts in about a kilojoule
    kinetic = 0.5 * np.einsum("ki,ij,kj->k", v, sub.mass, v)
    strain = 0.5 * np.einsum("ki,ij,kj->k", u, sub.stiffness, u)
    ground = -(u @ sub.ground_load)[:, None]
    _close(r["energy_kinetic"][0], kinetic, peak)
    _close(r["energy_strain"][0], strain, peak)
    _close(e_in, trapezoid(ground, ag[:, None]), peak)
    _close(r["energy_damping"][0], trapezoid(u, v @ sub.damping.T), peak)
    # the interface energy from the recorded signals alone (ideal: force DOFs = trial DOFs)
    face = trapezoid(trial, force)
    _close(r["energy_interface"][0], face, peak)
    assert np.abs(face).max() > 0.01 * peak  # the bay's share goes through the interface
    balance = e_in - kinetic - r["energy_damping"][0] - strain - face
    _close(r["energy_balance_error"][0], balance, peak)


def test_multi_axial_balance_closes_at_every_step_size(records_dir: Path) -> None:
    """Newmark's average acceleration with trapezoid sums is energy-exact for a linear
    structure: the error is round-off at dt and dt/2, far below the 0.5 % asked."""
    for overrides in (NINE, FINE):
        _, r = _marths(overrides)
        e_in = np.abs(r["energy_input"][0]).max()
        assert np.abs(r["energy_balance_error"][0]).max() < 1e-9 * e_in


def test_energy_is_a_default_criteria_set_of_multi_axial_rths(records_dir: Path) -> None:
    _, r = _marths(NINE)
    assert "energy" in criteria.applicable(r)
    values = energy_criteria(r)
    e_in, face = r["energy_input"][0], r["energy_interface"][0]
    peak = np.abs(e_in).max()
    assert values["balance_error_pct"][0] < 1e-7
    assert values["interface_pct"][0] == pytest.approx(100 * face[-1] / peak, rel=1e-12)
    assert values["input_peak"][0] == pytest.approx(peak * 1e-3, rel=1e-12)


def test_energy_false_leaves_the_multi_axial_channels_out(records_dir: Path) -> None:
    _, r = _marths({"run": {"duration": "0.1 s", "energy": False}})
    assert not [name for name in r.signals if name.startswith("energy_")]
    assert "interface_force_1" in r.signals


def test_opensees_interface_energy_is_the_work_of_the_held_force(tmp_path: Path) -> None:
    a = run_virtual(load_test(OPENSEES_EXAMPLE, ONE_SECOND).method)
    assert "energy_balance_error" not in a.signals  # the model's energies are OpenSees'
    e = a["energy_interface"][0]
    d, f = a["target_displacement_1"][0], a["specimen_force"][0]
    peak = np.abs(e).max()
    assert peak > 0.1  # joules go through the spring
    # the step to t_k holds the force of the exchange before tick k, recorded at k − 1
    expected = np.concatenate(([0.0], np.cumsum(np.diff(d) * f[:-1])))
    assert np.abs(e - expected).max() <= 1e-12 * peak
    # the held force lags the spring's: the loop feeds energy in, E_F < ½ k d²
    fed = e - 0.5 * SPRING * d**2
    assert fed.max() <= 1e-12 * peak and fed[-1] < -0.05 * peak
    native = run_virtual(load_test(native_twin(tmp_path), ONE_SECOND).method)
    reference = native["energy_interface"][0]
    assert np.abs(e - reference).max() <= 1e-9 * np.abs(reference).max()


def test_opensees_interface_energy_of_an_imposed_dof_is_the_spring_s() -> None:
    """Measured at the imposed displacements, the forces are trapezoided: on a linear
    spring that is its stored energy ``½ k d²`` exactly, nothing fed in."""
    r = run_virtual(load_test(OPENSEES_IMPOSED, ONE_SECOND).method)
    e, d, f = r["energy_interface"][0], r["floor_displacement_1"][0], r["specimen_force"][0]
    peak = np.abs(e).max()
    assert peak > 1e-3
    held = np.concatenate(([0.0], f[:-1]))  # the force tick k holds, recorded at k − 1
    expected = np.concatenate(([0.0], np.cumsum(np.diff(d) * 0.5 * (held[1:] + held[:-1]))))
    assert np.abs(e - expected).max() <= 1e-12 * peak
    assert np.abs(e - 0.5 * SPRING * d**2).max() <= 1e-9 * peak
