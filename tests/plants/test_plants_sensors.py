"""Sensors: the counter-based noise is standard normal; A/D steps and saturation."""

from __future__ import annotations

import numpy as np
import scipy.stats

from hybridlab.plants.sensors import SensorChannel, sensor_read, standard_normal


def test_noise_sequence_is_standard_normal_and_reproducible() -> None:
    z = np.array([standard_normal(7, i) for i in range(100_000)])
    assert scipy.stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(z.mean()) < 0.02 and abs(z.std() - 1.0) < 0.02
    again = np.array([standard_normal(7, i) for i in range(100)])
    np.testing.assert_array_equal(again, z[:100])
    other = np.array([standard_normal(8, i) for i in range(100)])
    assert abs(np.corrcoef(other, z[:100])[0, 1]) < 0.3


def test_quantisation_and_range_of_a_12_bit_channel() -> None:
    ch = SensorChannel(sensitivity=5.0 / 0.1, full_scale=10.0, bits=12)  # ±5 V per ±10 cm
    p = np.array(ch.row())
    lsb = 20.0 / 4096 / ch.sensitivity  # one A/D step in metres
    x = np.linspace(-0.05, 0.05, 997)
    read = np.array([sensor_read(p, v, 0, 0) for v in x])
    np.testing.assert_allclose(read, lsb * np.round(x / lsb), atol=1e-15)
    assert np.max(np.abs(read - x)) <= 0.5 * lsb + 1e-15
    assert sensor_read(p, 1.0, 0, 0) == 10.0 / ch.sensitivity  # saturates at the range
