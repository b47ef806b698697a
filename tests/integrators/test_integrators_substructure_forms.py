"""The compiled numerical substructure's forms: modal for classical damping, dense otherwise.

Both forms are stepped by the compiled kernels and compared with scipy's discretisation of
the continuous state space (``scipy.signal.cont2discrete``, ``scipy.linalg.expm``), with
the integrators' maps stepped here in numpy (:func:`recurrence`), and with each other.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.integrators import (
    RK4,
    ChenRicles,
    ExactDiscretization,
    Newmark,
    StructureIntegrator,
)
from hybridlab.integrators.substructure import (
    AHEAD,
    AHEAD_PRODUCT,
    NumericalSubstructure,
    ahead_advance,
    ahead_block,
    ahead_displacements,
    ahead_reset,
    ahead_state_size,
    device_response,
    dof_accelerations,
    dof_displacements,
    dof_velocities,
    modal_map,
    substructure_advance,
    substructure_reset,
)
from hybridlab.structures import LinearStructure
from hybridlab.structures.builders import shear_building

FLOORS = 12
MASS = 1000.0  # kg per floor
STORY_K = 2.0e6  # N/m
ALPHA, BETA = 0.08, 1.5e-3  # Rayleigh: C = α M + β K (1/s, s)
DT = 2e-3  # s
STEPS = 400


def building(extra_damper: float = 0.0) -> LinearStructure:
    """Rayleigh-damped shear building, devices in stories 1 and 3; ``extra_damper``
    (N·s/m) in story 1 makes its damping non-classical."""
    bare = shear_building(MASS, np.full(FLOORS, STORY_K), device_floors=[1, 3])
    c = ALPHA * bare.mass + BETA * bare.stiffness
    c[0, 0] += extra_damper
    return shear_building(MASS, np.full(FLOORS, STORY_K), damping=c, device_floors=[1, 3])


def excitation() -> tuple[np.ndarray, np.ndarray]:
    """Ground acceleration (m/s², STEPS + 1 samples) and device forces (N, STEPS × 2)."""
    rng = np.random.default_rng(11)
    return rng.normal(0.0, 1.0, STEPS + 1), rng.normal(0.0, 2e3, (STEPS, 2))


def stepped(
    sub: NumericalSubstructure, ag: np.ndarray, forces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every DOF's displacement and velocity and each device's (d, ḋ, d̈), per sample."""
    p, s = sub.parameters[0], np.zeros(sub.state_size)
    n, n_dev = sub.n, sub.n_devices
    x, v = np.empty((STEPS + 1, n)), np.empty((STEPS + 1, n))
    dev = np.empty((STEPS + 1, n_dev, 3))
    substructure_reset(p, s, ag[0])
    for k in range(STEPS + 1):
        if k > 0:
            substructure_advance(p, s, ag[k - 1], ag[k], forces[k - 1])
        dof_displacements(p, s, x[k])
        dof_velocities(p, s, v[k])
        dev[k] = [device_response(p, s, j) for j in range(n_dev)]
    return x, v, dev


