"""Nonlinear substructure integrators: linear limits, KR-α's spectrum, stability, order.

Independent references written here from the equations: the generalized-α amplification
matrix (Chung & Hulbert 1993), CR's hardening limit ``Ω₀ = 2/√(δ − 1)`` and central
difference's ``ω_max h = 2``, the three-term central-difference recurrence with a bilinear
spring coded in this file, and the package's linear one-step maps (written separately
from the compiled nonlinear kernels).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import load_test
from hybridlab.devices.hysteretic import Bilinear, BoucWen
from hybridlab.errors import ConfigError
from hybridlab.integrators import make_integrator, simulate
from hybridlab.integrators.nonlinear import (
    ENERGIES,
    NonlinearIntegrator,
    one_step_map,
    stability_limit,
)
from hybridlab.structures.nonlinear import Linear, NonlinearStructure, nonlinear_shear_building

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE = EXAMPLES / "nonlinear_shear_building_elcentro.toml"


def sdof(law: Linear | Bilinear | BoucWen, mass: float = 1.0, c: float = 0.0):
    return NonlinearStructure(np.array([[mass]]), np.array([[c]]), ((0, -1),), (law,))


def building(laws: list, zeta: float = 0.02) -> NonlinearStructure:
    return nonlinear_shear_building([2.0e5] * len(laws), laws, zeta, device_stories=[1])


def pulse(dt: float, duration: float = 4.0) -> np.ndarray:
    t = np.arange(round(duration / dt) + 1) * dt
    return 4.0 * np.sin(2 * np.pi * 1.3 * t) * np.exp(-((t - 1.0) ** 2))


# ---------------------------------------------------------------------- linear limits


@pytest.mark.parametrize(
    ("scheme", "linear"), [("cr", "cr"), ("central-difference", "central-difference")]
)
def test_with_linear_elements_each_explicit_scheme_is_the_linear_one_step_map(
    scheme: str, linear: str
) -> None:
    s = building([Linear(k) for k in (3e8, 2.5e8, 2e8, 1.5e8)])
    dt = 4e-3
    ag = pulse(dt)
    f = np.random.default_rng(1).normal(0.0, 1e5, size=(ag.size - 1, 1))
    x, v, _, _ = NonlinearIntegrator(s, dt, scheme).simulate(ag, f)
    xl, vl, _ = simulate(make_integrator(linear, s.linearised(), dt), ag, f)
    peak = np.abs(xl).max()
    assert np.abs(x - xl[0]).max() < 1e-10 * peak
    assert np.abs(v - vl[0]).max() < 1e-10 * np.abs(vl).max()


def test_a_general_mdof_with_a_brace_across_two_floors_is_its_assembled_linear_map() -> None:
    """Elements ground–1, 1–2, 2–3 and a brace 1–3 (0-based pairs), assembled here by hand."""
    k01, k12, k23, k13 = 3e8, 2e8, 1e8, 5e7
    stiffness = np.array(
        [[k01 + k12 + k13, -k12, -k13], [-k12, k12 + k23, -k23], [-k13, -k23, k23 + k13]]
    )
    mass = np.diag([2e5, 1.5e5, 1e5])
    damping = 1e-3 * stiffness
    s = NonlinearStructure(
        mass, damping, ((0, -1), (1, 0), (2, 1), (2, 0)),
        (Linear(k01), Linear(k12), Linear(k23), Linear(k13)),
    )  # fmt: skip
    np.testing.assert_allclose(s.stiffness, stiffness, rtol=1e-15)
    dt = 2e-3
    ag = pulse(dt)
    x, _, _, _ = NonlinearIntegrator(s, dt, "cr").simulate(ag)
    xl, _, _ = simulate(make_integrator("cr", s.linearised(), dt), ag)
    assert np.abs(x - xl[0]).max() < 1e-10 * np.abs(xl).max()


def test_implicit_newmark_with_linear_elements_is_newmark_with_a_zero_residual() -> None:
    s = building([Linear(k) for k in (3e8, 2.5e8, 2e8)])
    dt = 5e-3
    ag = pulse(dt)
    x, _, _, residual = NonlinearIntegrator(s, dt, "newmark", newton_iterations=1).simulate(ag)
    xl, _, _ = simulate(make_integrator("newmark", s.linearised(), dt), ag)
    assert np.abs(x - xl[0]).max() < 1e-10 * np.abs(xl).max()
    assert residual.max() < 1e-6 * 2e5 * np.abs(ag).max()  # N, against the inertia scale


def test_central_difference_is_explicit_newmark_and_the_three_term_recurrence() -> None:
    """Bilinear SDOF against ``(m/h² + c/2h) x⁺ = p − R(x) + 2m x/h² − (m/h² − c/2h) x⁻``
    with its own bilinear spring (elastic predictor, returned to the bounds)."""
    m, k, xy, a, c = 1000.0, 4.0e5, 0.004, 0.1, 400.0
    dt = 2e-3
    ag = pulse(dt, 3.0)
    x, _, _, _ = NonlinearIntegrator(
        sdof(Bilinear(k, xy, a), m, c), dt, "central-difference"
    ).simulate(ag)
    xn, _, _, _ = NonlinearIntegrator(
        sdof(Bilinear(k, xy, a), m, c), dt, "explicit-newmark"
    ).simulate(ag)
    np.testing.assert_array_equal(x, xn)

    def spring(u: float, state: list[float]) -> float:
        trial = state[1] + k * (u - state[0])
        bound = (1 - a) * k * xy
        force = min(max(trial, a * k * u - bound), a * k * u + bound)
        state[:] = [u, force]
        return force

    state = [0.0, 0.0]
    ref = np.zeros(ag.size)
    a0 = -ag[0]
    prev = ref[0] - 0.0 * dt + 0.5 * dt * dt * a0  # x_{−1} with v₀ = 0
    lhs = m / dt**2 + c / (2 * dt)
    for i in range(ag.size - 1):
        r = spring(ref[i], state)
        nxt = (-m * ag[i] - r + 2 * m * ref[i] / dt**2 - (m / dt**2 - c / (2 * dt)) * prev) / lhs
        prev, ref[i + 1] = ref[i], nxt
    assert np.abs(ref).max() > 3 * xy  # it yields
    assert np.abs(x[:, 0] - ref).max() < 1e-9 * np.abs(ref).max()


# ---------------------------------------------------------------------- KR-α's spectrum


def generalized_alpha_map(omega: float, h: float, rho: float) -> np.ndarray:
    """Chung & Hulbert's (1993) amplification of ``(x, v, a)`` for ``ẍ + ω² x = 0``."""
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma, beta = 0.5 - am + af, 0.25 * (1 - am + af) ** 2
    out = np.empty((3, 3))
    for col in range(3):
        x0, v0, a0 = np.eye(3)[col]
        a1 = -(am * a0 + omega**2 * (x0 + (1 - af) * (h * v0 + h * h * (0.5 - beta) * a0))) / (
            (1 - am) + omega**2 * (1 - af) * beta * h * h
        )
        x1 = x0 + h * v0 + h * h * ((0.5 - beta) * a0 + beta * a1)
        v1 = v0 + h * ((1 - gamma) * a0 + gamma * a1)
        out[:, col] = (x1, v1, a1)
    return out


