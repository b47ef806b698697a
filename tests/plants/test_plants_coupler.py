"""The experimental setups of multi-actuator tests: the maRTHS coupler and the rigid link.

Every expected value is written from the geometry here (the strokes as the definition
states them, marths.md "Coupler"), not from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybridlab.errors import ConfigError
from hybridlab.plants.coupler import (
    MARTHS_ANGLE,
    MARTHS_LEVER,
    RigidLinkSetup,
    TwoActuatorCoupler,
)

DV, A2 = 0.295394, math.radians(25.4633)
A1 = -A2


def strokes(x: float, theta: float) -> np.ndarray:
    """marths.md: xa_i = x + dv (cos(θ + α_i) − cos α_i) (m)."""
    return np.array([x + DV * (math.cos(theta + a) - math.cos(a)) for a in (A1, A2)])


def test_the_benchmark_geometry_is_the_definitions() -> None:
    assert MARTHS_LEVER == DV
    assert MARTHS_ANGLE == pytest.approx(A2, rel=1e-15)


@pytest.mark.parametrize(
    "x, theta", [(0.0, 0.0), (0.004, 0.01), (-0.02, 0.05), (0.01, -0.049), (0.03, 0.2)]
)
def test_forward_is_the_definitions_stroke(x: float, theta: float) -> None:
    coupler = TwoActuatorCoupler()
    np.testing.assert_allclose(coupler.forward([x, theta]), strokes(x, theta), rtol=0, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-0.05, 0.05, allow_nan=False), theta=st.floats(-0.05, 0.05, allow_nan=False))
def test_the_exact_inverse_returns_x_and_theta_to_1e_12(x: float, theta: float) -> None:
    back = TwoActuatorCoupler(inverse="exact").inverse(strokes(x, theta))
    assert abs(back[0] - x) < 1e-12
    assert abs(back[1] - theta) < 1e-12


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-0.05, 0.05, allow_nan=False), theta=st.floats(-0.05, 0.05, allow_nan=False))
def test_the_package_inverse_is_within_1e_6_rad_and_off_in_x_by_d_inside_the_cosine(
    x: float, theta: float
) -> None:
    back = TwoActuatorCoupler(inverse="package").inverse(strokes(x, theta))
    assert abs(back[1] - theta) < 1e-6
    # x = xm1 − dv (cos(α1 + D) − cos α1) with D = sin θ: off by dv (cos(α1+θ) − cos(α1+D))
    expected = x + DV * (math.cos(A1 + theta) - math.cos(A1 + math.sin(theta)))
    assert abs(back[0] - expected) < 1e-13


def test_the_package_inverse_differs_from_the_exact_one_at_large_rotation() -> None:
    s = strokes(0.0, 0.05)
    exact = TwoActuatorCoupler(inverse="exact").inverse(s)
    package = TwoActuatorCoupler(inverse="package").inverse(s)
    # dv |sin α1| (θ − sin θ) ≈ 0.295 · 0.43 · 2.08e-5 ≈ 2.6 µm
    assert abs(package[0] - exact[0]) == pytest.approx(
        DV * abs(math.cos(A1 + 0.05) - math.cos(A1 + math.sin(0.05))), rel=1e-6
    )
    assert abs(package[0] - exact[0]) > 2e-6


def test_the_tangent_is_the_derivative_of_the_strokes() -> None:
    x, th = 0.01, 0.03
    jac = TwoActuatorCoupler().tangent([x, th])
    expected = np.array([[1.0, -DV * math.sin(th + a)] for a in (A1, A2)])
    np.testing.assert_allclose(jac, expected, rtol=1e-14, atol=1e-15)


def test_the_coupler_is_the_projected_rigid_link_case() -> None:
    r = [[DV * math.cos(a), DV * math.sin(a)] for a in (A1, A2)]
    link = RigidLinkSetup(r, [[1, 0], [1, 0]], [math.inf, math.inf], ("x", "theta"))
    q = [0.012, -0.04]
    np.testing.assert_allclose(link.forward(q), strokes(*q), atol=1e-15)
    back = link.inverse(strokes(*q))  # Gauss–Newton, not the closed form
    np.testing.assert_allclose(back, q, atol=1e-13)


def _finite_strokes(q: np.ndarray, r: np.ndarray, e: np.ndarray, L: np.ndarray) -> np.ndarray:
    """|L e + c + R r − r| − L for each actuator, written out."""
    c, s = math.cos(q[2]), math.sin(q[2])
    rot = np.array([[c, -s], [s, c]])
    return np.array(
        [np.linalg.norm(L[i] * e[i] + q[:2] + rot @ r[i] - r[i]) - L[i] for i in range(len(L))]
    )


def test_a_three_actuator_setup_with_finite_links_inverts_and_its_tangent_holds() -> None:
    r = np.array([[0.4, 0.25], [0.4, -0.25], [0.0, 0.3]])
    e = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    lengths = np.array([1.5, 1.2, 2.0])
    setup = RigidLinkSetup(r, e, lengths, ("x", "y", "theta"))
    q = np.array([0.015, -0.02, 0.04])
    np.testing.assert_allclose(setup.forward(q), _finite_strokes(q, r, e, lengths), atol=1e-15)
    np.testing.assert_allclose(setup.inverse(setup.forward(q)), q, atol=1e-12)
    h = 1e-6
    numeric = np.column_stack(
        [
            (_finite_strokes(q + h * d, r, e, lengths) - _finite_strokes(q - h * d, r, e, lengths))
            / (2 * h)
            for d in np.eye(3)
        ]
    )
    np.testing.assert_allclose(setup.tangent(q), numeric, rtol=0, atol=1e-8)


def test_more_actuators_than_dofs_fit_in_least_squares() -> None:
    r = np.array([[0.3, 0.2], [0.3, -0.2], [0.3, 0.0]])
    e = np.array([[1.0, 0.0]] * 3)
    setup = RigidLinkSetup(r, e, [math.inf] * 3, ("x", "theta"))
    q = [0.01, 0.02]
    noisy = setup.forward(q) + np.array([1e-5, -1e-5, 0.0])
    back = setup.inverse(noisy)
    # the least-squares pose: the residual is orthogonal to the tangent's columns
    residual = noisy - setup.forward(back)
    np.testing.assert_allclose(setup.tangent(back).T @ residual, 0.0, atol=1e-15)


def test_bad_setups_are_refused_with_what_was_expected() -> None:
    with pytest.raises(ConfigError, match="inverse"):
        TwoActuatorCoupler(inverse="approximate")
    with pytest.raises(ConfigError, match="at most 1 DOFs"):
        RigidLinkSetup([[0.1, 0.0]], [[1, 0]], [1.0], ("x", "theta"))
    with pytest.raises(ConfigError, match="direction"):
        RigidLinkSetup([[0.1, 0.0], [0, 0.1]], [[0, 0], [1, 0]], [1.0, 1.0])
