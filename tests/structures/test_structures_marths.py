"""The maRTHS frame, its partition and the bay's model against the stated numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from hybridlab.structures.marths import bay_model, benchmark_folder, ideal_bay, reference_frame

INCH4 = 0.0254**4


@pytest.fixture(scope="module")
def frame():
    if not (benchmark_folder() / "K_matrix.csv").is_file():
        pytest.skip(f"the maRTHS benchmark folder {benchmark_folder()} is absent")
    return reference_frame()


def test_the_frame_is_the_benchmarks(frame) -> None:
    m, k = frame.mass, frame.stiffness
    assert np.count_nonzero(np.diag(m)) == 15
    assert m[26, 26] == pytest.approx(7680.90, abs=0.01)
    assert m[25, 25] == pytest.approx(11496.0, abs=0.1)
    assert m[12, 12] == pytest.approx(11465.7, abs=0.1)
    assert k[26, 26] == pytest.approx(2.75654e8, rel=1e-5)
    assert k[26, 20] == pytest.approx(1.1546e7, rel=1e-4)
    assert k[20, 20] == pytest.approx(8.9629e6, rel=1e-4)
    np.testing.assert_array_equal(np.flatnonzero(frame.influence), [12, 25, 26])


def test_the_first_two_modes_and_the_rayleigh_damping(frame) -> None:
    m, k = frame.mass, frame.stiffness
    d = np.flatnonzero(np.diag(m))  # condense the massless rotations statically
    o = np.setdiff1d(np.arange(29), d)
    kc = k[np.ix_(d, d)] - k[np.ix_(d, o)] @ np.linalg.solve(k[np.ix_(o, o)], k[np.ix_(o, d)])
    f = np.sqrt(scipy.linalg.eigh(kc, m[np.ix_(d, d)], eigvals_only=True)) / (2 * math.pi)
    assert f[0] == pytest.approx(2.29, abs=0.01)
    assert f[1] == pytest.approx(12.75, abs=0.01)
    a = 0.1 * 13.493 * 165.125 / (13.493 + 165.125)
    b = 0.1 / (13.493 + 165.125)
    assert a == pytest.approx(1.24737, rel=1e-5) and b == pytest.approx(5.59854e-4, rel=1e-5)
    np.testing.assert_allclose(frame.damping, a * m + b * k, rtol=1e-12, atol=1e-6)


def test_the_ideal_bay_and_the_numerical_substructure(frame) -> None:
    mp, cp, kp = ideal_bay()
    np.testing.assert_allclose(
        kp,
        [[4.9158e6, -1.5608e6, -1.5608e6], [-1.5608e6, 1.25905e6, -1.3398e5],
         [-1.5608e6, -1.3398e5, 1.25905e6]],
        rtol=1e-4,
    )  # fmt: skip
    w = np.sqrt(scipy.linalg.eigh(kp, mp, eigvals_only=True))
    assert (w[0], w[2]) == pytest.approx((24.54, 279.24), abs=0.01)
    for wi in (w[0], w[2]):  # 5 % at the first and third frequencies
        phi = scipy.linalg.eigh(kp, mp)[1][:, list(w).index(wi)]
        ratio = phi @ cp @ phi / (2 * wi * (phi @ mp @ phi))
        assert ratio == pytest.approx(0.05, rel=1e-9)
    idx = np.ix_([26, 28, 20], [26, 28, 20])
    np.testing.assert_allclose(frame.stiffness[idx] - frame.numerical_stiffness[idx], kp)
    np.testing.assert_allclose(frame.damping[idx] - frame.numerical_damping[idx], cp)
    removed = frame.mass - frame.numerical_mass
    assert removed[26, 26] == pytest.approx(902.527, rel=1e-12)
    assert np.count_nonzero(removed) == 1


def test_the_bays_own_model() -> None:
    bay = bay_model()
    e, lc, ic = 200e9, 0.64135, 0.7 * 2.52 * INCH4
    assert bay.stiffness[0, 0] == pytest.approx(24 * e * ic / lc**3, rel=1e-12)
    assert bay.stiffness[0, 0] == pytest.approx(1.33595e7, rel=1e-5)
    assert bay.stiffness[1, 1] == pytest.approx(1.35824e6, rel=1e-5)
    np.testing.assert_allclose(bay.condensation[0], [-0.9484, -0.1959], atol=1e-4)
    w2, phi = scipy.linalg.eigh(bay.stiffness, bay.mass)
    modal = phi.T @ bay.damping @ phi
    np.testing.assert_allclose(np.diag(modal), 0.1 * np.sqrt(w2), rtol=1e-9)
    np.testing.assert_allclose(modal - np.diag(np.diag(modal)), 0.0, atol=1e-9 * modal.max())
    # the condensed rotations carry no static moment: K5 q has zeros in the inner rows
    q = np.concatenate(([0.003, 0.01], bay.condensation @ [0.003, 0.01]))
    np.testing.assert_allclose((bay.stiffness @ q)[2:], 0.0, atol=1e-6)
