"""Two-sensor velocity feedback of the proof-mass actuator (002 §4, Eq. 7–13): the
stability map as one batched eigenvalue computation, checked point by point and by time
simulation; pole placement of one pair; integrating accelerometers; the compiled run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.control.output_feedback import (
    closed_loop_matrix,
    growth_rate,
    integrating_accelerometers,
    place_pair,
)
from hybridlab.engine.executor import run_virtual
from hybridlab.methods.proof_mass_control import load_truss

ACTIVE = Path(__file__).parents[2] / "examples" / "truss_active_feedback.toml"


@pytest.fixture(scope="module")
def truss():
    return load_truss(ACTIVE)


def _args(truss):
    m = truss.model
    return m.mass, m.damping, m.stiffness, truss.actuator_input, truss.output_matrix


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from a value of either set to the nearest of the other."""
    gap = np.abs(a[:, None] - b[None, :])
    return float(max(gap.min(axis=1).max(), gap.min(axis=0).max()))


def test_the_batched_map_equals_a_point_by_point_loop(truss) -> None:
    grid = truss.map()
    np.testing.assert_allclose(grid.g1, np.arange(-20.0, 31.0, 5.0))
    np.testing.assert_allclose(grid.g2, np.arange(-20.0, 21.0, 5.0))
    m, d, k, b, c = _args(truss)
    n = m.shape[0]
    for j, g2 in enumerate(grid.g2):
        for i, g1 in enumerate(grid.g1):
            # the pencil of M q̈ + (D − b F C) q̇ + K q = 0, solved as a generalised problem
            d_cl = d - np.outer(b, np.array([g1, g2]) @ c)
            lhs = np.block([[np.zeros((n, n)), np.eye(n)], [-k, -d_cl]])
            rhs = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), m]])
            values = scipy.linalg.eigvals(lhs, rhs)
            batched = grid.eigenvalues[j, i]
            assert _distance(batched, values) < 1e-8 * np.abs(values).max()
            assert grid.max_real[j, i] == pytest.approx(values.real.max(), abs=1e-9)
            assert grid.stable[j, i] == (values.real.max() < 0)


def test_stability_map_json(capsys: pytest.CaptureFixture[str], truss, tmp_path: Path) -> None:
    figure = tmp_path / "map.png"
    assert main(["stability-map", str(ACTIVE), "--json", "-o", str(figure)]) == 0
    printed = json.loads(capsys.readouterr().out)
    grid = truss.map()
    assert printed["g1"] == grid.g1.tolist() and printed["g2"] == grid.g2.tolist()
    np.testing.assert_allclose(printed["max_real"], grid.max_real, rtol=1e-12)
    assert printed["stable"] == grid.stable.tolist()
    assert 0 < np.sum(grid.stable) < grid.stable.size  # both kinds on 002's grid
    assert figure.stat().st_size > 10_000


def test_time_simulations_agree_in_sign_with_the_largest_real_part(truss) -> None:
    grid = truss.map()
    gains = np.stack(np.meshgrid(grid.g1, grid.g2), axis=-1).reshape(-1, 2)
    a = closed_loop_matrix(*_args(truss), gains)
    z0 = np.random.default_rng(1).standard_normal(a.shape[-1])  # every mode excited
    # e^{A dt} is exact at any dt
    rate = growth_rate(a, z0, dt=1e-2, duration=80.0).reshape(grid.max_real.shape)
    decided = np.abs(grid.max_real) >= 0.02
    assert decided.sum() >= 0.9 * decided.size
    assert np.all(np.sign(rate[decided]) == np.sign(grid.max_real[decided]))


def test_one_pair_placed_by_the_rank_one_identity(truss) -> None:
    open_loop = np.linalg.eigvals(closed_loop_matrix(*_args(truss), np.zeros(2)))
    first = open_loop[open_loop.imag > 0]
    first = first[np.argmin(np.abs(first))]
    wn = abs(first)
    target = wn * (-0.04 + 1j * np.sqrt(1 - 0.04**2))  # mode 1 at 4 % damping
    placed = place_pair(*_args(truss), target)
    distance = np.min(np.abs(placed.eigenvalues - target))
    assert distance < 1e-8 * wn
    assert np.min(np.abs(placed.eigenvalues - np.conj(target))) < 1e-8 * wn
    assert placed.stable == bool(np.all(placed.eigenvalues.real < 0))


