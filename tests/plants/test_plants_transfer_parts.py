"""Transfer systems declare themselves: the generated dispatch reaches each declared kind's
own kernel, the rows follow the declared fields, and an undeclared or late kind fails when
the run is assembled, naming it (``docs/engine.md``, "Adding a part")."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numba import njit
from scipy.linalg import expm

from hybridlab.contracts import Channel
from hybridlab.devices.frame import Frame
from hybridlab.devices.specimen import SPECIMENS
from hybridlab.engine.result import Result
from hybridlab.parts import PLUGINS_VARIABLE, Family, PartError, offsets
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.delayed_actuator import DelayedActuator
from hybridlab.plants.eft_shear_frame import ShearFrameLab
from hybridlab.plants.eft_table import EFTShakeTable
from hybridlab.plants.force_actuator import ForceActuator, ServoHydraulics
from hybridlab.plants.ifdl import IFDLRig, IFDLSlab
from hybridlab.plants.linear_drive import (
    REFERENCE_DRIVE,
    REFERENCE_RIG,
    LinearDrivePlant,
    LinearDriveRig,
)
from hybridlab.plants.mimo import marths_plant
from hybridlab.plants.scripted import ScriptedSide
from hybridlab.plants.sensors import SENSOR_FIELDS, SensorChannel
from hybridlab.plants.servo_hydraulic import (
    NonlinearServoHydraulicActuator,
    ServoHydraulicActuator,
)
from hybridlab.plants.shake_table import ShakeTable
from hybridlab.plants.shaker import VelocityModeShaker
from hybridlab.plants.transfer import transfer_part, transfer_step
from hybridlab.plants.transfer_kind import TRANSFERS, transfer
from hybridlab.plants.virtual_lab import VirtualLab

FIXTURE = Path(__file__).parent / "parts" / "lagged_actuator.py"
DT = 1.0 / 1024

BUILDERS: dict[str, Callable[[], object]] = {
    "delayed_actuator": lambda: DelayedActuator(DT, 2),
    "eft_table": lambda: EFTShakeTable(1000.0, DT),
    "force_actuator": lambda: ForceActuator(ServoHydraulics(), DT, 1000.0),
    "ideal_actuator": lambda: IdealActuator(DT),
    "ifdl_rig": lambda: IFDLRig(
        IFDLSlab(24.853e3, 0.55, 0.0386), 2e3, DT, shaker=VelocityModeShaker(DT)
    ),
    "linear_drive": lambda: LinearDriveRig(
        LinearDrivePlant(REFERENCE_DRIVE, REFERENCE_RIG, 1 / 180, 200.0), DT
    ),
    "mimo": lambda: marths_plant(DT),
    "scripted": lambda: ScriptedSide(
        (Channel("a", "m"), Channel("b", "N")),
        np.arange(8.0).reshape(4, 2) + 1.0,
        (Channel("u", "m"),),
    ),
    "servo_hydraulic": lambda: ServoHydraulicActuator(dt=DT),
    "servo_hydraulic_nonlinear": lambda: NonlinearServoHydraulicActuator(dt=DT),
    "shake_table": lambda: ShakeTable(DT, delay=3 * DT),
    "shear_frame": lambda: ShearFrameLab(
        [1000.0, 800.0], [Frame(stiffness=1.5e6, damping=5e3)] * 2, DT, table=(20.0, 0.7)
    ),
}
"""One model of every transfer kind the package declares."""


def _ticks(step: Callable[..., None], model: object) -> tuple[np.ndarray, np.ndarray]:
    """Truths and final state of 6 ticks of ``step`` (a kernel of the slot's signature)
    on ``model``'s row, with a Kelvin–Voigt specimen and a constant command."""
    _, rows, size = transfer_part(model, 1)
    p, s = rows[0], np.zeros(size)
    sp, ss = np.array([2.0e5, 3.0e3]), np.zeros(1)
    command = np.full(len(model.command_channels), 1e-3)  # type: ignore[attr-defined]
    truth = np.zeros(len(model.truth_channels))  # type: ignore[attr-defined]
    kv = SPECIMENS.code("kelvin_voigt")
    out = []
    for k in range(6):
        step(k, p, s, kv, sp, ss, command, truth)
        out.append(truth.copy())
    return np.array(out), s


def _dispatch(code: int) -> Callable[..., None]:
    """The generated dispatch for kind ``code``, with the kernel's signature."""
    return lambda *args: transfer_step(code, *args)


def test_every_declared_kind_is_built_here() -> None:
    """A kind declared in the package without a model in :data:`BUILDERS` fails here."""
    assert sorted(BUILDERS) == sorted(TRANSFERS.kinds)


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_dispatch_reaches_each_declared_kinds_own_kernel(name: str) -> None:
    """Six ticks through the generated dispatch give exactly what the kind's own kernel
    gives, and the kernel moved its truth."""
    model = BUILDERS[name]()
    kind = TRANSFERS.of(model)
    assert kind.name == name
    code = TRANSFERS.code(name)
    via, state_via = _ticks(_dispatch(code), model)
    own, state_own = _ticks(kind.kernels["step"], model)
    np.testing.assert_array_equal(via, own)
    np.testing.assert_array_equal(state_via, state_own)
    assert np.any(via[-1] != 0.0), "the kernel wrote no truth"


def test_kinds_with_the_same_channels_give_different_truths() -> None:
    """No branch of the dispatch stands in for another: the kinds that share the
    actuator's channels answer the same command with different histories."""
    names = ["delayed_actuator", "ideal_actuator", "servo_hydraulic",
             "servo_hydraulic_nonlinear"]  # fmt: skip
    histories = {n: _ticks(_dispatch(TRANSFERS.code(n)), BUILDERS[n]())[0] for n in names}
    assert len({h.tobytes() for h in histories.values()}) == len(names)


def _at(model: object) -> Any:
    """The index of each declared field of ``model``'s kind."""
    return offsets([(f.name, f.unit, f.size) for f in TRANSFERS.of(model).parameters])


def test_codes_sizes_and_rows_come_from_the_declarations() -> None:
    """Codes are the sorted names; every field has a unit; a packed row has exactly the
    declared fields (more when its last field's length is set by the model); the state the
    lab allocates is the declared size."""
    assert list(TRANSFERS.codes) == sorted(TRANSFERS.kinds)
    for name, build in BUILDERS.items():
        model = build()
        kind = TRANSFERS.of(model)
        assert all(f.unit for f in kind.parameters), name
        at = _at(model)
        assert list(at._fields) == [f.name for f in kind.parameters]
        open_ended = isinstance(kind.parameters[-1].size, str)
        fixed = at[-1] if open_ended else at[-1] + kind.parameters[-1].size
        code, rows, size = transfer_part(model, 3)
        assert code == TRANSFERS.code(name)
        assert rows.shape[0] == 3
        assert rows.shape[1] >= fixed if open_ended else rows.shape[1] == fixed, name
        assert size == kind.state_of(model)


def test_the_named_fields_are_the_values_the_model_packs() -> None:
    """Read by name, the rows hold the model's own values."""
    servo = ServoHydraulicActuator(dt=DT, a3=2.5, moving_mass=31.0, substeps=3)
    at = _at(servo)
    row = transfer_part(servo, 1)[1][0]
    assert (row[at.dt], row[at.substeps], row[at.a3], row[at.moving_mass]) == (
        DT, 3.0, 2.5, 31.0,
    )  # fmt: skip
    table = ShakeTable(DT, frequency=15.0, damping_ratio=0.6, delay=5 * DT)
    at = _at(table)
    row = transfer_part(table, 1)[1][0]
    w = 2 * math.pi * 15.0
    assert (row[at.ideal], row[at.delay_samples], row[at.dt]) == (0.0, 5.0, DT)
    exact = expm(np.array([[0.0, 1.0], [-(w**2), -2 * 0.6 * w]]) * DT)  # x, ẋ held u = 0
    assert [row[at.a11], row[at.a12], row[at.a21], row[at.a22]] == pytest.approx(
        exact.ravel(), rel=1e-12
    )
    sensor = SensorChannel(2.0, 0.1, 5.0, 14)
    assert dict(zip(offsets(SENSOR_FIELDS)._fields, sensor.row(), strict=False)) == {
        "sensitivity": 2.0, "noise_rms": 0.1, "full_scale": 5.0, "bits": 14.0,
    }  # fmt: skip


class Undeclared(IdealActuator):
    """An actuator that never declared itself a transfer system."""


def test_an_undeclared_transfer_system_fails_when_the_lab_is_assembled() -> None:
    lab = VirtualLab(Undeclared(DT))
    with pytest.raises(PartError, match=r"^Undeclared is not a declared transfer part"):
        lab.compiled(1)


@njit(cache=True)
def late_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    truth[0] = command[0]


def test_a_kind_declared_after_the_dispatch_fails_naming_it() -> None:
    declare = transfer("late_actuator", (("dt", "s"),), state_size=0, step=late_step)
    with pytest.raises(PartError, match=r"transfer 'late_actuator' \(Late\) is declared after"):
        declare(type("Late", (), {}))
    assert "late_actuator" not in TRANSFERS.kinds


def test_a_row_that_does_not_match_its_fields_is_refused() -> None:
    family = Family("probe", TRANSFERS.slots, __name__)

    @family.declare("short", (("dt", "s"),), rows=lambda m, b: np.zeros((b, 2)), step=late_step)
    class Short:
        """Packs two values for its one field."""

    with pytest.raises(
        PartError, match=r"^probe 'short': 2 parameter values for the 1 values of the fields dt"
    ):
        family.pack(Short(), 1)


@pytest.mark.slow
def test_a_transfer_system_added_in_one_file_runs_from_toml(tmp_path: Path) -> None:
    """The fixture's lagged actuator, named in HYBRIDLAB_PARTS, in an RTHS test: the
    recorded stroke follows ``x_{k+1} = a x_k + (1 − a) u_k`` of the recorded command
    (the exchange of tick ``k`` returns the state one sample after ``u_k``) and the
    force is ``k x`` of it."""
    tau, k = 4e-3, 2.0e5
    (tmp_path / "lag.toml").write_text(
        f"""
[run]
method = "rths"
dt = "1 ms"
duration = "1 s"
[structure]
type = "sdof"
mass = "10 t"
frequency = "2 Hz"
damping_ratio = "2 %"
[excitation]
type = "sine"
amplitude = "100 gal"
frequency = "2 Hz"
duration = "1 s"
[specimen]
type = "linear_spring"
stiffness = "{k} N/m"
[lab]
type = "lagged_actuator"
time_constant = "{tau * 1e3} ms"
"""
    )
    env = {**os.environ, PLUGINS_VARIABLE: str(FIXTURE)}
    out = tmp_path / "lag.h5"
    run = subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", "run", str(tmp_path / "lag.toml"), "-o",
         str(out)],
        capture_output=True, text=True, env=env, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    signals = Result.load(out).signals
    u = signals["displacement_command_1"][0]
    x, f = signals["actuator_displacement"][0], signals["specimen_force"][0]
    a = math.exp(-1e-3 / tau)
    expected = np.zeros_like(x)
    before = 0.0
    for i in range(x.size):  # row i: the command of tick i and the stroke it leads to
        before = expected[i] = a * before + (1 - a) * u[i]
    assert np.abs(x).max() > 1e-4
    np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f, k * x, rtol=1e-12, atol=1e-9)
    assert np.abs(x - u).max() > 0.02 * np.abs(u).max()  # the lag shows (ω τ = 0.05)
