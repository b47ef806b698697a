"""The wake-oscillator fluid (Facchinetti et al. 2004) and free vibration against it (004)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hybridlab.analysis.viv import viv_coefficients
from hybridlab.config import prepare
from hybridlab.devices.specimen import (
    SPECIMENS,
    specimen_commit,
    specimen_force,
    specimen_part,
)
from hybridlab.devices.wake_oscillator import WakeOscillator
from hybridlab.engine.executor import run_virtual

D, L, U, RHO = 0.0762, 0.6, 0.25, 1000.0
FLUID = WakeOscillator(U, D, L)
MASS = 4 * RHO * math.pi / 4 * D**2 * L


def test_defaults_and_derived_values() -> None:
    w = FLUID
    assert (w.strouhal, w.epsilon, w.coupling) == (0.2, 0.3, 12.0)
    assert (w.drag_coefficient, w.added_mass_coefficient, w.lift_coefficient) == (2.0, 1.0, 0.6)
    assert w.shedding_frequency == pytest.approx(2 * math.pi * 0.2 * U / D)
    # Facchinetti's fluid damping γ Ω_f ρ D² with γ = C_D/(4π St), per unit span
    gamma = 2.0 / (4 * math.pi * 0.2)
    assert w.fluid_damping == pytest.approx(gamma * w.shedding_frequency * RHO * D**2 * L)
    assert w.added_mass == pytest.approx(MASS / 4)


def test_kernel_is_rk4_of_the_wake_equation_and_its_force() -> None:
    """The compiled step against scipy for a cylinder under a constant acceleration."""
    kind, p = specimen_part(FLUID, 1)
    assert kind == SPECIMENS.code("wake_oscillator") and SPECIMENS.state_size(kind) == 3
    s = np.zeros(3)
    acc, dt, n = 0.05, 1e-3, 4000
    for _ in range(n):
        specimen_commit(kind, p[0], s, 0.0, 0.0, acc, dt)
    om = FLUID.shedding_frequency

    def rhs(t: float, z: np.ndarray) -> list[float]:
        q, dq = z
        return [dq, -0.3 * om * (q * q - 1) * dq - om**2 * q + 12.0 / D * acc]

    ref = solve_ivp(rhs, (0, n * dt), [2.0, 0.0], rtol=1e-11, atol=1e-12).y[:, -1]
    np.testing.assert_allclose(s[:2], ref, rtol=1e-7, atol=1e-9)
    v = 0.01
    expected = FLUID.lift_per_q * s[0] - FLUID.fluid_damping * v - FLUID.added_mass * acc
    assert specimen_force(kind, p[0], s, 0.0, v, acc) == pytest.approx(expected, rel=1e-14)


def ideal(v_rn: float, zeta: float, t_end: float = 400.0) -> tuple[float, float]:
    """A/D and frequency of the desired system coupled to the wake (scipy, no rig)."""
    wn = 2 * math.pi * U / (v_rn * D)
    b, k = 2 * zeta * wn * MASS, wn**2 * MASS
    om, w = FLUID.shedding_frequency, FLUID

    def rhs(t: float, z: np.ndarray) -> list[float]:
        y, v, q, dq = z
        a = (w.lift_per_q * q - (b + w.fluid_damping) * v - k * y) / (MASS + w.added_mass)
        return [v, a, dq, -0.3 * om * (q * q - 1) * dq - om**2 * q + 12.0 / D * a]

    t = np.linspace(t_end - 100, t_end, 40001)
    y = solve_ivp(rhs, (0, t_end), [0, 0, 2, 0], t_eval=t, rtol=1e-10, atol=1e-13).y[0]
    up = t[1:][(y[:-1] < 0) & (y[1:] >= 0)]
    whole = (t >= up[0]) & (t < up[-1])  # whole cycles: the amplitude √2·RMS, as in viv.py
    return math.sqrt(2) * np.std(y[whole]) / D, 2 * math.pi / np.mean(np.diff(up))


V_RN = [3.35, 5.5, 6.0, 6.25, 6.5, 7.1]


def sweep(tmp_path: Path, v_rn: list[float] = V_RN, **dynamics: object) -> dict[str, np.ndarray]:
    cfg = {
        "run": {"method": "force_feedback", "dt": "1 ms", "log_interval": "5 ms"},
        "virtual_dynamics": {"mass_ratio": 4, "reduced_velocity": v_rn, **dynamics},
        "lab": {"type": "linear_drive"},
        "specimen": {"type": "wake_oscillator", "towing_speed": "0.25 m/s"},
        "excitation": {"type": "none", "duration": "250 s"},
    }
    test = prepare(cfg, tmp_path)
    result = run_virtual(test.method, config=test.config_text, record_every=test.record_every)
    return viv_coefficients(result, 0.25)


@pytest.mark.slow
def test_free_vibration_lock_in_peak_and_the_damping_correction(tmp_path: Path) -> None:
    plain = sweep(tmp_path, damping_ratio=0.01)
    omega_s = [f"{float(w)!r} rad/s" for w in plain["omega"]]
    corrected = sweep(tmp_path, damping_target=0.01, correction_frequency=omega_s)
    # lock-in: the Strouhal frequency runs from 0.75 to 1.59 of the frequency in water …
    strouhal = 0.2 * np.array(V_RN) * math.sqrt(5 / 4)
    assert (strouhal[0], strouhal[-1]) == pytest.approx((0.75, 1.59), abs=0.005)
    # … while the oscillation stays within 0.95–1.10 of it (to the two digits given)
    ratio = corrected["omega_water_ratio"]
    assert np.all(np.round(ratio, 2) >= 0.95) and np.all(np.round(ratio, 2) <= 1.10)
    assert np.all((ratio[1:-1] >= 0.95) & (ratio[1:-1] <= 1.10))
    # peak A/D near V_rn = 6.1
    assert abs(V_RN[int(np.argmax(corrected["A_D"]))] - 6.1) <= 0.5
    # the uncorrected loop is damped more: A/D a few per cent low; corrected within 0.5 %
    for i in (0, 3, 5):
        a_d, w = ideal(V_RN[i], 0.01)
        assert plain["A_D"][i] < a_d
        if 5.0 <= V_RN[i] <= 6.5:  # about the peak
            assert -0.06 < plain["A_D"][i] / a_d - 1 < -0.01
        assert corrected["A_D"][i] / a_d == pytest.approx(1.0, abs=5e-3)
        assert corrected["omega"][i] == pytest.approx(w, rel=5e-3)
    # the peak falls as the damping grows (0.02 and 0.05 about the peak, in one batch)
    more = sweep(tmp_path, [5.5, 6.0, 6.5] * 2, damping_ratio=[0.02] * 3 + [0.05] * 3)
    peaks = [np.max(plain["A_D"]), np.max(more["A_D"][:3]), np.max(more["A_D"][3:])]
    assert peaks[0] > peaks[1] > peaks[2]