def test_ideal_integrating_accelerometers_add_two_poles_at_the_origin(truss) -> None:
    velocity = np.linalg.eigvals(closed_loop_matrix(*_args(truss), truss.gains))
    integrated = np.linalg.eigvals(integrating_accelerometers(*_args(truss), truss.gains, 0.0))
    near_zero = np.abs(integrated) < 1e-6
    assert near_zero.sum() == 2
    assert _distance(integrated[~near_zero], velocity) < 1e-7 * np.abs(velocity).max()
    leaky = np.linalg.eigvals(integrating_accelerometers(*_args(truss), truss.gains, 0.1))
    assert np.sum(np.abs(leaky + 2 * np.pi * 0.1) < 1e-3) >= 1


@pytest.mark.slow  # compiles the run loop
def test_the_compiled_hammer_run_equals_scipy_lsim() -> None:
    test = load_test(ACTIVE, {"run": {"duration": "1 s"}})
    result = run_virtual(test.method)
    method = test.method.members[0]
    truss = method.truss
    a = truss.state_matrix()
    n = truss.model.n_dof
    hammer = truss.model.dof_names.index("w8")
    b = np.zeros(a.shape[0])
    b[n:] = np.linalg.solve(truss.model.mass, np.eye(n)[hammer])
    node1 = truss.model.dof_names.index("w1")
    c = a[n + node1][None]
    d = np.array([[b[n + node1]]])
    force = result["hammer_force"][0]
    _, y, _ = scipy.signal.lsim((a, b[:, None], c, d), force, result.time, interp=False)
    np.testing.assert_allclose(
        result["acceleration_w1"][0], y, rtol=1e-7, atol=1e-9 * np.abs(y).max()
    )


def test_the_map_with_integrating_accelerometers(tmp_path: Path) -> None:
    text = ACTIVE.read_text().replace(
        "sensors = [1, 4]\n",
        'sensors = [1, 4]\nsensor_type = "integrated_acceleration"\n'
        'integrator_corner = "0.1 Hz"\n',
    )
    path = tmp_path / "integrated.toml"
    path.write_text(text)
    truss = load_truss(path)
    assert truss.corner == pytest.approx(0.1)
    grid = truss.map()
    m, d, k, b, c = _args(truss)
    n, wc = m.shape[0], 2 * np.pi * 0.1
    for j, i in ((0, 0), (4, 4), (6, 3), (8, 10)):
        g = np.array([grid.g1[i], grid.g2[j]])
        # E ż = A z for z = [q, q̇, v̂]: M q̈ + D q̇ + K q = b g·v̂, v̂' = C q̈ − ω_c v̂
        e = np.eye(2 * n + 2)
        e[n : 2 * n, n : 2 * n] = m
        e[2 * n :, n : 2 * n] = -c
        a = np.zeros_like(e)
        a[:n, n : 2 * n] = np.eye(n)
        a[n : 2 * n, :n] = -k
        a[n : 2 * n, n : 2 * n] = -d
        a[n : 2 * n, 2 * n :] = np.outer(b, g)
        a[2 * n :, 2 * n :] = -wc * np.eye(2)
        values = scipy.linalg.eigvals(a, e)
        assert _distance(grid.eigenvalues[j, i], values) < 1e-8 * np.abs(values).max()


@pytest.mark.slow  # compiles the run loop; 99 members of 30 000 ticks
def test_the_compiled_batch_over_the_gain_grid_agrees_in_sign(truss, tmp_path: Path) -> None:
    grid = truss.map()
    pairs = [(g1, g2) for g2 in grid.g2 for g1 in grid.g1]
    batch = ", ".join(f'["{a:g} N*s/m", "{b:g} N*s/m"]' for a, b in pairs)
    text = ACTIVE.read_text()
    for old, new in (
        ('gains = ["-5 N*s/m", "10 N*s/m"]', f"gains = [{batch}]"),
        ('dt = "0.5 ms"', 'dt = "2 ms"'),  # the loop is discretised exactly
        ('duration = "20 s"', 'duration = "60 s"'),
        ('pulse_duration = "2 ms"', 'pulse_duration = "10 ms"'),
    ):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "grid.toml"
    path.write_text(text)
    result = run_virtual(load_test(path).method)
    assert result.batch == len(pairs)
    v = np.nan_to_num(result["velocity_w1"], nan=np.inf)  # a member that overflowed
    n = v.shape[1]
    rms = [
        np.sqrt(np.mean(v[:, a:b] ** 2, axis=1))
        for a, b in ((n // 2, 3 * n // 4), (3 * n // 4, n))
    ]
    growth = np.nan_to_num(np.log(rms[1]) - np.log(rms[0]), nan=1.0)
    max_real = grid.max_real.ravel()
    decided = np.abs(max_real) >= 0.02
    assert decided.sum() >= 0.9 * decided.size
    assert np.all(np.sign(growth[decided]) == np.sign(max_real[decided]))
