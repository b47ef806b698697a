"""The banded form of the nonlinear substructure's gains: when it is chosen, and that it is
the dense form's map.

Independent references: the dense form (inverses formed by LAPACK, stepped as matrix
products) on the same yielding building, and each scheme's step written here from the
equations of :mod:`hybridlab.integrators.nonlinear`'s docstring with
``scipy.linalg.solve_banded`` on the banded matrices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from hybridlab.devices.hysteretic import BoucWen
from hybridlab.errors import ConfigError
from hybridlab.integrators.nonlinear import NonlinearIntegrator
from hybridlab.structures.nonlinear import (
    Linear,
    NonlinearStructure,
    nonlinear_mdof,
    nonlinear_shear_building,
)

FLOORS = 100
MASS = 1000.0  # kg
DT = 1e-3  # s
STIFFNESS = MASS * (2 * math.pi * 0.5 / (2 * math.sin(math.pi / (2 * (2 * FLOORS + 1))))) ** 2


def record(steps: int, peak: float) -> np.ndarray:
    t = np.arange(steps + 1) * DT
    return peak * np.sin(2 * np.pi * 2.0 * t) * np.exp(-(((t - 0.4) / 0.25) ** 2))


def forces(steps: int) -> np.ndarray:
    return np.random.default_rng(3).normal(0.0, 2e4, size=(steps, 1))


def bouc_wen_building() -> NonlinearStructure:
    laws = [BoucWen(STIFFNESS, 2e-3, 0.05) for _ in range(FLOORS)]
    return nonlinear_shear_building([MASS] * FLOORS, laws, 0.02, device_stories=[1])


def band(matrix: np.ndarray, b: int = 1) -> np.ndarray:
    """``scipy.linalg.solve_banded``'s (2b + 1, n) storage: ``ab[b + i − j, j] = a[i, j]``."""
    n = matrix.shape[0]
    ab = np.zeros((2 * b + 1, n))
    for i in range(n):
        for j in range(max(0, i - b), min(n, i + b + 1)):
            ab[b + i - j, j] = matrix[i, j]
    return ab


def solver(matrix: np.ndarray):  # type: ignore[no-untyped-def]
    """``rhs ↦ matrix⁻¹ rhs`` by ``scipy.linalg.solve_banded`` on the tridiagonal matrix."""
    ab = band(matrix)
    return lambda rhs: scipy.linalg.solve_banded((1, 1), ab, rhs)


