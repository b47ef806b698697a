"""Table 5.4 indices on signals with closed-form peaks, norms and energies."""

from __future__ import annotations

import numpy as np

from hybridlab.analysis.indices import relative_errors, table_5_4_indices
from hybridlab.engine.result import Result


def _result(n_cycles: int = 5, f: float = 1.0, dt: float = 1e-4) -> Result:
    t = np.arange(round(n_cycles / f / dt) + 1) * dt
    w = 2 * np.pi * f
    x = 0.01 * np.sin(w * t)  # 1 cm
    v = 0.01 * w * np.cos(w * t)
    fd = 2000.0 * v  # linear viscous 2000 N·s/m
    signals = {
        "slab_displacement": x,
        "slab_velocity": v,
        "damper_force": fd,
        "shaker_relative_velocity": 0.5 * np.sin(w * t),
        "shaker_force": -3000.0 * np.cos(w * t),
        "floor_velocity_8": 0.2 * np.sin(w * t),
    }
    units = {"slab_displacement": "m", "damper_force": "N"}
    return Result(
        dt=dt,
        signals={k: v[None, :] for k, v in signals.items()},
        units=units,
        attributes={"index_floors": {"3R": "floor_velocity_8"}},
    )


def test_peaks_norms_energy_closed_form() -> None:
    n, w = 5, 2 * np.pi
    idx = table_5_4_indices(_result(n))
    T = n * 1.0
    np.testing.assert_allclose(idx["E_s"], 1.0, rtol=1e-6)  # cm
    np.testing.assert_allclose(idx["Nr_s"], 1.0 * 2 / np.pi * T, rtol=1e-6)  # ∫|sin| = 2T/π
    np.testing.assert_allclose(idx["E_sv"], 1.0 * w, rtol=1e-6)  # kine
    np.testing.assert_allclose(idx["E_f"], 2000 * 0.01 * w / 1e3, rtol=1e-6)  # kN
    np.testing.assert_allclose(idx["E_ev"], 50.0, rtol=1e-6)
    np.testing.assert_allclose(idx["Nr_ef"], 3.0 * 2 / np.pi * T, rtol=1e-6)
    # E_de = n·π·c·ω·X² (J) → kJ
    np.testing.assert_allclose(idx["E_de"], n * np.pi * 2000 * w * 0.01**2 / 1e3, rtol=1e-6)
    np.testing.assert_allclose(idx["E_3R"], 20.0, rtol=1e-6)
    assert "E_5R" not in idx


def test_relative_errors_percent() -> None:
    err = relative_errors({"E_s": np.array([1.1])}, {"E_s": np.array([1.0]), "E_f": np.ones(1)})
    assert set(err) == {"E_s"}
    np.testing.assert_allclose(err["E_s"], 10.0)
