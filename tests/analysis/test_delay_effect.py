"""Tests of the closed-form delay analysis of 000 §3.5 Eqs. (3.17)–(3.21)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hybridlab.analysis.delay_effect import (
    IFDLDelayModel,
    ratio_exact,
    ratio_first_order,
    ratio_first_order_normalised,
    transfer_with_delay,
    transfer_without_delay,
)
from hybridlab.errors import ConfigError

FREQ = np.linspace(0.1, 5.0, 981)  # Hz, the band of 000 Figs. 3.5–3.7
S = 2j * np.pi * FREQ


def _seed() -> IFDLDelayModel:
    return IFDLDelayModel.seed_section_3_5()


def _damped() -> IFDLDelayModel:
    """A case with a damped hypothetical structure (ζ ≠ 0), away from the seed numbers."""
    return IFDLDelayModel.from_ratios(
        m_s=24.853e3, f_s_hz=0.55, h_s=0.0386, gamma=2.7, alpha=6.0, zeta=0.5, c_d=80e3
    )


def _solve_loop(model: IFDLDelayModel, s: np.ndarray, dt: float) -> np.ndarray:
    """X_s from the linear system of 000 Eqs. (3.12), (3.13) and (3.14, first line).

    Unknowns (X_s, X_a, F) at each s::

        (B + C_D s) X_s             + e^{-sδt} F = 0      (3.12)
        C_D s X_s      + A X_a                   = −m_a   (3.13)
        C_D s X_s      + B X_a      + F          = 0      (3.14)
    """
    a = model.m_a * s**2 + model.c_a * s + model.k_a
    b = model.m_s * s**2 + model.c_s * s + model.k_s
    cds = model.c_d * s
    mat = np.zeros((s.size, 3, 3), dtype=complex)
    mat[:, 0, 0] = b + cds
    mat[:, 0, 2] = np.exp(-s * dt)
    mat[:, 1, 0] = cds
    mat[:, 1, 1] = a
    mat[:, 2, 0] = cds
    mat[:, 2, 1] = b
    mat[:, 2, 2] = 1.0
    rhs = np.zeros((s.size, 3), dtype=complex)
    rhs[:, 1] = -model.m_a
    return np.linalg.solve(mat, rhs[..., None])[:, 0, 0]


def test_seed_case_parameters() -> None:
    m = _seed()
    omega_s = 2 * math.pi * 0.55
    assert m.m_s == pytest.approx(24853.0)
    assert m.k_s == pytest.approx(24853.0 * omega_s**2)
    assert m.c_s == pytest.approx(2 * 0.0386 * omega_s * 24853.0)
    assert m.m_a == pytest.approx(248.53e3)  # 000 §3.5 and Table 5.5
    assert m.omega_a == pytest.approx(2 * math.pi * 1.0, rel=1e-4)
    assert m.c_a == 0.0
    assert m.c_d == 200e3
    assert IFDLDelayModel.seed_section_3_5(alpha=20.0).m_a == pytest.approx(497.06e3)


def test_ratios_round_trip() -> None:
    m = _damped()
    assert m.gamma == pytest.approx(2.7)
    assert m.alpha == pytest.approx(6.0)
    assert m.zeta == pytest.approx(0.5)
    assert m.h_s == pytest.approx(0.0386)
    # the corrected relation ζ = c_a/(αγ c_s) (the seed prints αγ c_a/c_s)
    assert m.zeta == pytest.approx(m.c_a / (m.alpha * m.gamma * m.c_s))


def test_without_delay_is_with_delay_at_zero() -> None:
    for m in (_seed(), _damped()):
        for resp in ("displacement", "velocity", "acceleration"):
            np.testing.assert_allclose(
                transfer_with_delay(m, S, 0.0, resp),
                transfer_without_delay(m, S, resp),
                rtol=1e-12,
                atol=0,
            )


def test_without_delay_is_sdof_with_specimen() -> None:
    """Eq. (3.18) is the solution of (m_a s² + (c_a + C_D) s + k_a) X = −m_a (scipy.freqs)."""
    for m in (_seed(), _damped()):
        den = [m.m_a, m.c_a + m.c_d, m.k_a]
        w = 2 * np.pi * FREQ
        for resp, num in (
            ("displacement", [-m.m_a]),
            ("velocity", [-m.m_a, 0.0]),
            ("acceleration", [-m.m_a, 0.0, 0.0]),
        ):
            _, h = signal.freqs(num, den, worN=w)
            np.testing.assert_allclose(transfer_without_delay(m, S, resp), h, rtol=1e-10)


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.05, 0.1, 0.3])
def test_with_delay_matches_linear_solve(dt: float) -> None:
    for m in (_seed(), _damped()):
        np.testing.assert_allclose(transfer_with_delay(m, S, dt), _solve_loop(m, S, dt), rtol=1e-9)
        # also off the imaginary axis
        s = S + 0.3
        np.testing.assert_allclose(transfer_with_delay(m, s, dt), _solve_loop(m, s, dt), rtol=1e-9)


def test_response_variants_are_powers_of_s() -> None:
    m = _damped()
    h = transfer_with_delay(m, S, 0.02)
    np.testing.assert_allclose(transfer_with_delay(m, S, 0.02, "velocity"), S * h, rtol=1e-13)
    np.testing.assert_allclose(
        transfer_with_delay(m, S, 0.02, "acceleration"), S**2 * h, rtol=1e-13
    )
    with pytest.raises(ConfigError):
        transfer_with_delay(m, S, 0.02, "jerk")  # type: ignore[arg-type]


def test_ratio_exact_is_definition() -> None:
    m = _damped()
    for dt in (0.0, 0.01, 0.1):
        hr = ratio_exact(m, S, dt)
        np.testing.assert_allclose(hr, _solve_loop(m, S, 0.0) / _solve_loop(m, S, dt), rtol=1e-9)
    np.testing.assert_allclose(ratio_exact(m, S, 0.0), 1.0, rtol=1e-12)


def test_eq_3_21_both_lines_agree() -> None:
    for m in (_seed(), _damped()):
        for dt in (0.001, 0.01, 0.1):
            np.testing.assert_allclose(
                ratio_first_order(m, S, dt), ratio_first_order_normalised(m, S, dt), rtol=1e-12
            )


def test_first_order_is_the_taylor_term() -> None:
    """Hr ≈ 1 + δt·dHr/dδt|₀: compare with a central finite difference of the exact ratio."""
    m = _damped()
    eps = 1e-6
    slope = (ratio_exact(m, S, 2 * eps) - ratio_exact(m, S, 0.0)) / (2 * eps)
    np.testing.assert_allclose((ratio_first_order(m, S, 1.0) - 1.0), slope, rtol=1e-4)


def test_first_order_accuracy_and_second_order_error() -> None:
    m = _seed()
    dts = np.linspace(0.001, 0.01, 10)
    err = []
    for dt in dts:
        exact = ratio_exact(m, S, dt)
        rel = np.abs(ratio_first_order(m, S, dt) - exact) / np.abs(exact)
        assert rel.max() < 0.05
        err.append(rel.max())
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.2)


def test_undamped_structure_resonance_unaffected() -> None:
    """ζ = 0: the delay term vanishes at s = iω_a (seed remark below Eq. (3.22))."""
    m = _seed()
    s_a = 1j * m.omega_a
    for dt in (0.01, 0.05, 0.1):
        assert abs(ratio_first_order(m, s_a, dt) - 1.0) < 1e-12
        assert abs(ratio_exact(m, s_a, dt) - 1.0) < 1e-12  # exactly, not only to first order
    # with a damped structure the response at iω_a does change
    d = _damped()
    assert abs(ratio_exact(d, 1j * d.omega_a, 0.05) - 1.0) > 1e-3


def test_distortion_peaks_at_test_system_frequency() -> None:
    """000 §3.5: the transfer function is distorted at the natural frequency of the rig."""
    m = _seed()
    for dt in (0.01, 0.05, 0.1):
        dev = np.abs(ratio_exact(m, S, dt) - 1.0)
        assert 0.5 < FREQ[np.argmax(dev)] < 0.6


def test_broadcasting_over_delays() -> None:
    m = _seed()
    dts = np.array([0.0, 0.05, 0.1])
    h = transfer_with_delay(m, S[None, :], dts[:, None])
    assert h.shape == (3, S.size)
    for i, dt in enumerate(dts):
        np.testing.assert_allclose(h[i], _solve_loop(m, S, dt), rtol=1e-9)


def test_bad_parameters() -> None:
    with pytest.raises(ConfigError):
        IFDLDelayModel(m_s=-1.0, c_s=0.0, k_s=1.0, m_a=1.0, c_a=0.0, k_a=1.0, c_d=0.0)
    with pytest.raises(ConfigError):
        IFDLDelayModel.from_ratios(24.853e3, 0.55, 0.0386, 1.8, 10.0, 0.0, c_d=-5.0)
    with pytest.raises(ConfigError):
        transfer_with_delay(_seed(), S, -0.01)