def principal_damping(matrix: np.ndarray) -> tuple[float, float]:
    """``(ξ̄, Ω̄)`` of the complex pair ``λ = e^{(−ξ̄ ± i) Ω̄}`` of a one-step map."""
    eig = np.linalg.eigvals(matrix)
    lam = eig[np.argmax(np.abs(eig.imag))]
    phase = abs(np.angle(lam))
    return -math.log(abs(lam)) / phase, phase


@pytest.mark.parametrize("rho", [1.0, 0.9, 0.6, 0.3])
def test_kr_alpha_numerical_damping_is_that_of_the_generalized_alpha_method(rho: float) -> None:
    omega = 2 * np.pi
    for big_omega in (0.05, 0.3, 1.0, 2.0, 3.0):
        h = big_omega / omega
        kr = one_step_map(
            NonlinearIntegrator(sdof(Linear(omega**2)), h, "kr-alpha", rho_infinity=rho)
        )
        xi, period = principal_damping(kr)
        xi_ref, period_ref = principal_damping(generalized_alpha_map(omega, h, rho))
        assert abs(xi - xi_ref) < 1e-6
        assert abs(period - period_ref) < 1e-6 * period_ref
    # towards infinite frequency the spectral radius tends to ρ∞ (a defective root there,
    # so its computed modulus is blurred to ~1e-3 at Ω = 1e4)
    h = 1e4 / omega
    kr = one_step_map(
        NonlinearIntegrator(sdof(Linear(omega**2)), h, "kr-alpha", rho_infinity=rho, guard=False)
    )
    radius = np.max(np.abs(np.linalg.eigvals(kr)))
    ref = np.max(np.abs(np.linalg.eigvals(generalized_alpha_map(omega, h, rho))))
    assert abs(radius - ref) < 1e-6
    assert abs(radius - rho) < 5e-3


