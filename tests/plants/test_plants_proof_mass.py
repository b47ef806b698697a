"""The proof-mass actuator of 002 §2.4 and its coupling to a structure (Eq. 3)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from hybridlab.errors import ConfigError
from hybridlab.plants.proof_mass import ProofMassActuator, actuator_input
from hybridlab.structures.fe import Section, ladder
from hybridlab.structures.fe.tables import linear_structure
from hybridlab.structures.frequency_response import receptance
from hybridlab.structures.linear import LinearStructure

TRUSS = linear_structure(
    ladder(8, 0.5, 0.5, Section.tube(0.025, 0.023, 70e9, 0.33, 2700.0), 0.255502),
    "translations",
    0.01,
)
NODE = TRUSS.dof_index("w8")


def _frequencies(mass: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    values = scipy.linalg.eigvalsh(stiffness, mass)
    return np.sqrt(np.clip(values, 0.0, None)) / (2 * np.pi)


def _with_dead_mass(extra: float) -> np.ndarray:
    m = np.array(TRUSS.mass)
    m[NODE, NODE] += extra
    return _frequencies(m, TRUSS.stiffness)


def test_eq_3_consistent_form() -> None:
    act = ProofMassActuator(0.225, 0.5, 2.0e3, 3.0)
    model = act.coupled(TRUSS, "w8")
    n = TRUSS.n_dof
    b = actuator_input(model)
    assert b[NODE] == 1.0 and b[n] == -1.0 and np.count_nonzero(b) == 2
    k, c, m = model.stiffness, model.damping, model.mass
    assert k[NODE, n] == k[n, NODE] == -2.0e3 and k[n, n] == 2.0e3
    assert k[NODE, NODE] == pytest.approx(TRUSS.stiffness[NODE, NODE] + 2.0e3, rel=1e-15)
    assert c[NODE, n] == -3.0 and c[n, n] == 3.0
    assert m[n, n] == 0.225 and m[NODE, n] == 0.0
    assert m[NODE, NODE] == pytest.approx(TRUSS.mass[NODE, NODE] + 0.5, rel=1e-15)
    assert model.dof_names[-1] == "proof_mass"


def test_a_locked_proof_mass_is_a_dead_mass() -> None:
    model = ProofMassActuator(0.225, 0.5, 1e12, 0.0).coupled(TRUSS, NODE)
    f = _frequencies(model.mass, model.stiffness)
    np.testing.assert_allclose(f[:14], _with_dead_mass(0.725), rtol=1e-6)


def test_zero_stiffness_leaves_a_free_proof_mass_and_the_housing() -> None:
    model = ProofMassActuator(0.225, 0.5, 0.0, 0.0).coupled(TRUSS, NODE)
    f = _frequencies(model.mass, model.stiffness)
    assert abs(f[0]) < 1e-6
    np.testing.assert_allclose(f[1:], _with_dead_mass(0.5), rtol=1e-6)


def test_stroke_response_is_the_grounded_coupled_model_and_eq_6() -> None:
    act = ProofMassActuator.tuned(0.225, 0.5, 14.4, 0.05)  # 002 Fig. 5: tuned to 14.4 Hz
    assert act.frequency == pytest.approx(14.4, rel=1e-12)
    assert act.damping_ratio == pytest.approx(0.05, rel=1e-12)
    # a housing on a very stiff support: the stroke per coil force of Eq. (3)
    ground = LinearStructure(np.eye(1), np.zeros((1, 1)), np.full((1, 1), 1e13))
    model = act.coupled(ground, 0)
    f = np.linspace(1.0, 60.0, 300)
    h = receptance(model.mass, model.damping, model.stiffness, actuator_input(model), f)
    np.testing.assert_allclose(act.stroke_response(f), h[:, 1] - h[:, 0], rtol=1e-6)
    peak = f[np.argmax(np.abs(act.stroke_response(f)))]
    assert abs(peak - 14.4 * np.sqrt(1 - 2 * 0.05**2)) < 0.2


def test_tuning_below_the_friction_limit_is_refused() -> None:
    with pytest.raises(ConfigError, match="8 Hz"):
        ProofMassActuator.tuned(0.225, 0.5, 5.0, 0.1)
    assert ProofMassActuator.tuned(0.225, 0.5, 5.0, 0.1, lowest_tuning=0.0).frequency == 5.0
    with pytest.raises(ConfigError, match="housing_mass"):
        ProofMassActuator(0.225, -1.0, 1.0, 0.0)
