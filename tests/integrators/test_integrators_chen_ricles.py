"""The CR algorithm and central difference: spectral properties and accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from hybridlab.integrators import CentralDifference, ChenRicles, Newmark, make_integrator, simulate
from hybridlab.structures import LinearStructure
from hybridlab.structures.builders import sdof


def spectral_radius(integrator) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(integrator.maps.phi))))


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_cr_has_the_eigenvalues_of_the_average_acceleration_rule(zeta: float) -> None:
    structure = sdof(1000.0, 2.0, zeta)
    for dt in (0.001, 0.05, 1.0):  # up to ωΔt ≈ 12.6: unconditionally stable
        cr = np.sort_complex(np.linalg.eigvals(ChenRicles(structure, dt).maps.phi))
        nm = np.sort_complex(np.linalg.eigvals(Newmark(structure, dt).maps.phi))
        assert np.allclose(cr, nm, atol=1e-12)
        assert spectral_radius(ChenRicles(structure, dt)) <= 1.0 + 1e-12


def test_central_difference_eigenvalues_and_stability_limit() -> None:
    structure = sdof(1000.0, 2.0, 0.0)
    w = 2 * math.pi * 2.0
    for dt in (0.01, 0.1, 1.9 / w):
        eig = np.linalg.eigvals(CentralDifference(structure, dt).maps.phi)
        # λ = e^{±jΩ}, cos Ω = 1 − (ωΔt)²/2 (the three-term recurrence)
        assert np.allclose(np.abs(eig), 1.0, atol=1e-9)
        assert np.allclose(np.cos(np.angle(eig)), 1 - (w * dt) ** 2 / 2, atol=1e-9)
    assert spectral_radius(CentralDifference(structure, 2.05 / w)) > 1.0


def test_central_difference_is_the_three_term_recurrence_with_damping() -> None:
    m, c, k, h = 2.0, 0.3, 50.0, 0.01
    structure = LinearStructure(mass=np.eye(1) * m, damping=np.eye(1) * c, stiffness=np.eye(1) * k)
    ag = np.sin(np.arange(400) * h * 3.0)
    x, _, _ = simulate(CentralDifference(structure, h), ag)
    p = -m * ag
    ref = np.zeros(ag.size)
    prev = ref[0] - 0.0 + 0.5 * h * h * p[0] / m  # x_{−1} from x_0 = v_0 = 0
    ref[1] = (p[0] - (k - 2 * m / h**2) * ref[0] - (m / h**2 - c / (2 * h)) * prev) / (
        m / h**2 + c / (2 * h)
    )
    for i in range(1, ag.size - 1):
        ref[i + 1] = (
            p[i] - (k - 2 * m / h**2) * ref[i] - (m / h**2 - c / (2 * h)) * ref[i - 1]
        ) / (m / h**2 + c / (2 * h))
    assert np.allclose(x[0, :, 0], ref, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("name", ["cr", "central-difference", "central_difference"])
def test_second_order_convergence_to_the_exact_response(name: str) -> None:
    structure = sdof(1000.0, 1.5, 0.03)
    a, b, _ = structure.state_matrices()
    errors = []
    for dt in (0.004, 0.002):
        t = np.arange(round(4.0 / dt) + 1) * dt
        ag = np.sin(2 * math.pi * 0.8 * t)
        x, _, _ = simulate(make_integrator(name, structure, dt), ag)
        system = scipy.signal.StateSpace(a, b[:, None], np.eye(2)[:1], np.zeros((1, 1)))
        _, exact, _ = scipy.signal.lsim(system, ag, t, interp=True)
        errors.append(np.max(np.abs(x[0, :, 0] - exact)))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.15)
