"""Grillage elements and assembly against closed forms (002 §2.1 element type)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hybridlab.errors import ConfigError
from hybridlab.structures.fe import GrillageModel, Section, ladder
from hybridlab.structures.modal import eigen

TUBE = Section.tube(0.025, 0.023, 70e9, 0.33, 2700.0)
EI = TUBE.youngs_modulus * TUBE.second_moment
GJ = TUBE.shear_modulus * TUBE.torsion_constant


def _static(model: GrillageModel, loads: dict[tuple[int, str], float]) -> np.ndarray:
    k, _ = model.matrices()
    f = np.zeros(k.shape[0])
    for (node, kind), value in loads.items():
        f[model.dof(node, kind)] = value
    return np.linalg.solve(k, f)


@pytest.mark.parametrize("angle_deg", [0.0, 17.0, 90.0, 135.0, 211.0, -60.0])
def test_cantilever_tip_deflection_and_twist_at_any_angle(angle_deg: float) -> None:
    length, p, torque = 0.7, 3.0, 2.0
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    nodes = [[0.3, -0.2], [0.3 + length * c, -0.2 + length * s]]
    model = GrillageModel(np.array(nodes), ((1, 2, "t"),), {"t": TUBE}, clamped=(1,))
    x = _static(model, {(2, "w"): p})
    assert x[model.dof(2, "w")] == pytest.approx(p * length**3 / (3 * EI), rel=1e-12)
    # a torque about the element axis: components c, s on θx, θy
    x = _static(model, {(2, "theta_x"): torque * c, (2, "theta_y"): torque * s})
    twist = c * x[model.dof(2, "theta_x")] + s * x[model.dof(2, "theta_y")]
    assert twist == pytest.approx(torque * length / GJ, rel=1e-12)
    assert x[model.dof(2, "w")] == pytest.approx(0.0, abs=1e-12 * abs(twist))


@pytest.mark.parametrize("angle_deg", [0.0, 33.0, 250.0])
def test_l_frame_tip_deflection(angle_deg: float) -> None:
    a, b, p = 1.1, 0.6, 5.0
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    corner = np.array([a * c, a * s])
    tip = corner + b * np.array([-s, c])  # perpendicular to the first member
    model = GrillageModel(
        np.array([[0.0, 0.0], corner, tip]), ((1, 2, "t"), (2, 3, "t")), {"t": TUBE}, clamped=(1,)
    )
    w = _static(model, {(3, "w"): p})[model.dof(3, "w")]
    expected = p * (a**3 + b**3) / (3 * EI) + p * a * b**2 / GJ
    assert w == pytest.approx(expected, rel=1e-12)


def test_rotating_a_structure_in_its_plane_changes_no_frequency() -> None:
    model = ladder(4, 0.5, 0.5, TUBE, joint_mass=0.2)
    f0, _ = eigen(*model.matrices()[::-1])
    for angle in (0.4, 2.0, -1.1):
        r = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        turned = GrillageModel(
            model.nodes @ r.T + [1.0, -3.0],
            model.elements,
            model.sections,
            model.point_masses,
            model.clamped,
        )
        f, _ = eigen(*turned.matrices()[::-1])
        assert np.max(np.abs(f / f0 - 1.0)) < 1e-8


def test_free_free_truss_has_three_rigid_modes_and_its_total_mass() -> None:
    model = ladder(5, 0.5, 0.4, TUBE, joint_mass=0.3, clamp_last=False)
    k, m = model.matrices()
    f, _ = eigen(m, k)
    scale = f[-1]
    assert np.sum(f < 1e-6 * scale) == 3
    assert f[3] > 1e-3 * scale
    ones = np.zeros(k.shape[0])
    ones[model.translation_dofs] = 1.0
    assert np.max(np.abs(k @ ones)) < 1e-9 * np.max(np.abs(k))
    tube_mass = TUBE.mass_per_length * model.element_lengths().sum()
    assert ones @ m @ ones == pytest.approx(tube_mass + 10 * 0.3, rel=1e-12)
    assert model.total_mass == pytest.approx(tube_mass + 10 * 0.3, rel=1e-12)


def _beam(n_el: int, length: float, clamped: tuple[int, ...]) -> GrillageModel:
    nodes = np.column_stack([np.linspace(0.0, length, n_el + 1), np.zeros(n_el + 1)])
    elements = tuple((i + 1, i + 2, "t") for i in range(n_el))
    return GrillageModel(nodes, elements, {"t": TUBE}, clamped=clamped)


def _bending_frequencies(model: GrillageModel, count: int) -> np.ndarray:
    """The lowest frequencies whose modes move in w (the twist modes decouple)."""
    f, modes = eigen(*model.matrices()[::-1])
    w = np.linalg.norm(modes[model.translation_dofs], axis=0)
    return f[w > 1e-8 * np.linalg.norm(modes, axis=0)][:count]


def _euler_bernoulli(length: float, roots: list[float]) -> np.ndarray:
    scale = math.sqrt(EI / (TUBE.mass_per_length * length**4)) / (2 * math.pi)
    return np.array(roots) ** 2 * scale


def test_cantilever_converges_from_above_within_half_a_percent_from_five_elements() -> None:
    roots = [brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, a, a + 1.0) for a in (1, 4, 7)]
    exact = _euler_bernoulli(2.0, roots)
    previous = np.full(3, np.inf)
    for n_el in (5, 6, 8, 12):
        err = _bending_frequencies(_beam(n_el, 2.0, (1,)), 3) / exact - 1.0
        assert np.all(err > 0.0)
        assert np.all(err < 0.005)
        assert np.all(err < previous)
        previous = err


def test_clamped_clamped_beam_converges_from_seven_elements() -> None:
    roots = [brentq(lambda x: math.cos(x) * math.cosh(x) - 1.0, a, a + 1.0) for a in (4, 7, 10.5)]
    exact = _euler_bernoulli(3.0, roots)
    previous = np.full(3, np.inf)
    for n_el in (7, 9, 12):
        err = _bending_frequencies(_beam(n_el, 3.0, (1, n_el + 1)), 3) / exact - 1.0
        assert np.all(err > 0.0)
        assert np.all(err < 0.005)
        assert np.all(err < previous)
        previous = err


def test_bad_models_are_refused_with_the_key() -> None:
    nodes = np.array([[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ConfigError, match="section"):
        GrillageModel(nodes, ((1, 2, "nope"),), {"t": TUBE})
    with pytest.raises(ConfigError, match="node numbers 1 to 2"):
        GrillageModel(nodes, ((1, 3, "t"),), {"t": TUBE})
    with pytest.raises(ConfigError, match="inner_diameter"):
        Section.tube(0.02, 0.03, 70e9, 0.3, 2700.0)
    model = GrillageModel(nodes, ((1, 2, "t"),), {"t": TUBE}, clamped=(1,))
    with pytest.raises(ConfigError, match="not clamped"):
        model.dof(1)
