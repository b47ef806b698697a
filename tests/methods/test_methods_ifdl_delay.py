"""A force-transmission delay in the IFDL loop against 000 §3.5 Eq. (3.17)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.analysis.delay_effect import IFDLDelayModel, transfer_with_delay
from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual

# 000 §3.5: γ = 1.8182, α = 20, ζ = 0 (undamped structure), C_D = 200 kN·s/m, slab of
# Table 4.1. (The text also gives m_a = 248.53 t, which is α = 10 with this slab; α = 20 as
# printed is used, with m_a = α m_s.)
M_S, F_S, H_S = 24.853e3, 0.55, 0.0386
GAMMA, ALPHA, C_D = 1.8182, 20.0, 200e3
T_WINDOW, T_TOTAL = 20.0, 70.0
FREQS = np.arange(2, 61, 2) / T_WINDOW  # 0.1 … 3 Hz, whole cycles in the analysis window


def simulated_transfer(delay: float, dt: float) -> np.ndarray:
    """Steady-state slab displacement over ground acceleration, one sine per batch member."""
    config = {
        "run": {"dt": f"{dt} s", "duration": f"{T_TOTAL} s"},
        "structure": {
            "type": "sdof",
            "mass": f"{ALPHA * M_S} kg",
            "frequency": f"{GAMMA * F_S} Hz",
            "damping_ratio": 0.0,
        },
        "excitation": {
            "type": "sine",
            "amplitude": "0.1 m/s^2",
            "frequency": [f"{f} Hz" for f in FREQS],
            "duration": f"{T_TOTAL} s",
        },
        "specimen": {"type": "viscous", "damping": f"{C_D} N*s/m"},
        "lab": {"type": "ideal", "delay": f"{delay} s"},
    }
    test = prepare(config, Path("."))
    assert test.method.batch == FREQS.size
    t = np.arange(test.n_steps) * dt
    result = run_virtual(test.method, test.n_steps)
    window = (t >= T_TOTAL - T_WINDOW - 1e-9) & (t < T_TOTAL - 1e-9)
    phasor = np.exp(-2j * np.pi * FREQS[:, None] * t[None, window])
    x = (result["slab_displacement"][:, window] * phasor).sum(axis=1)
    a = (result["ground_acceleration"][:, window] * phasor).sum(axis=1)
    return x / a


@pytest.mark.slow
def test_simulated_delay_matches_eq_3_17_and_distorts_near_slab_frequency() -> None:
    model = IFDLDelayModel.from_ratios(M_S, F_S, H_S, GAMMA, ALPHA, 0.0, C_D)
    s = 2j * np.pi * FREQS
    no_delay = transfer_with_delay(model, s, 0.0)
    distortion = []
    for delay in (0.05, 0.1):
        simulated = simulated_transfer(delay, dt=5e-4)
        exact = transfer_with_delay(model, s, delay)
        error = np.abs(simulated - exact) / np.abs(exact)
        assert np.max(error) < 0.02, (delay, float(np.max(error)), FREQS[np.argmax(error)])
        distortion.append(np.abs(np.abs(simulated / no_delay) - 1.0))
    for d in distortion:  # the distortion is largest near the slab's natural frequency
        assert 0.4 <= FREQS[np.argmax(d)] <= 0.8
    assert np.max(distortion[1]) > np.max(distortion[0])  # and grows with the delay