def recurrence(
    integrator: StructureIntegrator, ag: np.ndarray, forces: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Displacements, velocities and accelerations (STEPS + 1, n) from rest, written from the
    equations: ``z⁺ = Φ z + g₀ ẍ_g,k + g₁ ẍ_g,k+1 + Ψ f_k`` with the integrator's maps, and
    ``ẍ = M⁻¹(−K x − C ẋ − Γ f_k) − ι ẍ_g,k+1`` at the end of step ``k``."""
    structure = integrator.structure
    phi, g0, g1, psi = integrator.maps
    n = structure.n_dof
    if forces is None:
        forces = np.zeros((STEPS, structure.n_devices))
    z = np.zeros(2 * n)
    x, v, a = np.zeros((STEPS + 1, n)), np.zeros((STEPS + 1, n)), np.zeros((STEPS + 1, n))
    for k in range(STEPS):
        z = phi @ z + g0 * ag[k] + g1 * ag[k + 1] + psi @ forces[k]
        x[k + 1], v[k + 1] = z[:n], z[n:]
        load = -structure.stiffness @ z[:n] - structure.damping @ z[n:]
        load -= structure.devices @ forces[k]
        a[k + 1] = np.linalg.solve(structure.mass, load) - structure.influence * ag[k + 1]
    return x, v, a


def relative(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want)) / np.max(np.abs(want)))


def test_the_modal_form_is_chosen_for_classical_damping_only() -> None:
    classical = ExactDiscretization(building(), DT)
    assert NumericalSubstructure([classical], 1).form == "modal"
    assert NumericalSubstructure([classical], 1, "dense").form == "dense"
    coupled = ExactDiscretization(building(extra_damper=5e3), DT)
    assert modal_map(coupled) is None
    assert NumericalSubstructure([coupled], 1).form == "dense"
    with pytest.raises(ConfigError, match="classical damping"):
        NumericalSubstructure([coupled], 1, "modal")
    with pytest.raises(ConfigError, match="'auto', 'modal' or 'dense'"):
        NumericalSubstructure([classical], 1, "banded")


def test_each_modes_block_is_the_exponential_of_its_sdof_state_matrix() -> None:
    """``F_i = expm([[0, 1], [−ω_i², −2ζ_iω_i]] h)`` with Rayleigh's ``2ζω = α + βω²``."""
    structure = building()
    maps = modal_map(ExactDiscretization(structure, DT))
    assert maps is not None
    omega2 = scipy.linalg.eigh(structure.stiffness, structure.mass, eigvals_only=True)
    for i, w2 in enumerate(omega2):
        a = np.array([[0.0, 1.0], [-w2, -(ALPHA + BETA * w2)]])
        want = scipy.linalg.expm(a * DT)
        got = maps["blocks"][:, i].reshape(2, 2)
        assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))
    wrong = np.array([[0.0, 1.0], [-1.01 * omega2[0], -(ALPHA + BETA * omega2[0])]])
    assert (
        np.max(np.abs(maps["blocks"][:, 0].reshape(2, 2) - scipy.linalg.expm(wrong * DT))) > 1e-7
    )


@pytest.mark.parametrize("form", ["dense", "modal"])
def test_both_forms_step_the_held_input_system_as_cont2discrete_does(form: str) -> None:
    """Zero-order hold of ground motion and device forces: scipy's ``zoh`` of the state
    space ``ż = A z + B [ẍ_g, f]``, and the device accelerations from the equation of
    motion ``ẍ = M⁻¹(−K x − C ẋ − Γ f) − ι ẍ_g(t_{k+1})``."""
    structure = building()
    ag, forces = excitation()
    sub = NumericalSubstructure([ExactDiscretization(structure, DT, "zoh")], 1, form)
    assert sub.form == form
    x, v, dev = stepped(sub, ag, forces)

    n = FLOORS
    m_inv = np.linalg.inv(structure.mass)
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-m_inv @ structure.stiffness, -m_inv @ structure.damping]]
    )
    b = np.zeros((2 * n, 3))
    b[n:, 0] = -structure.influence
    b[n:, 1:] = -m_inv @ structure.devices
    ad, bd, *_ = scipy.signal.cont2discrete((a, b, np.eye(2 * n), np.zeros((2 * n, 3))), DT, "zoh")
    z = np.zeros((STEPS + 1, 2 * n))
    for k in range(STEPS):
        z[k + 1] = ad @ z[k] + bd @ np.r_[ag[k], forces[k]]
    assert relative(x, z[:, :n]) < 1e-11
    assert relative(v, z[:, n:]) < 1e-11
    gamma = structure.devices
    acc = (
        m_inv
        @ (-structure.stiffness @ z[1:, :n].T - structure.damping @ z[1:, n:].T - gamma @ forces.T)
    ).T
    acc -= np.outer(ag[1:], structure.influence)
    assert relative(dev[1:, :, 0], z[1:, :n] @ gamma) < 1e-11
    assert relative(dev[1:, :, 1], z[1:, n:] @ gamma) < 1e-11
    assert relative(dev[1:, :, 2], acc @ gamma) < 1e-10


@pytest.mark.parametrize("form", ["dense", "modal"])
def test_both_forms_step_the_ramped_ground_motion_as_cont2discrete_foh_does(form: str) -> None:
    """First-order hold of the ground motion, no device force: scipy's ``foh`` (its output
    with ``C = I``, ``D = 0`` is the state at the samples; its own state is shifted by
    the input, so it starts where that output is zero)."""
    structure = building()
    ag, _ = excitation()
    zero = np.zeros((STEPS, 2))
    sub = NumericalSubstructure([ExactDiscretization(structure, DT, "foh")], 1, form)
    x, v, _ = stepped(sub, ag, zero)
    n = FLOORS
    state = structure.state_matrices()
    system = (state[0], state[1][:, None], np.eye(2 * n), np.zeros((2 * n, 1)))
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete(system, DT, "foh")
    start = -np.linalg.solve(cd, dd[:, 0] * ag[0])  # scipy's state at rest: y(0) = 0
    _, y, _ = scipy.signal.dlsim((ad, bd, cd, dd, DT), ag[:, None], x0=start)
    assert relative(x, y[:, :n]) < 1e-11
    assert relative(v, y[:, n:]) < 1e-11
    held = NumericalSubstructure([ExactDiscretization(structure, DT, "zoh")], 1, form)
    assert relative(stepped(held, ag, zero)[0], y[:, :n]) > 1e-3  # the hold is seen