def test_kr_alpha_without_dissipation_has_none_and_with_it_damps_high_modes_more() -> None:
    omega = 2 * np.pi
    xi = {}
    for rho in (1.0, 0.5):
        kr = NonlinearIntegrator(sdof(Linear(omega**2)), 1.0 / omega, "kr-alpha", rho_infinity=rho)
        xi[rho] = principal_damping(one_step_map(kr))[0]
    assert abs(xi[1.0]) < 1e-12
    assert xi[0.5] > 0.01


# ---------------------------------------------------------------------- stability


@pytest.mark.parametrize("delta", [1.5, 2.0, 5.0])
def test_cr_hardening_limit_is_two_over_root_delta_minus_one(delta: float) -> None:
    """Gains on k₀ = 1, true stiffness δ k₀: stable iff ``Ω₀ ≤ 2/√(δ − 1)`` (undamped)."""
    s = sdof(Linear(delta))
    cr = NonlinearIntegrator(s, 0.1, "cr", gain_stiffness=np.array([[1.0]]), guard=False)
    assert stability_limit(cr) == pytest.approx(2.0 / math.sqrt(delta - 1.0), rel=1e-6)


def test_kr_alpha_hardening_without_dissipation_has_crs_limit_and_with_it_a_weak_growth() -> None:
    s = sdof(Linear(2.0))
    k0 = np.array([[1.0]])
    kr = NonlinearIntegrator(s, 0.1, "kr-alpha", gain_stiffness=k0, guard=False)
    assert stability_limit(kr) == pytest.approx(2.0, rel=1e-5)  # 2/√(δ − 1), δ = 2 (a double root)
    for big_omega, low, high in ((0.2, 1e-5, 1e-4), (0.5, 1e-3, 4e-3)):
        weak = NonlinearIntegrator(
            s, big_omega, "kr-alpha", rho_infinity=0.8, gain_stiffness=k0, guard=False
        )
        assert low < weak.spectral_radius() - 1.0 < high


@pytest.mark.parametrize("scheme", ["cr", "kr-alpha"])
def test_model_based_schemes_are_unconditionally_stable_when_softening(scheme: str) -> None:
    s = sdof(Linear(0.3))  # tangent 0.3 k₀
    for big_omega in (0.5, 5.0, 50.0):
        integ = NonlinearIntegrator(
            s, big_omega, scheme, gain_stiffness=np.array([[1.0]]), rho_infinity=0.8, guard=False
        )
        assert integ.spectral_radius() <= 1.0 + 1e-9


def test_central_difference_limit_and_the_guard_that_names_it() -> None:
    s = building([Linear(k) for k in (3e8, 2.5e8, 2e8, 1.5e8)], zeta=0.0)
    w2 = np.linalg.eigvals(np.linalg.solve(s.mass, s.stiffness)).real
    limit = 2.0 / math.sqrt(w2.max())
    ok = NonlinearIntegrator(s, 0.999 * limit, "central-difference")
    assert stability_limit(ok) == pytest.approx(limit, rel=1e-6)
    with pytest.raises(ConfigError) as err:
        NonlinearIntegrator(s, 1.01 * limit, "explicit-newmark")
    text = str(err.value)
    assert "run.dt" in text and f"{limit:.4g}" in text and "initial stiffness" in text
    NonlinearIntegrator(s, 100 * limit, "cr")  # no limit for the linear initial stiffness
    NonlinearIntegrator(s, 100 * limit, "kr-alpha", rho_infinity=0.7)
    NonlinearIntegrator(s, 100 * limit, "hht", hht_alpha=-0.1)


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"rho_infinity": 1.5}, "rho_infinity"),
        ({"hht_alpha": 0.2}, "hht_alpha"),
        ({"newton_iterations": 0}, "newton_iterations"),
    ],
)
def test_bad_options_are_refused_by_name(options: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        NonlinearIntegrator(sdof(Linear(1.0)), 0.01, "hht", **options)


# ---------------------------------------------------------------------- Newton residual


def test_hht_residual_shows_an_unconverged_step_and_falls_with_iterations() -> None:
    s = building([Bilinear(k, 0.008, 0.05) for k in (3e8, 2.5e8, 2e8)])
    dt = 5e-3
    ag = 2.5 * pulse(dt)
    peaks = []
    for iterations in (1, 2, 3):
        integ = NonlinearIntegrator(s, dt, "hht", hht_alpha=-0.05, newton_iterations=iterations)
        x, _, _, residual = integ.simulate(ag)
        peaks.append(residual.max())
    assert np.abs(x).max() > 3 * 0.008  # the stories yield
    assert peaks[0] > 1e3  # N: one iteration leaves a visible residual
    assert all(b < 0.6 * a for a, b in itertools.pairwise(peaks))


# ---------------------------------------------------------------------- convergence


def _example(duration: str = "6 s"):
    test = load_test(EXAMPLE, {"run": {"duration": duration}}).method
    member = test.members[0] if hasattr(test, "members") else test
    return member.numerical.structure, member.excitation[0], member.dt


@pytest.mark.records
@pytest.mark.slow
@pytest.mark.parametrize(
    ("scheme", "order"), [("cr", 1), ("kr-alpha", 1), ("central-difference", 2)]
)
def test_each_explicit_scheme_converges_at_its_stated_order_on_the_example(
    records_dir: Path, scheme: str, order: int
) -> None:
    """Top-floor RMS error at dt, dt/2, dt/4 against dt/64 (the record linear between
    samples). The model-based schemes hold the load and the stiffness of ``t_k`` in their
    velocity update: first order under a varying load on a yielding structure (measured
    1.3–1.8); central difference second order."""
    structure, ag, dt = _example()
    t = np.arange(ag.size) * dt

    def top(r: int) -> np.ndarray:
        fine = np.interp(np.arange((ag.size - 1) * r + 1) * dt / r, t, ag)
        x, _, _, _ = NonlinearIntegrator(structure, dt / r, scheme, rho_infinity=0.9).simulate(
            fine
        )
        return x[::r, -1]

    ref = top(64)
    errors = [np.sqrt(np.mean((top(r) - ref) ** 2)) for r in (1, 2, 4)]
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > order - 0.25), rates
    assert errors[0] < 1e-3 * np.sqrt(np.mean(ref**2))  # and small at the example's dt


