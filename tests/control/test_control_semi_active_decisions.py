"""Semi-active decisions: the clipped-optimal switch's table, the Bingham inverse above
the device's capacity, and clipped LQR against the passive damper at 0 A."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import prepare
from hybridlab.control.mr_inverse import inverse_bingham
from hybridlab.control.semi_active import LQRLaw, law_current
from hybridlab.engine.executor import run_virtual

I_MAX = 4.5  # A
# 001 Eq. (1) in SI: F = (c₂ I² + c₁ I + c₀) sgn v + c v (−0.226, 2.867, −0.203 kN; 2.11 kN·s/m)
C2, C1, C0, C_VISC = -226.0, 2867.0, -203.0, 2110.0


def test_clipped_optimal_is_i_max_exactly_when_the_desired_force_pulls_the_measured_one() -> None:
    """Dyke et al. (1996): ``I = I_max`` if ``(f_d − f)·f > 0``, else 0 — over a grid of
    strokes (the LQR law's desired force ``f_d = 1e5 x``) and measured forces."""
    law = LQRLaw(2e-3, gains=(-1e5, 0.0, 0.0, 0.0), clipped=True, i_max=I_MAX)
    q = law.parameters(1)[0]
    s = np.zeros(8)
    for x in (-0.02, -0.005, 0.004, 0.03):
        for f in (-3000.0, -800.0, -100.0, 150.0, 900.0, 2500.0):
            current, desired = law_current(0, q, s, x, 0.1, 0.0, f)
            assert desired == pytest.approx(1e5 * x)
            expected = I_MAX if (desired - f) * f > 0.0 else 0.0
            assert current == expected, (x, f)


def test_bingham_inverse_saturates_at_i_max_above_the_capacity() -> None:
    """Demands the device cannot deliver get all it has: ``I_max``. The force at
    ``I_max`` is 8.12 kN + c|v|, the top of the Coulomb polynomial 8.89 kN at 6.34 A."""
    q = np.array([C2, C1, C0, C_VISC])
    v = 0.05
    at_i_max = (C2 * I_MAX + C1) * I_MAX + C0 + C_VISC * v
    assert at_i_max == pytest.approx(8225.0, rel=1e-3)
    top = C0 - C1**2 / (4.0 * C2) + C_VISC * v
    for demand in (1.05 * at_i_max, 0.5 * (at_i_max + top), 1.2 * top, 3.0 * top):
        assert inverse_bingham(q, demand, v, I_MAX) == I_MAX, demand
        assert inverse_bingham(q, -demand, -v, I_MAX) == I_MAX, -demand
    # below the capacity: the current that delivers the demand exactly (001 Eq. (1))
    current = inverse_bingham(q, 0.6 * at_i_max, v, I_MAX)
    assert 0.0 < current < I_MAX
    assert (C2 * current + C1) * current + C0 + C_VISC * v == pytest.approx(0.6 * at_i_max)


BASE = {
    "run": {"method": "shake_table_rths", "dt": "2 ms", "integrator": "rk4"},
    "structure": {"type": "base_isolation"},
    "friction": {"force": "2 kN", "alpha": 200},
    "excitation": {"type": "synthetic", "peak": "300 gal", "duration": "8 s", "seed": 3},
    "specimen": {"type": "bingham", "v_smooth": "1 cm/s"},
    "lab": {"type": "numerical"},
}


@pytest.mark.slow
def test_clipped_lqr_beats_the_passive_damper_at_0_a() -> None:
    """The point of a semi-active law: clipped LQR (001 Eq. (9)–(10) weights of
    ``examples/base_isolation_rths_lqr1.toml``) keeps the isolation displacement well
    below that of the damper left at 0 A."""
    lqr = {
        "type": "lqr", "alpha_d": 1.0, "alpha_v": 1.0, "alpha_a": 1.0, "r": 1e-8,
        "clipped": True, "i_max": "4.5 A",
    }  # fmt: skip
    rms = {}
    for name, law in (("lqr", lqr), ("passive", {"type": "passive", "current": "0 A"})):
        result = run_virtual(prepare({**BASE, "control_law": law}, Path.cwd()).method)
        rms[name] = float(np.sqrt(np.mean(result["isolation_displacement"][0] ** 2)))
    assert rms["lqr"] < 0.7 * rms["passive"], rms
