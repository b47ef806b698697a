"""One batched run equals the same runs made one by one (DESIGN batch axis)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual


def damper_batch_config(batch: int, duration: float, seed: int = 7) -> dict:
    """An SDOF IFDL test whose Gavin damper parameters differ per batch member."""
    rng = np.random.default_rng(seed)
    scale = rng.uniform(0.6, 1.4, size=(4, batch))
    return {
        "run": {"dt": "1 ms"},
        "structure": {
            "type": "sdof",
            "mass": "248.53e3 kg",
            "frequency": "1.0 Hz",
            "damping_ratio": 0.02,
        },
        "excitation": {
            "type": "sine",
            "amplitude": "0.05 m/s^2",
            "frequency": "1.0 Hz",
            "duration": f"{duration} s",
        },
        "specimen": {
            "type": "gavin",
            "parameters": "eq_4_6",
            "f0_b": [f"{v} N" for v in 1125.0 * scale[0]],
            "d0": [f"{v} m" for v in 0.002324 * scale[1]],
            "v0": [f"{v} m/s" for v in 0.013151 * scale[2]],
            "c0": [f"{v} N*s/m" for v in 87380.0 * scale[3]],
        },
        "lab": {"type": "ideal"},
    }


def test_batch_of_64_equals_64_single_runs() -> None:
    config = damper_batch_config(64, duration=1.0)
    test = prepare(config, Path("."))
    assert test.method.batch == 64
    batched = run_virtual(test.method, test.n_steps)
    for b in range(64):
        single = dict(config)
        single["specimen"] = {
            k: (v[b] if isinstance(v, list) else v) for k, v in config["specimen"].items()
        }
        one = prepare(single, Path("."))
        assert one.method.batch == 1
        result = run_virtual(one.method, one.n_steps)
        for name in ("slab_displacement", "damper_force", "shaker_velocity_command"):
            np.testing.assert_allclose(
                batched[name][b],
                result[name][0],
                rtol=1e-12,
                atol=1e-12 * np.max(abs(result[name])),
            )
