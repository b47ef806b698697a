"""LinearViscousDamper: f = c v."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.devices import LinearViscousDamper
from hybridlab.errors import ConfigError


def test_force_is_c_times_v() -> None:
    d = LinearViscousDamper(np.array([1.0e5, 2.0e5, 0.0]))
    d.reset(3)
    v = np.array([0.1, -0.2, 5.0])
    np.testing.assert_array_equal(d.force(np.ones(3), v), [1.0e4, -4.0e4, 0.0])
    np.testing.assert_array_equal(d.force(np.ones(3), v, np.ones(3)), [1.0e4, -4.0e4, 0.0])
    assert LinearViscousDamper(200.0).force(0.0, np.array([0.5]))[0] == 100.0


def test_errors() -> None:
    with pytest.raises(ConfigError):
        LinearViscousDamper("fast")
    with pytest.raises(ConfigError):
        LinearViscousDamper(np.ones(2)).reset(3)
