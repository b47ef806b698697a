"""One ramp-down for every method (engine/safe_stop.py, docs/engine.md "One ramp-down").

After a stop at tick ``k`` every method is held and every command ramps from its value at
``k`` to rest, ``u_{k+j} = rest + (u_k − rest)(1 − j/R)`` for ``j = 1 … R`` with
``R = round(ramp_time/dt)``. The closed form is written here from that equation; it is
checked on a structure method (RTHS: the structure held, the last command ramped) and on
a loading test whose command is a live waveform (the component test: the waveform must
*not* go on, scaled, after the stop — the ramp is of the last command), with the rig at
rest at the end of the record.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import load_test
from hybridlab.contracts import Channel, Limit
from hybridlab.devices.specimen import LinearSpring
from hybridlab.engine.batch import Batch
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.realtime import run_realtime
from hybridlab.engine.result import Result
from hybridlab.engine.safe_stop import stop_vectors
from hybridlab.errors import ConfigError
from hybridlab.integrators import RK4
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import LinearStructure, modal_damping

DT = 1e-3
RAMP = 0.05
R = round(RAMP / DT)


def closed_form_ramp(held: float, rest: float = 0.0) -> np.ndarray:
    """``rest + (held − rest)(1 − j/R)``, ``j = 1 … R``."""
    return rest + (held - rest) * (1.0 - np.arange(1, R + 1) / R)


def stop_tick(result: Result) -> int:
    trips = [e for e in result.events if e.kind == "limit_trip"]
    assert len(trips) == 1, result.events
    return round(trips[0].time / DT)


def rths(limits: list[Limit]) -> RTHSTest:
    """A two-story frame whose first story is a spring behind an ideal actuator (the
    actuator's displacement is the command it is given, at once)."""
    m = np.diag([2000.0, 2000.0])
    k = np.array([[1.4e6, -6.0e5], [-6.0e5, 6.0e5]])
    structure = LinearStructure(
        mass=m, damping=modal_damping(m, k, [0.02, 0.02]), stiffness=k - np.diag([8e5, 0]),
        devices=np.array([[1.0], [0.0]]),
    )  # fmt: skip
    t = np.arange(2001) * DT
    ag = 1.5 * np.sin(2 * np.pi * 2.5 * t) * (1.0 - np.exp(-t / 0.3)) ** 2
    lab = VirtualLab(IdealActuator(DT), LinearSpring(8e5))
    return RTHSTest([RK4(structure, DT)], ag, lab, limits=limits, ramp_time=RAMP)


def stroke_limit(value: float) -> Limit:
    return Limit("command_stroke", "actuator_displacement_command", value, "mm", 1e3)


def test_a_trip_holds_the_structure_and_ramps_the_last_command_to_rest() -> None:
    free = run_virtual(rths([]))
    command = free["displacement_command_1"][0]
    limit = 0.6 * np.abs(command).max()
    result = run_virtual(rths([stroke_limit(limit)]))
    k = stop_tick(result)
    assert 100 < k < command.size - R - 1  # a trip mid-run, the ramp inside the record
    assert result.n_steps == k + R + 1
    np.testing.assert_array_equal(result["displacement_command_1"][0, : k + 1], command[: k + 1])
    held = command[k]
    assert abs(held) > limit
    expected = closed_form_ramp(held)
    ramp = slice(k + 1, k + R + 1)
    np.testing.assert_allclose(result["displacement_command_1"][0, ramp], expected, atol=1e-15)
    # what the actuator applied is the same ramp (the side's own), to rest at the end
    applied = result["actuator_displacement"][0, ramp]
    np.testing.assert_allclose(applied, expected, atol=1e-15)
    assert result["actuator_displacement"][0, -1] == 0.0
    assert result["displacement_command_1"][0, -1] == 0.0
    # the structure is held where the stop found it: no new force enters it
    for name in ("floor_displacement_1", "floor_displacement_2", "floor_velocity_2"):
        x = result[name][0]
        assert abs(x[k]) > 0.0
        np.testing.assert_array_equal(x[k + 1 :], np.full(R, x[k]))
    # the tick-by-tick loop of the real-time executor (unpaced) stops the same way
    stepped = run_realtime(rths([stroke_limit(limit)]), paced=False)
    for name, signal in result.signals.items():
        np.testing.assert_array_equal(stepped[name], signal, err_msg=name)


def test_a_trip_whose_ramp_the_record_cuts_short_is_still_a_trip() -> None:
    """A trip 2 s of ramp before the end of a 2 s record: the ramp is cut by the record's
    end, the run still reports the limit trip at its tick (a run that tripped never reads
    as completed), and the commands after it are the ramp so far."""
    free = run_virtual(rths([]))
    command = free["displacement_command_1"][0]
    limit = 0.6 * np.abs(command).max()
    test = rths([stroke_limit(limit)])
    test.ramp_time = 2.0
    result = run_virtual(test)
    k = stop_tick(result)
    assert 100 < k < command.size - 1
    assert result.n_steps == command.size
    ticks = round(2.0 / DT)
    j = np.arange(1, command.size - k)
    expected = command[k] * (1.0 - j / ticks)
    np.testing.assert_allclose(result["displacement_command_1"][0, k + 1 :], expected, atol=1e-15)


def loading_test(tmp_path: Path, frequencies: list[str], limit: float) -> Result:
    """The component test of an MR damper stroked by a sine on the numerical table (its
    displacement is its command), with a stroke-command limit and the ramp time RAMP."""
    path = tmp_path / "loading.toml"
    path.write_text(
        f"""
[run]
method = "component_test"
dt = "1 ms"
[loading]
amplitude = "1 cm"
frequency = {frequencies!r}
duration = "3 s"
[specimen]
type = "gavin"
parameters = "eq_4_5"
[control_law]
type = "passive"
current = "1.5 A"
[lab]
type = "numerical"
""".replace("'", '"')
    )
    method = load_test(path).method  # a batch (the frequencies), whose test has no limits
    assert isinstance(method, Batch)
    method.limits = [Limit("stroke", "table_displacement_command", limit, "mm", 1e3)]
    method.member_limits = [method.limits] * method.batch
    method.ramp_time = RAMP
    return run_virtual(method)


def test_a_loading_test_ramps_its_last_command_not_the_scaled_waveform(tmp_path: Path) -> None:
    result = loading_test(tmp_path, ["1 Hz"], 0.007)
    k = stop_tick(result)
    t = np.arange(result.n_steps) * DT
    stroke = 0.01 * np.sin(2 * np.pi * t)  # the loading waveform, 1 cm at 1 Hz
    assert k == int(np.flatnonzero(np.abs(stroke) > 0.007)[0])
    assert result.n_steps == k + R + 1
    ramp = slice(k + 1, k + R + 1)
    expected = closed_form_ramp(stroke[k])
    np.testing.assert_allclose(result["stroke_command"][0, ramp], expected, atol=1e-15)
    np.testing.assert_allclose(result["table_displacement"][0, ramp], expected, atol=1e-15)
    # the rule decided here: not the waveform scaled by the ramp, r_j x(t_{k+j})
    scaled = stroke[ramp] * (1.0 - np.arange(1, R + 1) / R)
    assert np.max(np.abs(result["stroke_command"][0, ramp] - scaled)) > 1e-4
    # the current ramps from 1.5 A to 0 A with the same ramp, in the damper too; the law
    # is held
    for name in ("current_command", "damper_current"):
        np.testing.assert_allclose(result[name][0, ramp], closed_form_ramp(1.5), atol=1e-15)
    desired = result["desired_force"][0]
    np.testing.assert_array_equal(desired[k + 1 :], np.full(R, desired[k]))
    # the rig at rest: the table (its displacement and velocity) and the damper's current
    # at 0 at the end of the record
    for name in ("table_displacement", "table_velocity", "damper_current"):
        assert result[name][0, -1] == 0.0, name


def test_each_member_ramps_from_its_own_last_command(tmp_path: Path) -> None:
    result = loading_test(tmp_path, ["1 Hz", "0.75 Hz"], 0.007)
    t = np.arange(3001) * DT
    for b, f in enumerate((1.0, 0.75)):
        stroke = 0.01 * np.sin(2 * np.pi * f * t)
        k = int(np.flatnonzero(np.abs(stroke) > 0.007)[0])
        command = result["stroke_command"][b]
        np.testing.assert_allclose(
            command[k + 1 : k + R + 1], closed_form_ramp(stroke[k]), atol=1e-15
        )
        assert command[k + R] == 0.0 and np.all(np.isnan(command[k + R + 1 :]))


def test_the_output_of_a_command_must_be_an_output_of_the_method() -> None:
    commands = (Channel("actuator_displacement_command", "m"),)
    outputs = (Channel("displacement_command_1", "m"),)
    vector = stop_vectors(2, 0.2, 1e-3, commands, outputs, ("displacement_command_1",))
    assert vector.shape == (2, 4)
    np.testing.assert_array_equal(vector[0], [200.0, 0.0, 0.0, 0.0])  # R, rest, slot, held
    with pytest.raises(KeyError, match="displacement_command_2"):
        stop_vectors(1, 0.2, 1e-3, commands, outputs, ("displacement_command_2",))
    with pytest.raises(ConfigError, match="one per command"):
        stop_vectors(1, 0.2, 1e-3, commands, outputs, ("a", "b"))
