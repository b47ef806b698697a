"""Absorber tuning (002 §3.2 Eq. 4–5, Den Hartog, Warburton) and the passive tuning of
the stand-in truss."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import minimize

from hybridlab.control.absorbers import (
    den_hartog,
    den_hartog_fixed_points,
    equal_tuning,
    mdof_tuning,
    placement_by_frf,
    placement_by_modal_amplitude,
    warburton,
)
from hybridlab.methods.proof_mass_control import load_truss
from hybridlab.structures.frequency_response import inertance
from hybridlab.structures.modal import eigen

EXAMPLES = Path(__file__).parents[2] / "examples"


def _two_dof(mu: float, f: float, zeta: float):
    """Primary (m = 1, ω = 1, undamped) with an absorber (μ, f ω, ζ = c/(2 m_a ω_a))."""
    m = np.diag([1.0, mu])
    ka, ca = mu * f**2, 2.0 * zeta * mu * f
    k = np.array([[1.0 + ka, -ka], [-ka, ka]])
    c = np.array([[ca, -ca], [-ca, ca]])
    return m, c, k


def _amplification(mu: float, f: float, zeta: float, g: np.ndarray) -> np.ndarray:
    """|x₁ / x_st| for a harmonic force on the primary mass, at ω/ω₁ = g."""
    m, c, k = _two_dof(mu, f, zeta)
    h = np.array([np.linalg.solve(k - w**2 * m + 1j * w * c, [1.0, 0.0])[0] for w in g])
    return np.abs(h)


def test_den_hartog_at_five_percent_and_its_equal_fixed_points() -> None:
    t = den_hartog(0.05)
    assert t.frequency_ratio == pytest.approx(0.952381, abs=5e-7)
    assert t.damping_ratio == pytest.approx(0.133631, abs=5e-7)
    g, height = den_hartog_fixed_points(0.05)
    assert height == pytest.approx(math.sqrt(41.0), rel=1e-12)
    assert height == pytest.approx(6.4031, abs=5e-5)
    for zeta in (0.0, 0.05, t.damping_ratio, 0.4, 5.0):  # the curves all pass the points
        np.testing.assert_allclose(
            _amplification(0.05, t.frequency_ratio, zeta, g), math.sqrt(41.0), rtol=1e-9
        )
    # at the optimal damping the curve peaks (nearly) at the fixed points
    grid = np.linspace(0.8, 1.2, 20001)
    peak = _amplification(0.05, t.frequency_ratio, t.damping_ratio, grid).max()
    assert math.sqrt(41.0) <= peak < 1.01 * math.sqrt(41.0)
    assert equal_tuning() == (1.0, 0.0)


def test_warburton_values_at_five_percent() -> None:
    expected = {
        "harmonic_base": (0.940401, 0.135333),
        "random_force": (0.964212, 0.109772),
        "random_base": (0.940401, 0.109806),
    }
    for excitation, (f, zeta) in expected.items():
        t = warburton(0.05, excitation)
        assert t.frequency_ratio == pytest.approx(f, abs=5e-7)
        assert t.damping_ratio == pytest.approx(zeta, abs=5e-7)


def _mean_square(mu: float, f: float, zeta: float, base: bool) -> float:
    """E[x₁²] of the primary displacement under unit white noise (force, or base
    acceleration in relative coordinates), from the Lyapunov equation."""
    m, c, k = _two_dof(mu, f, zeta)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    load = -np.ones(2) if base else np.array([1.0, 0.0])
    b = np.concatenate([np.zeros(2), np.linalg.solve(m, m @ load if base else load)])
    p = scipy.linalg.solve_continuous_lyapunov(a, -np.outer(b, b))
    return float(p[0, 0])


@pytest.mark.parametrize("excitation", ["random_force", "random_base"])
def test_warburton_random_cases_minimise_the_mean_square(excitation: str) -> None:
    mu = 0.05
    base = excitation == "random_base"
    closed = warburton(mu, excitation)
    best = minimize(
        lambda x: _mean_square(mu, x[0], x[1], base),
        x0=[1.0, 0.1],
        method="Nelder-Mead",
        options={"xatol": 1e-11, "fatol": 1e-16, "maxiter": 20000},
    )
    assert best.x[0] == pytest.approx(closed.frequency_ratio, abs=1e-6)
    assert best.x[1] == pytest.approx(closed.damping_ratio, abs=1e-6)


def test_eq_5_is_den_hartog_on_the_mode_with_the_housing() -> None:
    f_i, phi, m_a = 20.0, 0.3, 0.225
    t = mdof_tuning(f_i, phi, m_a, 0.0)
    dh = den_hartog(m_a * phi**2)
    assert t.frequency == pytest.approx(f_i * dh.frequency_ratio, rel=1e-12)
    zeta = t.damping / (2 * m_a * 2 * math.pi * t.frequency)
    assert zeta == pytest.approx(dh.damping_ratio, rel=1e-12)
    # with a housing: Den Hartog on modal mass 1/φ² + m_t at the lowered frequency
    m_t = 0.5
    t = mdof_tuning(f_i, phi, m_a, m_t)
    modal = 1 / phi**2 + m_t
    dh = den_hartog(m_a / modal)
    f_housing = f_i / math.sqrt(m_t * phi**2 + 1)
    assert t.frequency == pytest.approx(f_housing * dh.frequency_ratio, rel=1e-12)
    zeta = t.damping / (2 * m_a * 2 * math.pi * t.frequency)
    assert zeta == pytest.approx(dh.damping_ratio, rel=1e-12)


def _band_peaks(path: Path, f4: float) -> tuple[float, float]:
    truss = load_truss(path)
    m = truss.model
    node8, node1 = m.dof_names.index("w8"), m.dof_names.index("w1")
    force = np.zeros(m.n_dof)
    force[node8] = 1.0
    f = np.linspace(0.8 * f4, 1.2 * f4, 8001)
    a = np.abs(inertance(m.mass, m.damping, m.stiffness, force, f))
    return float(a[:, node8].max()), float(a[:, node1].max())


def test_passive_tuning_to_mode_4_lowers_the_peak_inertance_by_40_percent() -> None:
    truss = load_truss(EXAMPLES / "truss_passive_absorber.toml")
    f4 = eigen(truss.structure)[0][3]
    tuned = _band_peaks(EXAMPLES / "truss_passive_absorber.toml", f4)
    inactive = _band_peaks(EXAMPLES / "truss_standin.toml", f4)
    assert tuned[0] <= 0.6 * inactive[0]  # point inertance at node 8
    assert tuned[1] <= 0.6 * inactive[1]  # transfer inertance from node 8 to node 1


def test_placement_by_modal_amplitude_and_by_frf() -> None:
    truss = load_truss(EXAMPLES / "truss_passive_absorber.toml")
    s = truss.structure
    frequencies, modes = eigen(s)
    amplitude = placement_by_modal_amplitude(modes, np.arange(s.n_dof), 3)
    np.testing.assert_allclose(amplitude, np.abs(modes[:, 3]), rtol=0)
    band = np.linspace(0.8 * frequencies[3], 1.2 * frequencies[3], 801)
    candidates = [s.dof_index("w8"), s.dof_index("w1")]
    peaks = placement_by_frf(s, truss.actuator, candidates, 0, 0, band)
    for j, peak in zip(candidates, peaks, strict=True):
        model = truss.actuator.coupled(s, j)
        force = np.zeros(model.n_dof)
        force[0] = 1.0
        direct = np.abs(inertance(model.mass, model.damping, model.stiffness, force, band))
        assert peak == pytest.approx(direct[:, 0].max(), rel=1e-12)
