"""Integrators: batch axis, MDOF runs against scipy, device-force sign, buffers, options."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.integrators import (
    RK4,
    ExactDiscretization,
    Newmark,
    StructureIntegrator,
    make_integrator,
    simulate,
)
from hybridlab.structures import LinearStructure, modal_damping, sdof

# RTHS benchmark reference structure, case 1 (/work/shared/benchmarks/rths_benchmark.md).
BENCHMARK_K = np.array(
    [
        [26054883.8796, -23133938.8771, 5937035.4633],
        [-23133938.8771, 32560774.1864, -14419970.7772],
        [5937035.4633, -14419970.7772, 9267275.5062],
    ]
)


def _three_dof() -> LinearStructure:
    mass = 1000.0 * np.eye(3)
    return LinearStructure(
        mass=mass,
        damping=modal_damping(mass, BENCHMARK_K, 0.05),
        stiffness=BENCHMARK_K,
        devices=np.array([[1.0], [0.0], [0.0]]),
        dof_names=("floor1", "floor2", "floor3"),
        device_names=("specimen",),
    )


def _ground(t: np.ndarray) -> np.ndarray:
    return 1.5 * np.sin(2 * np.pi * 1.3 * t) + 0.8 * np.sin(2 * np.pi * 6.1 * t + 0.4)


def _all(structure: LinearStructure, dt: float) -> list[StructureIntegrator]:
    return [
        RK4(structure, dt),
        Newmark(structure, dt),
        ExactDiscretization(structure, dt, ground_hold="zoh"),
        ExactDiscretization(structure, dt, ground_hold="foh"),
    ]


def _lsim(structure: LinearStructure, t: np.ndarray, u: np.ndarray, interp: bool) -> np.ndarray:
    a, bg, bf = structure.state_matrices()
    system = scipy.signal.StateSpace(
        a, np.column_stack([bg, bf]), np.eye(a.shape[0]), np.zeros((a.shape[0], u.shape[1]))
    )
    _, y, _ = scipy.signal.lsim(system, u, t, interp=interp)
    return y


@pytest.mark.parametrize("index", range(4))
def test_batch_equals_separate_runs(index: int) -> None:
    s = _three_dof()
    dt = 1 / 1024
    t = np.arange(257) * dt
    rng = np.random.default_rng(7)
    x0 = rng.normal(scale=1e-3, size=(3, 3))
    v0 = rng.normal(scale=1e-2, size=(3, 3))
    ground = np.stack([_ground(t), -_ground(t), 0.5 * _ground(t + 0.1)])
    force = rng.normal(scale=100.0, size=(3, t.size - 1, 1))
    integrator = _all(s, dt)[index]
    xb, vb, ab = simulate(integrator, ground, force, x0, v0)
    for i in range(3):
        x1, v1, a1 = simulate(integrator, ground[i], force[i], x0[i], v0[i])
        np.testing.assert_allclose(xb[i], x1[0], rtol=0, atol=1e-14)
        np.testing.assert_allclose(vb[i], v1[0], rtol=0, atol=1e-14)
        np.testing.assert_allclose(ab[i], a1[0], rtol=0, atol=1e-12)


def test_exact_foh_matches_lsim_interpolated() -> None:
    s = _three_dof()
    dt = 1 / 1024
    t = np.arange(2049) * dt
    u = np.column_stack([_ground(t), np.full(t.size, 800.0)])
    y = _lsim(s, t, u, interp=True)
    x, v, _ = simulate(ExactDiscretization(s, dt, "foh"), u[:, 0], np.full((t.size - 1, 1), 800.0))
    np.testing.assert_allclose(x[0], y[:, :3], rtol=0, atol=1e-9 * np.abs(y[:, :3]).max())
    np.testing.assert_allclose(v[0], y[:, 3:], rtol=0, atol=1e-9 * np.abs(y[:, 3:]).max())


def test_exact_zoh_matches_lsim_held_inputs() -> None:
    s = _three_dof()
    dt = 1 / 1024
    t = np.arange(2049) * dt
    rng = np.random.default_rng(3)
    force = rng.normal(scale=500.0, size=t.size)
    u = np.column_stack([_ground(t), force])
    y = _lsim(s, t, u, interp=False)
    x, v, _ = simulate(ExactDiscretization(s, dt, "zoh"), u[:, 0], force[:-1, None])
    np.testing.assert_allclose(x[0], y[:, :3], rtol=0, atol=1e-9 * np.abs(y[:, :3]).max())
    np.testing.assert_allclose(v[0], y[:, 3:], rtol=0, atol=1e-9 * np.abs(y[:, 3:]).max())


def test_rk4_matches_lsim_interpolated() -> None:
    # RK4 solves the piecewise-linear ground motion to O(h⁴).
    s = _three_dof()
    dt = 1 / 4096
    t = np.arange(4097) * dt
    u = np.column_stack([_ground(t), np.full(t.size, -300.0)])
    y = _lsim(s, t, u, interp=True)
    x, _, _ = simulate(RK4(s, dt), u[:, 0], np.full((t.size - 1, 1), -300.0))
    np.testing.assert_allclose(x[0], y[:, :3], rtol=0, atol=1e-7 * np.abs(y[:, :3]).max())


@pytest.mark.parametrize(("index", "tol"), [(0, 2e-5), (1, 3e-3), (2, 5e-3), (3, 2e-5)])
def test_mdof_matches_solve_ivp(index: int, tol: float) -> None:
    s = _three_dof()
    a, bg, bf = s.state_matrices()
    force = 600.0

    def rhs(time: float, z: np.ndarray) -> np.ndarray:
        return a @ z + bg * _ground(np.asarray(time)) + bf[:, 0] * force

    dt = 1 / 4096
    t = np.arange(4097) * dt
    z0 = np.array([1e-3, -5e-4, 2e-4, 0.0, 0.01, 0.0])
    ref = scipy.integrate.solve_ivp(rhs, (0, t[-1]), z0, "DOP853", t, rtol=1e-12, atol=1e-15)
    x, v, _ = simulate(
        _all(s, dt)[index], _ground(t), np.full((t.size - 1, 1), force), z0[:3], z0[3:]
    )
    scale = np.abs(ref.y[:3]).max()
    np.testing.assert_allclose(x[0], ref.y[:3].T, rtol=0, atol=tol * scale)
    scale_v = np.abs(ref.y[3:]).max()
    np.testing.assert_allclose(v[0], ref.y[3:].T, rtol=0, atol=tol * scale_v)


@pytest.mark.parametrize("index", range(4))
def test_constant_device_force_gives_static_deflection(index: int) -> None:
    k, m, f = 4.0e5, 1000.0, 250.0
    s = sdof(m, math.sqrt(k / m) / (2 * math.pi), 0.5)
    dt = 0.01
    held = np.broadcast_to(np.array([f, -f])[:, None, None], (2, 1000, 1))
    x, _, a = simulate(_all(s, dt)[index], np.zeros((2, 1001)), held)
    np.testing.assert_allclose(a[:, 0, 0], [-f / m, f / m], rtol=1e-14)
    np.testing.assert_allclose(x[:, -1, 0], [-f / k, f / k], rtol=1e-9)
    np.testing.assert_allclose(a[:, -1], 0.0, atol=1e-9 * f / m)


@pytest.mark.parametrize("index", range(4))
def test_acceleration_is_equation_of_motion_at_step_end(index: int) -> None:
    s = _three_dof()
    f = np.array([[100.0], [-50.0]])
    ag0, ag1 = np.array([0.3, -0.1]), np.array([0.5, 0.2])
    x0 = [[1e-3, 0, 0], [0, 2e-3, 0]]
    xs, vs, a = simulate(_all(s, 1e-3)[index], np.stack([ag0, ag1], axis=1), f[:, None], x0, 0.01)
    x, v = xs[:, 1], vs[:, 1]
    expected = (
        np.linalg.solve(s.mass, (-s.stiffness @ x.T - s.damping @ v.T - s.devices @ f.T)).T
        - ag1[:, None] * s.influence
    )
    np.testing.assert_allclose(a[:, 1], expected, rtol=1e-12)


def test_exact_transition_matrix_sdof_closed_form() -> None:
    s = sdof(2.0, 1.5, 0.05)
    h = 0.013
    w = 2 * math.pi * 1.5
    z, wd = 0.05, 2 * math.pi * 1.5 * math.sqrt(1 - 0.05**2)
    e = math.exp(-z * w * h)
    c, sn = math.cos(wd * h), math.sin(wd * h)
    phi = e * np.array(
        [
            [c + z * w / wd * sn, sn / wd],
            [-(w**2) / wd * sn, c - z * w / wd * sn],
        ]
    )
    np.testing.assert_allclose(ExactDiscretization(s, h, "zoh").maps.phi, phi, rtol=1e-12)


def test_rk4_transition_is_taylor_polynomial() -> None:
    s = _three_dof()
    h = 1e-3
    ah = s.state_matrices().A * h
    expected = np.eye(6) + ah + ah @ ah / 2 + ah @ ah @ ah / 6 + ah @ ah @ ah @ ah / 24
    np.testing.assert_allclose(RK4(s, h).maps.phi, expected, rtol=1e-12, atol=1e-14)


def test_newmark_average_acceleration_unconditionally_stable() -> None:
    s = sdof(1.0, 1.0, 0.0)
    for dt in (0.1, 10.0, 1000.0):
        # undamped 2×2 map: eigenvalues on the unit circle ⇔ det Φ = 1 and |tr Φ| ≤ 2
        phi = Newmark(s, dt).maps.phi
        assert np.linalg.det(phi) == pytest.approx(1.0, abs=1e-9)
        assert abs(np.trace(phi)) <= 2.0
    # RK4 is not: beyond ω h = 2√2 it grows
    assert np.max(np.abs(np.linalg.eigvals(RK4(s, 3.0 / (2 * math.pi)).maps.phi))) > 1.0


def test_factory_and_validation() -> None:
    s = sdof(1.0, 1.0, 0.02)
    assert isinstance(make_integrator("rk4", s, 0.01), RK4)
    assert make_integrator("exact_zoh", s, 0.01).ground_hold == "zoh"  # type: ignore[attr-defined]
    assert make_integrator("newmark", s, 0.01, beta=1 / 6).beta == pytest.approx(1 / 6)  # type: ignore[attr-defined]
    with pytest.raises(ConfigError):
        make_integrator("euler", s, 0.01)
    with pytest.raises(ConfigError):
        RK4(s, 0.0)
    with pytest.raises(ConfigError):
        ExactDiscretization(s, 0.01, ground_hold="tustin")
    with pytest.raises(ConfigError):
        Newmark(s, 0.01, beta=-1.0)
    with pytest.raises(ConfigError, match="ground"):
        simulate(RK4(s, 0.01), np.zeros(1))
