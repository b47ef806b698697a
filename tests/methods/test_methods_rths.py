"""Actuator RTHS on the compiled core: timing, device slots, convergence, batched parts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from hybridlab.contracts import Channel
from hybridlab.devices.specimen import LinearSpring
from hybridlab.engine.executor import run_virtual
from hybridlab.integrators import RK4, simulate
from hybridlab.methods.rths import RTHSTest, split_structure
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.scripted import ScriptedSide
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import LinearStructure, modal_damping

MASS = 2000.0  # kg per floor
K1, K2 = 8.0e5, 6.0e5  # story stiffnesses (N/m)


def frame(k1_numerical: float, devices: np.ndarray) -> LinearStructure:
    """Two-story shear frame; story 1 carries ``k1_numerical`` in the numerical model."""
    m = np.diag([MASS, MASS])
    k_full = np.array([[K1 + K2, -K2], [-K2, K2]])
    c = modal_damping(m, k_full, [0.02, 0.02])
    k = k_full - (K1 - k1_numerical) * np.outer([1.0, 0.0], [1.0, 0.0])
    return LinearStructure(mass=m, damping=c, stiffness=k, devices=devices)


def ground(dt: float, duration: float = 4.0) -> np.ndarray:
    """A 2.5 Hz ground acceleration (m/s²) with a smooth start, sampled at ``dt``."""
    t = np.arange(round(duration / dt) + 1) * dt
    return 1.5 * np.sin(2 * np.pi * 2.5 * t) * (1.0 - np.exp(-t / 0.3)) ** 2


def test_scripted_forces_enter_one_tick_later_each_in_its_own_slot() -> None:
    dt = 1e-3
    ag = ground(dt, 1.0)
    n = ag.size
    rng = np.random.default_rng(3)
    script = rng.normal(0.0, 2e3, size=(n, 2))  # two devices, different forces
    devices = np.array([[1.0, 0.0], [-1.0, 1.0]])  # story 1 and story 2 deformations
    structure = frame(K1, devices)
    forces = (Channel("force_1", "N"), Channel("force_2", "N"))
    commands = (Channel("command_1", "m"), Channel("command_2", "m"))
    side = VirtualLab(ScriptedSide(forces, script, commands))
    test = RTHSTest([RK4(structure, dt)], ag, side, force_channels=("force_1", "force_2"))
    result = run_virtual(test)
    # independent: the integrator's own map with the force of row k held over step k → k+1
    x, _, _ = simulate(RK4(structure, dt), ag, f_dev=script[:-1])
    got = np.stack([result["floor_displacement_1"][0], result["floor_displacement_2"][0]], 1)
    peak = np.max(np.abs(x[0]))
    assert np.max(np.abs(got - x[0])) < 1e-12 * peak
    late, _, _ = simulate(RK4(structure, dt), ag, f_dev=np.vstack([np.zeros((1, 2)), script[:-2]]))
    assert np.max(np.abs(got - late[0])) > 1e-3 * peak  # one more sample of lag is seen
    swapped, _, _ = simulate(RK4(structure, dt), ag, f_dev=script[:-1, ::-1])
    assert np.max(np.abs(got - swapped[0])) > 1e-3 * peak  # and so is a wrong slot


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_a_coupling_delay_of_n_holds_the_force_read_n_samples_before_the_step_end(
    delay: int,
) -> None:
    """The step ``t_{k−1} → t_k`` holds the force read at ``t_{k−n}``: the exchange of tick
    ``k − n − 1`` (zero before the first)."""
    dt = 1e-3
    ag = ground(dt, 1.0)
    script = np.random.default_rng(5).normal(0.0, 2e3, size=(ag.size, 2))
    devices = np.array([[1.0, 0.0], [-1.0, 1.0]])
    structure = frame(K1, devices)
    forces = (Channel("force_1", "N"), Channel("force_2", "N"))
    side = VirtualLab(ScriptedSide(forces, script, (Channel("c1", "m"), Channel("c2", "m"))))
    test = RTHSTest([RK4(structure, dt)], ag, side, ("force_1", "force_2"), coupling_delay=delay)
    result = run_virtual(test)
    held = np.vstack([np.zeros((delay, 2)), script[: ag.size - 1 - delay]])
    x, _, _ = simulate(RK4(structure, dt), ag, f_dev=held)
    got = np.stack([result["floor_displacement_1"][0], result["floor_displacement_2"][0]], 1)
    peak = np.max(np.abs(x[0]))
    assert np.max(np.abs(got - x[0])) < 1e-12 * peak
    early = np.vstack([np.zeros((delay - 1, 2)), script[: ag.size - delay]])
    x_early, _, _ = simulate(RK4(structure, dt), ag, f_dev=early)
    assert np.max(np.abs(got - x_early[0])) > 1e-3 * peak  # one sample less is seen


def test_the_split_substructure_carries_the_ground_inertia_of_the_whole_mass() -> None:
    """``M_n ẍ + C_n ẋ + K_n x = −M ι ẍ_g − Γ f``: the removed mass still feels the ground
    (the measured force is relative), so ``M_n ι_n = M ι``."""
    whole = frame(K1, np.array([1.0, 0.0]))
    split = split_structure(whole, 300.0, 50.0, K1)
    assert np.allclose(split.mass @ split.influence, whole.mass @ whole.influence)
    assert split.influence[0] == pytest.approx(MASS / (MASS - 300.0), rel=1e-12)
    assert split.stiffness[0, 0] == pytest.approx(K2, rel=1e-12)
    assert split.damping[0, 0] == pytest.approx(whole.damping[0, 0] - 50.0, rel=1e-12)


def numerical_reference(dt: float, ag: np.ndarray) -> np.ndarray:
    """Story-1 displacement of the fully numerical frame, by scipy's exact LTI solution."""
    s = frame(K1, np.zeros((2, 0)))
    a, b_ground, _ = s.state_matrices()
    system = scipy.signal.StateSpace(a, b_ground[:, None], np.eye(4)[:1], np.zeros((1, 1)))
    t = np.arange(ag.size) * dt
    _, y, _ = scipy.signal.lsim(system, ag, t, interp=True)
    return y