def tridiagonal_times(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``matrix @ x`` from its three diagonals only."""
    out = np.diag(matrix) * x
    out[:-1] += np.diag(matrix, 1) * x[1:]
    out[1:] += np.diag(matrix, -1) * x[:-1]
    return out


def reference(structure: NonlinearStructure, scheme: str, ag: np.ndarray, f: np.ndarray):  # type: ignore[no-untyped-def]
    """Floor displacements of the linear building stepped with banded solves (module doc)."""
    m, c, k = structure.mass, structure.damping, structure.stiffness
    mdiag = np.diag(m)
    gamma_dev = structure.devices[:, 0]
    h = DT
    x = np.zeros(FLOORS)
    v = np.zeros(FLOORS)
    a = -np.ones(FLOORS) * ag[0]
    held = 0.0
    out = [x.copy()]
    rho = 0.8
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    g, beta = 0.5 - am + af, 0.25 * (1 - am + af) ** 2
    d = m + g * h * c + beta * h * h * k
    coupling = am * m + af * g * h * c + af * beta * h * h * k
    solve_cr = solver(4 * m + 2 * h * c + h * h * k)
    solve_cd = solver(m + 0.5 * h * c)
    solve_d, solve_e = solver(d), solver(d - coupling)
    for step in range(ag.size - 1):
        a = a - gamma_dev / mdiag * (f[step, 0] - held)
        held = f[step, 0]

        def load(acc: float, held: float = held) -> np.ndarray:
            return -mdiag * acc - gamma_dev * held

        if scheme == "cr":
            gain_a = solve_cr(4 * mdiag * a)
            x = x + h * v + h * h * gain_a
            v = v + h * gain_a
            a = (load(ag[step + 1]) - tridiagonal_times(c, v) - tridiagonal_times(k, x)) / mdiag
        elif scheme == "central-difference":
            x = x + h * v + 0.5 * h * h * a
            half = v + 0.5 * h * a
            rhs = load(ag[step + 1]) - tridiagonal_times(k, x) - tridiagonal_times(c, half)
            a_next = solve_cd(rhs)
            v = half + 0.5 * h * a_next
            a = a_next
        else:  # kr-alpha, ρ∞ = 0.8
            alpha1_a = solve_d(mdiag * a)
            x_new = x + h * v + (0.5 + g) * h * h * alpha1_a
            v_new = v + h * alpha1_a
            xa, va = (1 - af) * x_new + af * x, (1 - af) * v_new + af * v
            r = (
                load((1 - af) * ag[step + 1] + af * ag[step])
                - tridiagonal_times(c, va)
                - tridiagonal_times(k, xa)
            )
            alpha3_a = solve_d(tridiagonal_times(coupling, a))
            y = (r - mdiag * alpha3_a) / mdiag  # (I − α₃) a_{k+1} = y
            a = solve_e(tridiagonal_times(d, y))
            x, v = x_new, v_new
        out.append(x.copy())
    return np.array(out)


def test_a_shear_building_is_stepped_banded_and_a_general_model_dense() -> None:
    assert NonlinearIntegrator(bouc_wen_building(), DT, "cr", guard=False).form == "banded"
    # a chain of 20 floors with a brace from floor 1 to the roof: K is full-width
    n = 20
    elements = [(i, i - 1) for i in range(n)] + [(n - 1, 0)]
    laws = [Linear(1e8)] * n + [Linear(1e7)]
    braced = nonlinear_mdof([1e5] * n, elements, laws, 0.02)
    assert NonlinearIntegrator(braced, 1e-3, "cr").form == "dense"
    chain = nonlinear_mdof([1e5] * n, elements[:n], laws[:n], 0.02)
    assert NonlinearIntegrator(chain, 1e-3, "cr").form == "banded"
    # two floors: 2b + 1 = 3 > n/2, a dense product is as cheap
    two = nonlinear_shear_building([1e5] * 2, [Linear(1e8)] * 2, 0.02)
    assert NonlinearIntegrator(two, 1e-3, "kr-alpha").form == "dense"
    assert NonlinearIntegrator(two, 1e-3, "kr-alpha", form="banded").form == "banded"


def test_a_consistent_mass_or_an_unknown_form_is_refused_by_name() -> None:
    s = nonlinear_shear_building([1e5] * 8, [Linear(1e8)] * 8, 0.02)
    mass = s.mass + np.diag(np.full(7, 1e3), 1) + np.diag(np.full(7, 1e3), -1)
    consistent = NonlinearStructure(mass, s.damping, s.elements, s.laws)
    assert NonlinearIntegrator(consistent, 1e-3, "cr").form == "dense"
    with pytest.raises(ConfigError, match=r"form.*diagonal mass"):
        NonlinearIntegrator(consistent, 1e-3, "cr", form="banded")
    with pytest.raises(ConfigError, match=r"form.*auto, banded or dense"):
        NonlinearIntegrator(s, 1e-3, "cr", form="sparse")


@pytest.mark.parametrize(
    ("scheme", "options"),
    [
        ("cr", {}),
        ("central-difference", {}),
        ("kr-alpha", {"rho_infinity": 0.8}),
        ("hht", {"hht_alpha": -0.1, "newton_iterations": 2}),
    ],
)
def test_the_banded_form_is_the_dense_form_on_a_yielding_100_floor_building(
    scheme: str, options: dict
) -> None:
    structure = bouc_wen_building()
    ag = record(800, 6.0)
    f = forces(ag.size - 1)
    # the guard (tested elsewhere) probes the map; here only the two forms' steps matter
    banded = NonlinearIntegrator(structure, DT, scheme, form="banded", guard=False, **options)
    dense = NonlinearIntegrator(structure, DT, scheme, form="dense", guard=False, **options)
    xb, vb, eb, rb = banded.simulate(ag, f)
    xd, vd, ed, rd = dense.simulate(ag, f)
    z = np.array([law.parameters()[2] for law in structure.laws])
    assert np.abs(xd[:, 0]).max() > 2 * z[0]  # story 1 yields
    for ours, theirs in ((xb, xd), (vb, vd), (eb, ed)):
        assert np.abs(ours - theirs).max() < 1e-12 * np.abs(theirs).max()
    if scheme == "hht":  # two iterations leave a residual: the same one in both forms
        assert rd.max() > 0.0
        story_force = STIFFNESS * np.abs(xd).max()  # the residual is a difference of these
        assert np.abs(rb - rd).max() < 1e-11 * story_force


@pytest.mark.parametrize("scheme", ["cr", "central-difference", "kr-alpha"])
def test_the_banded_step_is_the_schemes_equations_solved_by_scipy_solve_banded(
    scheme: str,
) -> None:
    laws = [Linear(STIFFNESS)] * FLOORS
    structure = nonlinear_shear_building([MASS] * FLOORS, laws, 0.02, device_stories=[1])
    ag = record(800, 3.0)
    f = forces(ag.size - 1)
    integrator = NonlinearIntegrator(structure, DT, scheme, rho_infinity=0.8, guard=False)
    assert integrator.form == "banded"
    x, _, _, _ = integrator.simulate(ag, f)
    expected = reference(structure, scheme, ag, f)
    assert np.abs(x - expected).max() < 1e-12 * np.abs(expected).max()
