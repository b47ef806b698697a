"""Builders: SDOF (000 Table 5.5), shear buildings, 000 Tables 5.10/5.11 and coupling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridlab.errors import ConfigError
from hybridlab.structures import (
    couple,
    damping_ratios,
    eigen,
    sdof,
    shear_building,
    shear_building_from_frequencies,
    shear_stiffness_matrix,
    story_stiffnesses_from_frequencies,
)

# 000 Table 5.10 (5DOF) and Table 5.11 (3DOF).
TABLE_5_10 = (163.1e3, [1.75, 5.42, 9.17, 14.35, 18.68], [0.0128, 0.010, 0.008, 0.009, 0.011])
TABLE_5_11 = (61.17e3, [2.41, 7.23, 13.91], [0.0147, 0.045, 0.055])


def test_sdof_table_5_5() -> None:
    s = sdof(248.53e3, 1.0, 0.02)
    w = 2 * math.pi
    assert s.stiffness[0, 0] == pytest.approx(248.53e3 * w**2, rel=1e-15)
    assert s.damping[0, 0] == pytest.approx(2 * 0.02 * 248.53e3 * w, rel=1e-15)
    freqs, _ = eigen(s)
    assert freqs[0] == pytest.approx(1.0, rel=1e-14)
    assert damping_ratios(s)[0] == pytest.approx(0.02, rel=1e-14)
    assert s.device_names == ("damper",)
    np.testing.assert_array_equal(s.devices, [[1.0]])


def test_sdof_validation() -> None:
    with pytest.raises(ConfigError):
        sdof(-1.0, 1.0, 0.02)
    with pytest.raises(ConfigError):
        sdof(1.0, 0.0, 0.02)
    with pytest.raises(ConfigError):
        sdof(1.0, 1.0, -0.1)


def test_shear_building_matrices_and_devices() -> None:
    s = shear_building([1.0, 2.0, 3.0], [10.0, 20.0, 30.0], device_floors=[1, 3])
    np.testing.assert_array_equal(s.mass, np.diag([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(
        s.stiffness, [[30.0, -20.0, 0.0], [-20.0, 50.0, -30.0], [0.0, -30.0, 30.0]]
    )
    np.testing.assert_array_equal(s.damping, np.zeros((3, 3)))
    # story 1: x1 − 0; story 3: x3 − x2
    np.testing.assert_array_equal(s.devices, [[1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    assert s.device_names == ("damper1", "damper2")
    assert s.dof_names == ("floor1", "floor2", "floor3")
    with pytest.raises(ConfigError):
        shear_building([1.0, 1.0], [1.0, 1.0], device_floors=[0])
    with pytest.raises(ConfigError):
        shear_building([1.0, 1.0], [1.0, -1.0])
    with pytest.raises(ConfigError):
        shear_building([1.0, 1.0, 1.0], [1.0, 1.0])


def test_uniform_shear_building_closed_form_frequencies() -> None:
    # Uniform fixed-free chain: ω_r = 2 √(k/m) sin((2r − 1)π / (2(2n + 1))).
    n, m, k = 6, 2.0e4, 3.0e7
    freqs, _ = eigen(shear_building(m, np.full(n, k)))
    r = np.arange(1, n + 1)
    expected = 2 * np.sqrt(k / m) * np.sin((2 * r - 1) * np.pi / (2 * (2 * n + 1))) / (2 * np.pi)
    np.testing.assert_allclose(freqs, expected, rtol=1e-12)
    back = story_stiffnesses_from_frequencies(m, expected)
    np.testing.assert_allclose(back, k, rtol=1e-9)


@pytest.mark.parametrize("table", [TABLE_5_10, TABLE_5_11], ids=["table5.10", "table5.11"])
def test_from_frequencies_reproduces_000_tables(table: tuple) -> None:
    total, freqs, zetas = table
    s = shear_building_from_frequencies(total, freqs, zetas)
    n = len(freqs)
    np.testing.assert_allclose(s.mass, np.eye(n) * total / n, rtol=1e-15)
    got_f, _ = eigen(s)
    np.testing.assert_allclose(got_f, freqs, rtol=1e-3)
    np.testing.assert_allclose(got_f, freqs, rtol=1e-9)
    np.testing.assert_allclose(damping_ratios(s), zetas, rtol=1e-3)
    # a genuine shear building: tridiagonal, positive springs, rows 2..n sum to zero
    k_story = -np.diagonal(s.stiffness, 1)
    k1 = s.stiffness.sum(axis=1)[0]
    assert k1 > 0 and np.all(k_story > 0)
    np.testing.assert_allclose(
        s.stiffness, shear_stiffness_matrix(np.concatenate([[k1], k_story])), rtol=1e-12
    )


def test_two_story_inverse_problem_closed_form() -> None:
    # m = 1: k1 k2 = λ1 λ2 and k1 + 2 k2 = λ1 + λ2, so k2 = (S ± √(S² − 8P)) / 4.
    lam = (2 * np.pi * np.array([1.0, 3.0])) ** 2
    s_, p_ = lam.sum(), lam.prod()
    roots = [(s_ + sign * math.sqrt(s_**2 - 8 * p_)) / 4 for sign in (1, -1)]
    solutions = [np.array([s_ - 2 * k2, k2]) for k2 in roots]
    k = story_stiffnesses_from_frequencies(1.0, [1.0, 3.0])
    assert any(np.allclose(k, sol, rtol=1e-10) for sol in solutions)


@pytest.mark.parametrize("freqs", [[1.0, 2.0], [1.0, 2.0, 3.0]])
def test_infeasible_frequencies(freqs: list[float]) -> None:
    # two floors need f2/f1 ≥ 1 + √2 (S² ≥ 8P above)
    with pytest.raises(ConfigError, match="infeasible"):
        shear_building_from_frequencies(1000.0, freqs, 0.02)


def test_frequencies_must_increase() -> None:
    with pytest.raises(ConfigError, match="increasing"):
        story_stiffnesses_from_frequencies(1000.0, [3.0, 1.0])


def test_couple_joint_damper_system() -> None:
    a = shear_building_from_frequencies(*TABLE_5_10)
    b = shear_building_from_frequencies(*TABLE_5_11)
    s = couple(a, b, "floor3", 2)
    assert s.n_dof == 8 and s.n_devices == 1
    assert s.dof_names[2] == "a.floor3" and s.dof_names[7] == "b.floor3"
    assert s.device_names == ("joint damper",)
    expected = np.zeros(8)
    expected[2], expected[7] = 1.0, -1.0
    np.testing.assert_array_equal(s.devices[:, 0], expected)
    np.testing.assert_array_equal(s.mass[:5, 5:], 0.0)
    np.testing.assert_array_equal(s.stiffness[5:, 5:], b.stiffness)
    np.testing.assert_array_equal(s.damping[:5, :5], a.damping)
    np.testing.assert_array_equal(s.influence, np.ones(8))
    x = np.arange(8.0)[None, :]
    np.testing.assert_allclose(s.device_displacement(x), [[2.0 - 7.0]])
    # without the device the frames stay independent: the union of their spectra
    freqs, _ = eigen(s)
    np.testing.assert_allclose(freqs, np.sort(TABLE_5_10[1] + TABLE_5_11[1]), rtol=1e-9)


def test_couple_keeps_existing_devices() -> None:
    a = sdof(10.0, 1.0, 0.02, device_names=("d",))
    b = shear_building([5.0, 5.0], [100.0, 100.0], device_floors=[2])
    s = couple(a, b, 0, -1, name="link")
    assert s.device_names == ("a.d", "b.damper", "link")
    np.testing.assert_array_equal(s.devices, [[1.0, 0.0, 1.0], [0.0, -1.0, 0.0], [0.0, 1.0, -1.0]])