def rths_story_1(dt: float, ag: np.ndarray, batch_k: np.ndarray | None = None) -> np.ndarray:
    structure = frame(0.0, np.array([1.0, 0.0]))
    stiffness = K1 if batch_k is None else batch_k
    lab = VirtualLab(IdealActuator(dt), LinearSpring(stiffness))
    batch = 1 if batch_k is None else batch_k.size
    test = RTHSTest([RK4(structure, dt)], ag, lab, batch=batch)
    return run_virtual(test)["floor_displacement_1"]


def test_rths_converges_to_the_numerical_frame_at_first_order() -> None:
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        ag = ground(dt)
        exact = numerical_reference(dt, ag)
        got = rths_story_1(dt, ag)[0]
        errors.append(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 0.05
    assert np.all((orders > 0.85) & (orders < 1.15)), (errors, orders)


def test_batched_specimen_and_structure_equal_separate_runs() -> None:
    dt = 2e-3
    ag = ground(dt, 2.0)
    stiffness = np.array([0.5, 1.0, 1.5]) * K1
    batched = rths_story_1(dt, ag, stiffness)
    for b, k in enumerate(stiffness):
        alone = rths_story_1(dt, ag, np.array([k]))[0]
        assert np.max(np.abs(batched[b] - alone)) <= 1e-12 * np.max(np.abs(alone))
    # per-member structures: a heavier frame in member 1
    heavy = LinearStructure(
        mass=2 * frame(0.0, np.array([1.0, 0.0])).mass,
        damping=frame(0.0, np.array([1.0, 0.0])).damping,
        stiffness=frame(0.0, np.array([1.0, 0.0])).stiffness,
        devices=np.array([1.0, 0.0]),
    )
    light = frame(0.0, np.array([1.0, 0.0]))
    lab = VirtualLab(IdealActuator(dt), LinearSpring(K1))
    both = run_virtual(RTHSTest([RK4(light, dt), RK4(heavy, dt)], ag, lab, batch=2))
    for b, s in enumerate((light, heavy)):
        alone = run_virtual(RTHSTest([RK4(s, dt)], ag, lab))["floor_displacement_1"][0]
        got = both["floor_displacement_1"][b]
        assert np.max(np.abs(got - alone)) <= 1e-12 * np.max(np.abs(alone))
    assert np.max(np.abs(both["floor_displacement_1"][0] - both["floor_displacement_1"][1])) > 0


def test_rths_figures_compare_the_target_with_the_reading_at_the_same_instant(
    tmp_path: Path,
) -> None:
    from hybridlab.plants.delayed_actuator import DelayedActuator
    from hybridlab.report.figures import write_figures
    from hybridlab.report.rths import _aligned

    dt = 1e-3
    ag = ground(dt, 1.0)
    structure = frame(0.0, np.array([1.0, 0.0]))
    lab = VirtualLab(DelayedActuator(dt, np.array([0, 3])), LinearSpring(K1))
    result = run_virtual(RTHSTest([RK4(structure, dt)], ag, lab, batch=2))
    # the ideal actuator reaches the command of t_k at t_{k+1}: one sample late, then n more
    target, measured = _aligned(result, 0)
    assert np.array_equal(target[:-1], measured[1:])
    assert not np.array_equal(target, measured)
    target, measured = _aligned(result, 1)
    assert np.array_equal(target[:-4], measured[4:])
    written = write_figures(result, tmp_path, 1)
    names = {p.name for p in written}
    assert {"synchronisation.png", "tracking_error.png"} <= names


@pytest.mark.parametrize(("name", "order"), [("cr", 2.0), ("central-difference", 1.0)])
def test_explicit_integrators_in_the_loop(name: str, order: float) -> None:
    """The CR algorithm steps ``t_{k−1} → t_k`` with the force at ``t_{k−1}`` only — just
    what the loop measured — so the one-sample lag costs nothing and the RTHS converges
    at the scheme's own second order; central difference needs the force at ``t_k`` for
    its velocity and, holding the earlier one, converges at first order."""
    from hybridlab.integrators import make_integrator

    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        ag = ground(dt)
        exact = numerical_reference(dt, ag)
        structure = frame(0.0, np.array([1.0, 0.0]))
        lab = VirtualLab(IdealActuator(dt), LinearSpring(K1))
        test = RTHSTest([make_integrator(name, structure, dt)], ag, lab)
        got = run_virtual(test)["floor_displacement_1"][0]
        errors.append(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - order) < 0.15), (errors, orders)


@pytest.mark.records
@pytest.mark.parametrize(
    ("name", "cls"), [("cr", "ChenRicles"), ("central_difference", "CentralDifference")]
)
def test_run_integrator_names_the_explicit_schemes(name: str, cls: str) -> None:
    """``run.integrator = "cr"`` / ``"central_difference"`` in a test file builds that scheme."""
    from hybridlab.config import load_test

    path = Path(__file__).parents[2] / "examples" / "rths_benchmark_case1.toml"
    test = load_test(path, {"run": {"integrator": name, "duration": "0.5 s"}})
    assert {type(i).__name__ for i in test.method.integrators} == {cls}
