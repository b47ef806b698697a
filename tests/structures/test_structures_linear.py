"""LinearStructure: validation, device connectivity and the first-order form."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hybridlab.errors import ConfigError
from hybridlab.structures import LinearStructure


def _two_dof(**changes: object) -> LinearStructure:
    values: dict[str, object] = {
        "mass": np.diag([2.0, 1.0]),
        "damping": np.array([[3.0, -1.0], [-1.0, 1.0]]),
        "stiffness": np.array([[300.0, -100.0], [-100.0, 100.0]]),
        "devices": np.array([[1.0, 1.0], [0.0, -1.0]]),
    }
    values.update(changes)
    return LinearStructure(**values)  # type: ignore[arg-type]


def test_defaults_and_sizes() -> None:
    s = LinearStructure(mass=np.eye(3), damping=np.zeros((3, 3)), stiffness=np.eye(3))
    assert s.n_dof == 3
    assert s.n_devices == 0
    assert s.devices.shape == (3, 0)
    np.testing.assert_array_equal(s.influence, np.ones(3))
    assert s.dof_names == ("dof1", "dof2", "dof3")
    assert s.device_names == ()
    assert s.total_mass == 3.0


def test_frozen_and_read_only() -> None:
    s = _two_dof()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mass = np.eye(2)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        s.stiffness[0, 0] = 1.0
    assert s.device_names == ("device1", "device2")


def test_state_matrices_sdof_closed_form() -> None:
    m, c, k = 3.0, 0.6, 12.0
    s = LinearStructure(mass=[[m]], damping=[[c]], stiffness=[[k]], devices=np.array([[1.0]]))
    a, b_ground, b_dev = s.state_matrices()
    np.testing.assert_allclose(a, [[0.0, 1.0], [-k / m, -c / m]], rtol=1e-15)
    np.testing.assert_allclose(b_ground, [0.0, -1.0])
    np.testing.assert_allclose(b_dev, [[0.0], [-1.0 / m]], rtol=1e-15)


def test_state_matrices_mdof_equation_of_motion() -> None:
    s = _two_dof(influence=np.array([1.0, 0.5]))
    a, b_ground, b_dev = s.state_matrices()
    x, v = np.array([0.01, -0.02]), np.array([0.3, 0.1])
    ag, f = 0.7, np.array([5.0, -2.0])
    zdot = a @ np.concatenate([x, v]) + b_ground * ag + b_dev @ f
    # M ẍ + C ẋ + K x = −M ι ẍg − Γ f
    rhs = -s.mass @ s.influence * ag - s.devices @ f - s.damping @ v - s.stiffness @ x
    np.testing.assert_allclose(zdot[:2], v, rtol=1e-15)
    np.testing.assert_allclose(s.mass @ zdot[2:], rhs, rtol=1e-13)


def test_device_displacement_and_load() -> None:
    s = _two_dof()
    x = np.array([[1.0, 3.0], [0.5, 0.5]])
    np.testing.assert_allclose(s.device_displacement(x), [[1.0, -2.0], [0.5, 0.0]])
    f = np.array([[10.0, 1.0]])
    np.testing.assert_allclose(s.device_load(f), [[11.0, -1.0]])
    acc = s.absolute_acceleration(np.zeros((2, 2)), np.array([1.0, -2.0]))
    np.testing.assert_allclose(acc, [[1.0, 1.0], [-2.0, -2.0]])


def test_dof_index() -> None:
    s = _two_dof(dof_names=("floor1", "floor2"))
    assert s.dof_index("floor2") == 1
    assert s.dof_index(-1) == 1
    assert s.dof_index(0) == 0
    with pytest.raises(ConfigError):
        s.dof_index(2)
    with pytest.raises(ConfigError):
        s.dof_index("roof")


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"mass": np.ones((2, 3))}, "structure.mass"),
        ({"mass": np.diag([1.0, -1.0])}, "structure.mass"),
        ({"mass": np.diag([1.0, 0.0])}, "structure.mass"),
        ({"stiffness": np.array([[1.0, 2.0], [0.0, 1.0]])}, "structure.stiffness"),
        ({"damping": np.eye(3)}, "structure.damping"),
        ({"stiffness": np.array([[np.nan, 0.0], [0.0, 1.0]])}, "structure.stiffness"),
        ({"influence": np.ones(3)}, "structure.influence"),
        ({"devices": np.ones((3, 1))}, "structure.devices"),
        ({"dof_names": ("a",)}, "structure.dof_names"),
        ({"dof_names": ("a", "a")}, "structure.dof_names"),
        ({"device_names": ("d",)}, "structure.device_names"),
    ],
)
def test_validation(changes: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as info:
        _two_dof(**changes)
    assert info.value.key == key
    assert "\n" not in str(info.value)


def test_one_dimensional_devices_is_one_device() -> None:
    s = _two_dof(devices=np.array([1.0, -1.0]), device_names=("joint",))
    assert s.devices.shape == (2, 1)
    assert s.device_names == ("joint",)
