"""Every parameter batchable: slab, shaker, structure, sensors, gains and specimen per member."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

PER_MEMBER = {
    ("structure", "mass"): ["248.53 t", "200 t", "300 t"],
    ("structure", "frequency"): ["1.0 Hz", "0.9 Hz", "1.1 Hz"],
    ("lab", "shaker_mass"): ["2.0 t", "1.8 t", "2.2 t"],
    ("specimen", "f0_b"): ["1.125 kN", "1.0 kN", "1.3 kN"],
    ("controller", "kp"): [0.012, 0.010, 0.013],
    ("excitation", "scale"): [1.0, 0.8, 1.2],
}
SLAB_MASS = ["24.853 t", "22 t", "27 t"]
NOISE = ["20 N", "10 N", "30 N"]


def lab_config() -> dict:
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine_lab.toml").read_text())
    config["excitation"]["duration"] = "3 s"
    config.setdefault("controller", {})
    return config


def member(config: dict, b: int) -> dict:
    one = copy.deepcopy(config)
    for (table, key), values in PER_MEMBER.items():
        one[table][key] = values[b]
    one["lab"]["slab"]["mass"] = SLAB_MASS[b]
    one["sensors"]["noise"]["damper_force"] = NOISE[b]
    return one


def test_batch_with_every_part_varied_equals_separate_runs() -> None:
    config = lab_config()
    batched = copy.deepcopy(config)
    for (table, key), values in PER_MEMBER.items():
        batched[table][key] = values
    batched["lab"]["slab"]["mass"] = SLAB_MASS
    batched["sensors"]["noise"]["damper_force"] = NOISE
    test = prepare(batched, EXAMPLES)
    assert test.method.batch == 3
    together = run_virtual(test.method)
    for b in range(3):
        alone = run_virtual(prepare(member(config, b), EXAMPLES).method)
        for name in ("structure_displacement", "slab_displacement", "measured_damper_force"):
            peak = np.max(np.abs(alone[name][0]))
            assert np.max(np.abs(together[name][b] - alone[name][0])) <= 1e-12 * peak, name
    # the members really differ
    assert np.ptp(np.max(np.abs(together["slab_displacement"]), axis=1)) > 1e-4


def test_batch_lists_of_different_lengths_are_refused() -> None:
    config = lab_config()
    config["structure"]["mass"] = ["248.53 t", "200 t"]
    config["specimen"]["f0_b"] = ["1 kN", "1.1 kN", "1.2 kN"]
    try:
        prepare(config, EXAMPLES)
    except Exception as err:
        text = str(err)
    assert "structure.mass (2)" in text and "specimen.f0_b (3)" in text and "common length" in text


def test_batched_delays_equal_separate_runs() -> None:
    config = tomllib.loads((EXAMPLES / "ifdl_sdof_sine.toml").read_text())
    config["excitation"]["duration"] = "4 s"
    delays = ["0 ms", "7.5 ms", "20 ms"]
    config["lab"]["delay"] = delays
    together = run_virtual(prepare(config, EXAMPLES).method)
    for b, delay in enumerate(delays):
        one = copy.deepcopy(config)
        one["lab"]["delay"] = delay
        alone = run_virtual(prepare(one, EXAMPLES).method)["slab_displacement"][0]
        assert np.max(np.abs(together["slab_displacement"][b] - alone)) <= 1e-12 * np.max(
            np.abs(alone)
        )
    peaks = np.max(np.abs(together["slab_displacement"]), axis=1)
    assert np.ptp(peaks) > 1e-5
