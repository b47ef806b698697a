"""Modes and damping matrices against closed forms, 002 Eq. (1) and the RTHS benchmark."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.errors import ConfigError
from hybridlab.structures import (
    damping_ratios,
    eigen,
    modal_damping,
    rayleigh_coefficients,
    rayleigh_damping,
    shear_building,
)

# /work/shared/benchmarks/rths_benchmark.md, reference structure (all cases), N/m.
BENCHMARK_K = np.array(
    [
        [26054883.8796, -23133938.8771, 5937035.4633],
        [-23133938.8771, 32560774.1864, -14419970.7772],
        [5937035.4633, -14419970.7772, 9267275.5062],
    ]
)
# Case 1: 1000 kg per floor, 5 % in all modes, N·s/m.
BENCHMARK_C1 = np.array(
    [
        [14084.275745299876, -7873.031460913151, 440.4514988426247],
        [-7873.031460913151, 14943.622937895665, -6348.672096305331],
        [440.4514988426247, -6348.672096305331, 7223.101316804461],
    ]
)


def _random_spd(n: int, seed: int, scale: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T + n * np.eye(n))


def test_eigen_two_dof_closed_form() -> None:
    m, k = 2.0, 800.0
    mass = m * np.eye(2)
    stiffness = np.array([[2 * k, -k], [-k, k]])
    freqs, modes = eigen(mass, stiffness)
    lam = k / m * np.array([(3 - math.sqrt(5)) / 2, (3 + math.sqrt(5)) / 2])
    np.testing.assert_allclose(freqs, np.sqrt(lam) / (2 * math.pi), rtol=1e-14)
    ratios = np.array([(1 + math.sqrt(5)) / 2, (1 - math.sqrt(5)) / 2])
    for i in range(2):
        phi1 = 1.0 / math.sqrt(m * (1 + ratios[i] ** 2))
        expected = np.array([phi1, ratios[i] * phi1])
        expected *= np.sign(expected[np.argmax(np.abs(expected))])
        np.testing.assert_allclose(modes[:, i], expected, rtol=1e-13)


def test_eigen_orthogonality_general_mass() -> None:
    mass = _random_spd(4, 1, 10.0)
    stiffness = _random_spd(4, 2, 1e4)
    freqs, modes = eigen(mass, stiffness)
    assert np.all(np.diff(freqs) > 0)
    np.testing.assert_allclose(modes.T @ mass @ modes, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(
        modes.T @ stiffness @ modes, np.diag((2 * np.pi * freqs) ** 2), rtol=1e-10, atol=1e-8
    )


def test_eigen_rejects_unstable_stiffness() -> None:
    with pytest.raises(ConfigError):
        eigen(np.eye(2), np.diag([1.0, -1.0]))
    with pytest.raises(ConfigError):
        eigen(np.eye(2))


@pytest.mark.parametrize("zetas", [0.03, [0.01, 0.02, 0.05, 0.1]])
def test_modal_damping_reproduces_ratios(zetas: float | list[float]) -> None:
    mass = _random_spd(4, 3, 5.0)
    stiffness = _random_spd(4, 4, 2e5)
    c = modal_damping(mass, stiffness, zetas)
    freqs, modes = eigen(mass, stiffness)
    expected = 2 * np.broadcast_to(np.asarray(zetas, float), (4,)) * 2 * np.pi * freqs
    modal = modes.T @ c @ modes
    np.testing.assert_allclose(np.diag(modal), expected, rtol=1e-10)
    np.testing.assert_allclose(modal - np.diag(np.diag(modal)), 0.0, atol=1e-10 * expected.max())


def test_modal_damping_equals_002_eq1_with_unnormalised_eigenvectors() -> None:
    # Independent form of 002 §2.3 Eq. (1): U from a general eigen-solver of M⁻¹K.
    mass = _random_spd(3, 5, 3.0)
    stiffness = _random_spd(3, 6, 1e5)
    zetas = np.array([0.02, 0.04, 0.07])
    lam, u = np.linalg.eig(np.linalg.solve(mass, stiffness))
    order = np.argsort(lam.real)
    lam, u = lam.real[order], u.real[:, order]
    expected = mass @ u @ np.diag(2 * zetas * np.sqrt(lam)) @ np.linalg.inv(u)
    np.testing.assert_allclose(
        modal_damping(mass, stiffness, zetas), expected, rtol=1e-9, atol=1e-9 * abs(expected).max()
    )


def test_modal_damping_matches_rths_benchmark_case1() -> None:
    c = modal_damping(1000.0 * np.eye(3), BENCHMARK_K, 0.05)
    # The published C used frequencies rounded to 0.01 rad/s: agreement to ~1e-4.
    np.testing.assert_allclose(c, BENCHMARK_C1, rtol=1e-4)


def test_modal_damping_rejects_wrong_ratio_count() -> None:
    with pytest.raises(ConfigError):
        modal_damping(np.eye(3), BENCHMARK_K, [0.05, 0.05])


def test_rayleigh_through_two_modes() -> None:
    s = shear_building([1000.0, 1000.0, 800.0], [2e6, 1.5e6, 1e6])
    freqs, _ = eigen(s)
    zeta = 0.04
    c = rayleigh_damping(s.mass, s.stiffness, zeta, freqs[0], freqs[2])
    ratios = damping_ratios(shear_building(s.mass.diagonal(), [2e6, 1.5e6, 1e6], c))
    assert ratios[0] == pytest.approx(zeta, rel=1e-12)
    assert ratios[2] == pytest.approx(zeta, rel=1e-12)
    alpha, beta = rayleigh_coefficients(zeta, freqs[0], freqs[2])
    w2 = 2 * np.pi * freqs[1]
    assert ratios[1] == pytest.approx(alpha / (2 * w2) + beta * w2 / 2, rel=1e-12)
    assert ratios[1] < zeta  # the Rayleigh curve dips between the two anchor frequencies


def test_rayleigh_coefficients_closed_form_pair() -> None:
    # α = 2ω1ω2(ζ1ω2 − ζ2ω1)/(ω2² − ω1²), β = 2(ζ2ω2 − ζ1ω1)/(ω2² − ω1²)
    w1, w2, z1, z2 = 2 * math.pi, 6 * math.pi, 0.02, 0.05
    alpha, beta = rayleigh_coefficients((z1, z2), 1.0, 3.0)
    assert alpha / (2 * w1) + beta * w1 / 2 == pytest.approx(z1, rel=1e-13)
    assert alpha / (2 * w2) + beta * w2 / 2 == pytest.approx(z2, rel=1e-13)
    with pytest.raises(ConfigError):
        rayleigh_coefficients(0.02, 1.0, 1.0)
    with pytest.raises(ConfigError):
        rayleigh_coefficients(-0.02, 1.0, 2.0)
