"""Transfer systems as compiled parts: one dispatch over every registered kind.

Each transfer system registers its kind here, with its kernel beside its code. A kernel
applies the (D/A-converted) command over one sample, loads the specimen and writes its
true state at the end of the sample into ``truth`` (DESIGN "Time and the clock").
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.plants.actuator import IdealActuator, ideal_actuator_step
from hybridlab.plants.delayed_actuator import DelayedActuator, delayed_actuator_step
from hybridlab.plants.eft_shear_frame import ShearFrameLab, shear_frame_step
from hybridlab.plants.eft_table import EFTShakeTable, eft_table_step
from hybridlab.plants.force_actuator import ForceActuator, force_actuator_step
from hybridlab.plants.ifdl import IFDLRig, ifdl_rig_step
from hybridlab.plants.linear_drive import LinearDriveRig, linear_drive_step
from hybridlab.plants.mimo import MimoPlant, mimo_step
from hybridlab.plants.scripted import ScriptedSide, scripted_step
from hybridlab.plants.servo_hydraulic import (
    NonlinearServoHydraulicActuator,
    ServoHydraulicActuator,
    servo_hydraulic_step,
)
from hybridlab.plants.shake_table import ShakeTable, shake_table_step

IFDL_RIG, IDEAL_ACTUATOR, SCRIPTED, SERVO_LINEAR, SERVO_NONLINEAR, DELAYED = range(6)
SHAKE_TABLE = 10
FORCE_ACTUATOR, EFT_TABLE, SHEAR_FRAME = 30, 31, 32
LINEAR_DRIVE = 40
MIMO = 50
TRANSFER_KINDS: dict[type, int] = {
    IFDLRig: IFDL_RIG,
    IdealActuator: IDEAL_ACTUATOR,
    ScriptedSide: SCRIPTED,
    ServoHydraulicActuator: SERVO_LINEAR,
    NonlinearServoHydraulicActuator: SERVO_NONLINEAR,
    DelayedActuator: DELAYED,
    ShakeTable: SHAKE_TABLE,
    ForceActuator: FORCE_ACTUATOR,
    EFTShakeTable: EFT_TABLE,
    ShearFrameLab: SHEAR_FRAME,
    LinearDriveRig: LINEAR_DRIVE,
    MimoPlant: MIMO,
}
"""Python class → kernel code of every transfer system."""

TransferSystem = (
    IFDLRig
    | IdealActuator
    | ScriptedSide
    | ServoHydraulicActuator
    | NonlinearServoHydraulicActuator
    | DelayedActuator
    | ShakeTable
    | ForceActuator
    | EFTShakeTable
    | ShearFrameLab
    | LinearDriveRig
    | MimoPlant
)


@njit(cache=True)
def transfer_step(
    kind: int, k: int, p: np.ndarray, s: np.ndarray,
    specimen: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` of transfer system ``kind`` with specimen ``specimen``."""
    if kind == IFDL_RIG:
        ifdl_rig_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == IDEAL_ACTUATOR:
        ideal_actuator_step(p, s, specimen, sp, ss, command, truth)
    elif kind == SERVO_LINEAR or kind == SERVO_NONLINEAR:
        servo_hydraulic_step(kind - SERVO_LINEAR, p, s, specimen, sp, ss, command, truth)
    elif kind == DELAYED:
        delayed_actuator_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == SHAKE_TABLE:
        shake_table_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == FORCE_ACTUATOR:
        force_actuator_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == EFT_TABLE:
        eft_table_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == SHEAR_FRAME:
        shear_frame_step(k, p, s, specimen, sp, ss, command, truth)
    elif kind == LINEAR_DRIVE:
        linear_drive_step(p, s, specimen, sp, ss, command, truth)
    elif kind == MIMO:
        mimo_step(k, p, s, command, truth)
    else:
        scripted_step(k, p, truth)