@pytest.mark.parametrize(
    "make", [lambda s: Newmark(s, DT), lambda s: ChenRicles(s, DT), lambda s: RK4(s, DT)]
)
def test_the_modal_form_of_every_scheme_agrees_with_its_dense_map(make) -> None:
    """Newmark, Chen–Ricles and RK4 decouple in the modes too; the integrator's map stepped
    in numpy (:func:`recurrence`) is the reference."""
    structure = building()
    ag, forces = excitation()
    integrator = make(structure)
    x_ref, v_ref, a_ref = recurrence(integrator, ag, forces)
    for form in ("modal", "dense"):
        sub = NumericalSubstructure([integrator], 1, form, accelerations=True)
        assert sub.form == form
        x, v, dev = stepped(sub, ag, forces)
        assert relative(x, x_ref) < 1e-11
        assert relative(v, v_ref) < 1e-11
        assert relative(dev[1:, :, 2], a_ref[1:] @ structure.devices) < 1e-10
        p, s = sub.parameters[0], np.zeros(sub.state_size)  # every floor's acceleration
        substructure_reset(p, s, ag[0])
        for k in range(STEPS):
            substructure_advance(p, s, ag[k], ag[k + 1], forces[k])
        acc = np.empty(FLOORS - 2)  # the first floors only
        dof_accelerations(p, s, acc)
        assert relative(acc, a_ref[-1, : FLOORS - 2]) < 1e-10


def test_a_batch_of_different_members_keeps_each_members_structure() -> None:
    ag, forces = excitation()
    stiff = LinearStructure(
        mass=building().mass,
        damping=ALPHA * building().mass + BETA * 1.5 * building().stiffness,
        stiffness=1.5 * building().stiffness,
        devices=building().devices,
    )
    members = [ExactDiscretization(building(), DT), ExactDiscretization(stiff, DT)]
    sub = NumericalSubstructure(members, 2)
    assert sub.form == "modal"
    p, s = sub.parameters, np.zeros((2, sub.state_size))
    for b in range(2):
        substructure_reset(p[b], s[b], ag[0])
        for k in range(STEPS):
            substructure_advance(p[b], s[b], ag[k], ag[k + 1], forces[k])
        want = recurrence(members[b], ag, forces)[0][-1]
        got = np.empty(FLOORS)
        dof_displacements(p[b], s[b], got)
        assert relative(got, want) < 1e-11
    assert math.isclose(sub.dt, DT)


@pytest.mark.parametrize("form", ["dense", "modal"])
def test_a_structure_stepped_ahead_reads_as_stepped_tick_by_tick(form: str) -> None:
    """Blocks of AHEAD ticks, the record's end inside the last one (STEPS is no multiple
    of AHEAD), and the values held when the ticks stop moving on (a trip)."""
    assert ahead_block(FLOORS) == AHEAD and STEPS % AHEAD != 0
    assert ahead_block(100) == AHEAD_PRODUCT // 100**2 < AHEAD  # a smaller block for 100 DOFs
    structure = building()
    ag, _ = excitation()
    integrator = ExactDiscretization(structure, DT)
    x_ref = recurrence(integrator, ag)[0]
    sub = NumericalSubstructure([integrator], 1, form)
    p, s = sub.parameters[0], np.zeros(ahead_state_size(sub))
    zero = np.zeros(2)
    got = np.empty((STEPS + 1, FLOORS))
    ahead_reset(p, s, ag[0])
    ahead_displacements(p, s, got[0])
    for k in range(1, STEPS + 1):
        ahead_advance(p, s, ag, k, zero)
        ahead_displacements(p, s, got[k])
    assert relative(got, x_ref) < 1e-11
    held = 100
    ahead_reset(p, s, ag[0])
    for k in range(1, held + 1):
        ahead_advance(p, s, ag, k, zero)
    for _ in range(3):  # ticks after the trip do not move on
        ahead_displacements(p, s, got[0])
        assert relative(got[0], x_ref[held]) < 1e-11