def test_model_based_velocity_is_the_backward_difference_of_displacement() -> None:
    """CR's two updates give ``x_{k+1} = x_k + h v_{k+1}``: its velocity is the backward
    difference of its displacement, first order whatever the load. The
    displacement of a yielding building under a smooth pulse is still second order."""
    laws = [BoucWen(4.0e7, 0.008, 0.05) for _ in range(4)]
    structure = building(laws)
    dt = 0.004

    def run(r: int) -> tuple[np.ndarray, np.ndarray]:
        x, v, _, _ = NonlinearIntegrator(structure, dt / r, "cr").simulate(pulse(dt / r, 6.0))
        return x, v

    x, v = run(1)
    np.testing.assert_allclose(v[1:], np.diff(x, axis=0) / dt, rtol=1e-9, atol=1e-12)
    assert np.abs(x).max() > 3 * 0.008  # the stories yield
    fine = run(64)
    runs = {r: run(r) for r in (1, 2, 4)}

    def error(r: int, which: int) -> float:
        return float(np.sqrt(np.mean((runs[r][which][::r, -1] - fine[which][::64, -1]) ** 2)))

    ex = [error(r, 0) for r in (1, 2, 4)]
    ev = [error(r, 1) for r in (1, 2, 4)]
    x_rates = np.log2(np.array(ex[:-1]) / np.array(ex[1:]))
    v_rates = np.log2(np.array(ev[:-1]) / np.array(ev[1:]))
    assert np.all(x_rates > 1.8), x_rates
    assert np.all(np.abs(v_rates - 1.0) < 0.2), v_rates


# ---------------------------------------------------------------------- energy


@pytest.mark.parametrize("scheme", ["cr", "kr-alpha", "central-difference", "hht"])
def test_energy_balance_of_a_yielding_building_closes(scheme: str) -> None:
    s = building([BoucWen(k, 0.008, 0.05) for k in (3e8, 2.5e8, 2e8)])
    dt = 2e-3
    _, v, energy, _ = NonlinearIntegrator(s, dt, scheme, rho_infinity=1.0).simulate(
        2.5 * pulse(dt)
    )
    e = dict(zip(ENERGIES, energy.T, strict=True))
    peak = np.abs(e["input"]).max()
    assert e["hysteretic"][-1] > 0.2 * e["input"][-1]  # yielding dissipates
    assert np.abs(e["balance_error"]).max() < 5e-3 * peak
    # the books are the independent sums: kinetic energy from the velocities
    kinetic = 0.5 * np.einsum("ki,ij,kj->k", v, s.mass, v)
    np.testing.assert_allclose(e["kinetic"], kinetic, rtol=1e-12, atol=1e-9 * peak)
