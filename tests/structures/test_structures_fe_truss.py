"""The stand-in truss of examples/truss_standin.toml: modes, Guyan reduction, point
masses and the modal damping of 002 Eq. (1)."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.linalg

from hybridlab.cli import main
from hybridlab.structures.damping import modal_damping
from hybridlab.structures.fe import Section, ladder
from hybridlab.structures.modal import eigen
from hybridlab.structures.reduction import guyan, modal_reduction, point_mass_frequencies
from hybridlab.units import parse_quantity

EXAMPLE = Path(__file__).parents[2] / "examples" / "truss_standin.toml"
TUBE = Section.tube(0.025, 0.023, 70e9, 0.33, 2700.0)


def _independent_frequencies(path: Path) -> np.ndarray:
    """Plain-numpy assembly of the file's truss (Logan's grid element, bending rotation
    about the element normal, not the slope), all 48 DOFs, then the clamps removed."""
    cfg = tomllib.loads(path.read_text())["structure"]
    sec = cfg["sections"]["tube"]
    q = {
        k: parse_quantity(v, kind, k)
        for k, v, kind in [
            ("D", sec["outer_diameter"], "length"),
            ("d", sec["inner_diameter"], "length"),
            ("E", sec["youngs_modulus"], "pressure"),
            ("rho", sec["density"], "density"),
        ]
    }
    nu = sec["poisson_ratio"]
    area = math.pi / 4 * (q["D"] ** 2 - q["d"] ** 2)
    inertia = math.pi / 64 * (q["D"] ** 4 - q["d"] ** 4)
    polar = 2 * inertia
    ei, gj = q["E"] * inertia, q["E"] / (2 * (1 + nu)) * polar
    xy = [
        [parse_quantity(c, "length", "x") for c in cfg["nodes"][str(i + 1)]]
        for i in range(len(cfg["nodes"]))
    ]
    n = len(xy)
    big_k = np.zeros((3 * n, 3 * n))
    big_m = np.zeros((3 * n, 3 * n))
    for i in range(len(cfg["elements"])):
        a, b, _ = cfg["elements"][str(i + 1)]
        (xa, ya), (xb, yb) = xy[a - 1], xy[b - 1]
        el = math.hypot(xb - xa, yb - ya)
        cos, sin = (xb - xa) / el, (yb - ya) / el
        # local (w, twist, θ_n) with θ_n = −sin θx + cos θy the rotation about the normal
        t3 = np.array([[1, 0, 0], [0, cos, sin], [0, -sin, cos]])
        t = np.kron(np.eye(2), t3)
        kl = np.zeros((6, 6))
        ml = np.zeros((6, 6))
        bend = [0, 2, 3, 5]
        kb = (
            ei
            / el**3
            * np.array(
                [
                    [12, -6 * el, -12, -6 * el],
                    [-6 * el, 4 * el**2, 6 * el, 2 * el**2],
                    [-12, 6 * el, 12, 6 * el],
                    [-6 * el, 2 * el**2, 6 * el, 4 * el**2],
                ]
            )
        )
        mb = (
            q["rho"]
            * area
            * el
            / 420
            * np.array(
                [
                    [156, -22 * el, 54, 13 * el],
                    [-22 * el, 4 * el**2, -13 * el, -3 * el**2],
                    [54, -13 * el, 156, 22 * el],
                    [13 * el, -3 * el**2, 22 * el, 4 * el**2],
                ]
            )
        )
        for r in range(4):
            for c in range(4):
                kl[bend[r], bend[c]] = kb[r, c]
                ml[bend[r], bend[c]] = mb[r, c]
        kl[1, 1] = kl[4, 4] = gj / el
        kl[1, 4] = kl[4, 1] = -gj / el
        ml[1, 1] = ml[4, 4] = q["rho"] * polar * el / 3
        ml[1, 4] = ml[4, 1] = q["rho"] * polar * el / 6
        dofs = [
            3 * (a - 1),
            3 * (a - 1) + 1,
            3 * (a - 1) + 2,
            3 * (b - 1),
            3 * (b - 1) + 1,
            3 * (b - 1) + 2,
        ]
        for r in range(6):
            for c in range(6):
                big_k[dofs[r], dofs[c]] += (t.T @ kl @ t)[r, c]
                big_m[dofs[r], dofs[c]] += (t.T @ ml @ t)[r, c]
    joint = parse_quantity(cfg["joint_mass"], "mass", "joint_mass")
    for i in range(n):
        big_m[3 * i, 3 * i] += joint
    free = [d for d in range(3 * n) if d // 3 + 1 not in cfg["clamped"]]
    values = scipy.linalg.eigvalsh(big_k[np.ix_(free, free)], big_m[np.ix_(free, free)])
    return np.sqrt(values[:14]) / (2 * math.pi)


def test_modes_json_prints_the_14_lowest_frequencies_of_an_independent_model(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "modes.h5"
    assert main(["modes", str(EXAMPLE), "--json", "-o", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["n_dof"] == 42
    assert printed["total_mass_kg"] == pytest.approx(7.335, abs=1e-5)
    f = np.array(printed["frequencies_hz"])
    assert f.shape == (14,)
    np.testing.assert_allclose(f, _independent_frequencies(EXAMPLE), rtol=1e-9)
    with h5py.File(out) as h5:
        np.testing.assert_allclose(h5["frequencies"][()], f, rtol=1e-12)
        assert h5["modes"].shape == (42, 14)
    assert main(["modes", str(EXAMPLE), "--reduced", "--json"]) == 0
    reduced = np.array(json.loads(capsys.readouterr().out)["frequencies_hz"])
    assert np.all(reduced >= f * (1 - 1e-12))


def test_modes_refuses_a_structure_that_is_not_fe(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(EXAMPLE.read_text().replace('youngs_modulus = "70 GPa"', "youngs_modulus = 70"))
    assert main(["modes", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "structure.sections.tube.youngs_modulus" in err and "Traceback" not in err


def _standin(lumped: bool = False):
    return ladder(8, 0.5, 0.5, TUBE, joint_mass=0.255502, lumped=lumped)


def test_guyan_is_at_or_above_the_full_model_within_half_a_percent() -> None:
    model = _standin()
    k, m = model.matrices()
    full = eigen(m, k)[0][:14]
    r = guyan(k, m, model.translation_dofs)
    reduced, _ = eigen(r.mass, r.stiffness)
    assert reduced.size == 14
    assert np.all(reduced >= full * (1 - 1e-12))
    assert np.all(reduced <= full * 1.005)


def test_guyan_is_exact_when_the_rotations_carry_no_mass() -> None:
    model = _standin(lumped=True)
    k, m = model.matrices()
    # the full problem's finite eigenvalues, from K⁻¹M (M singular): 1/ω²
    inverse = scipy.linalg.eigvalsh(m, k)
    finite = np.sort(1.0 / inverse[inverse > 1e-12 * inverse.max()])
    r = guyan(k, m, model.translation_dofs)
    values = scipy.linalg.eigvalsh(r.stiffness, r.mass)
    assert values.size == finite.size == 14
    np.testing.assert_allclose(values, finite, rtol=1e-10)


def test_modal_reduction_keeps_the_lowest_frequencies() -> None:
    k, m = _standin().matrices()
    full = eigen(m, k)[0][:6]
    r = modal_reduction(k, m, 6)
    np.testing.assert_allclose(np.sqrt(np.diag(r.stiffness)) / (2 * np.pi), full, rtol=1e-9)
    np.testing.assert_allclose(r.basis.T @ m @ r.basis, np.eye(6), atol=1e-10)


def test_a_point_mass_at_any_node_lowers_every_frequency_and_interlaces() -> None:
    model = _standin()
    k, m = model.matrices()
    r = guyan(k, m, model.translation_dofs)
    base, _ = eigen(r.mass, r.stiffness)
    swept = point_mass_frequencies(r.stiffness, r.mass, np.arange(14), 0.725)
    assert swept.shape == (14, 14)
    for j in range(14):  # one by one with scipy, a different path
        m_j = r.mass.copy()
        m_j[j, j] += 0.725
        alone = np.sqrt(scipy.linalg.eigvalsh(r.stiffness, m_j)) / (2 * np.pi)
        np.testing.assert_allclose(swept[j], alone, rtol=1e-10)
    assert np.all(swept <= base * (1 + 1e-12))
    assert np.all(swept[:, 1:] >= base[:-1] * (1 - 1e-12))


def test_eq_1_modal_damping_gives_the_ratios_and_frequencies() -> None:
    model = _standin()
    k, m = model.matrices()
    r = guyan(k, m, model.translation_dofs)
    zetas = np.linspace(0.005, 0.05, 14)
    d = modal_damping(r.mass, r.stiffness, zetas)
    assert np.max(np.abs(d - d.T)) <= 1e-14 * np.max(np.abs(d))
    # the damped eigenvalues λ = −ζω ± iω√(1−ζ²) of the first-order form
    n = 14
    a = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-np.linalg.solve(r.mass, r.stiffness), -np.linalg.solve(r.mass, d)],
        ]
    )
    lam = np.linalg.eigvals(a)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    omega = np.abs(lam)
    undamped = 2 * np.pi * eigen(r.mass, r.stiffness)[0]
    np.testing.assert_allclose(omega, undamped, rtol=1e-10)
    np.testing.assert_allclose(-lam.real / omega, zetas, rtol=1e-10)


def test_the_fe_structure_type_builds_the_reduced_damped_truss() -> None:
    from hybridlab.registry import Context

    config = tomllib.loads(EXAMPLE.read_text())
    config["structure"]["device_node"] = 8
    structure = Context(config, EXAMPLE.parent).build("structure")
    model = _standin()
    k, m = model.matrices()
    r = guyan(k, m, model.translation_dofs)
    np.testing.assert_allclose(structure.stiffness, r.stiffness, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(structure.mass, r.mass, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        structure.damping, modal_damping(r.mass, r.stiffness, 0.01), rtol=1e-7, atol=1e-9
    )
    assert structure.dof_names[7] == "w8" and structure.devices[7, 0] == 1.0
    assert np.all(structure.influence == 1.0)
