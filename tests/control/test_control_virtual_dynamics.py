"""The loop-shaping controller of 004 Eq. (25)–(32) and the force-feedback loop it closes
(reference set, rigid rig)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

from hybridlab.control.virtual_dynamics import (
    DesiredSystem,
    LoopShapingDesign,
    VirtualDynamicsController,
    achieved_damping,
    achieved_natural_frequency,
    check_loop_timing,
    continuous_response,
    discrete_closed_loop,
)
from hybridlab.plants.linear_drive import REFERENCE_DRIVE, REFERENCE_RIG, LinearDrivePlant

DT = 1e-3
OMEGA_F = 2 * np.pi * 33
VOLUME = np.pi / 4 * 0.0762**2 * 0.6
PLANT = LinearDrivePlant(REFERENCE_DRIVE, REFERENCE_RIG, 1 / 180, OMEGA_F)
MC = REFERENCE_RIG.cylinder_mass
PLUCK_B = 0.15 * (1 / 180) * 5.0 / 2  # (M_c/M) τ ω_n / 2, docs/force_feedback.md


def loop(zeta: float, wn: float = 5.0, lead: float | None = None):
    desired = DesiredSystem.from_viv(4, zeta, wn, VOLUME)
    design = LoopShapingDesign(desired, OMEGA_F, MC, lead=lead)
    ctl = VirtualDynamicsController(design, DT)
    return desired, design, discrete_closed_loop(PLANT.discrete(DT), ctl)


def test_eq_23_desired_system() -> None:
    d = DesiredSystem.from_viv(4, 0.01, 5.0, VOLUME)
    assert d.mass == pytest.approx(4 * 1000 * VOLUME)
    assert (d.natural_frequency, d.damping_ratio) == pytest.approx((5.0, 0.01))
    assert MC == pytest.approx(0.15 * d.mass, rel=1e-3)


def test_eq_27_is_the_limit_of_eq_29_without_roll_offs() -> None:
    d = DesiredSystem.from_viv(4, 0.01, 5.0, VOLUME)
    design = LoopShapingDesign(d, OMEGA_F, MC, roll_offs=())
    w = np.array([2.0, 5.0, 50.0])
    s = 1j * w
    f = np.array([OMEGA_F**-3, 2 * OMEGA_F**-2, 2 / OMEGA_F, 1.0])
    eq_27 = np.polyval(np.append(f, 0.0), s) / ((d.mass - MC) * s**2 + d.damping * s + d.stiffness)
    np.testing.assert_allclose(design.response(w), eq_27, rtol=1e-12)


def test_eq_32_lead_has_relative_degree_one() -> None:
    d = DesiredSystem.from_viv(4, 0.01, 5.0, VOLUME)
    num, den = LoopShapingDesign(d, OMEGA_F, MC, lead=180.0).polynomials()
    assert (len(num) - 1, len(den) - 1) == (5, 6)


def test_tustin_keeps_the_zero_at_z_equal_one_exactly_and_matches_scipy() -> None:
    d = DesiredSystem.from_viv(4, 0.01, 5.0, VOLUME)
    design = LoopShapingDesign(d, OMEGA_F, MC)
    ctl = VirtualDynamicsController(design, DT)
    zeros, _, _ = ctl.zpk()
    assert np.count_nonzero(zeros == 1.0) == 1
    num, den = sig.bilinear(*design.polynomials(), fs=1 / DT)
    w = np.array([2.0, 5.0, 8.0, 300.0])
    _, h = sig.freqz(num, den, worN=w * DT)
    np.testing.assert_allclose(ctl.response(w), h, rtol=1e-7)


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.05])
def test_achieved_natural_frequency_within_0_2_percent(zeta: float) -> None:
    _, design, dl = loop(zeta)
    for response in (dl.response, lambda w: continuous_response(PLANT, design, w)):
        wn = achieved_natural_frequency(response, 5.0)
        assert abs(wn / 5.0 - 1.0) < 2e-3


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.05])
def test_achieved_response_matches_the_desired_one(zeta: float) -> None:
    desired, _, dl = loop(zeta)
    w = np.linspace(2.0, 8.0, 121)
    w = w[np.abs(w - 5.0) >= 0.5]
    ratio = np.abs(dl.response(w) / desired.response(w))
    assert np.max(np.abs(ratio - 1.0)) < 0.011
    if zeta > 0:  # at ω_n: the loop's own damping b adds to ζ_c
        at_wn = abs(dl.response(np.array([5.0]))[0] / desired.response(np.array([5.0]))[0])
        assert at_wn == pytest.approx(zeta / (zeta + pole_damping(dl) - zeta), abs=1e-3)
        assert at_wn == pytest.approx(zeta / (zeta + PLUCK_B), abs=1e-3)


def pole_damping(dl) -> float:
    s = np.log(dl.poles().astype(complex)) / DT
    p = s[np.argmin(np.abs(s - 5j))]
    return float(-p.real / abs(p))


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.05])
def test_discrete_loop_matches_the_continuous_one(zeta: float) -> None:
    """Tustin + ZOH at 1 kHz against the continuous Eq. (22) loop on 2–8 rad/s."""
    desired, design, dl = loop(zeta)
    w = np.linspace(2.0, 8.0, 61)
    hd, hc = dl.response(w), continuous_response(PLANT, design, w)
    off = np.abs(w - 5.0) >= 0.5
    assert np.max(np.abs(hd[off] / hc[off] - 1.0)) < 5e-4
    zs_d, zs_c = achieved_damping(hd, w, desired), achieved_damping(hc, w, desired)
    assert np.max(np.abs(zs_d - zs_c)) < 5e-4
    assert np.max(np.abs(zs_d - zs_c)) < 5e-6  # in fact


@pytest.mark.parametrize("lead", [None, 180.0])
def test_every_pole_inside_the_unit_circle_but_the_cancelled_one(lead) -> None:
    for wn in (3.0, 5.0, 7.0):
        _, _, dl = loop(0.0, wn, lead)
        z = dl.poles()
        at_one = np.abs(z - 1.0) < 1e-9
        assert np.count_nonzero(at_one) == 1
        assert np.max(np.abs(z[~at_one])) < 1.0


def test_pluck_damping_offset_is_the_same_at_zeta_0_and_0_01() -> None:
    offsets = [pole_damping(loop(z)[2]) - z for z in (0.0, 0.01)]
    assert offsets[0] == pytest.approx(PLUCK_B, rel=0.01)
    assert offsets[1] == pytest.approx(offsets[0], abs=2e-5)
    assert abs(pole_damping(loop(0.01, lead=180.0)[2]) - 0.01) < 1e-5


def test_loop_timing_check() -> None:
    ok = check_loop_timing(np.full(100, 1e-5), np.full(100, 2e-4), DT)
    assert ok.ok and "kept" in ok.message
    late = check_loop_timing(np.r_[np.zeros(99), 6e-4], np.r_[np.zeros(99), 1.2e-3], DT)
    assert (late.late_ticks, late.overruns, late.ok) == (1, 1, False)
    assert "broken" in late.message
