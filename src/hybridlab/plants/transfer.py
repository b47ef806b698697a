"""Transfer systems as compiled parts: the dispatch generated over every declared kind.

Every transfer system declares itself beside its model
(:mod:`hybridlab.plants.transfer_kind` gives the contract and the decorator); this module
imports the modules that declare the package's kinds and exposes the dispatch generated
over every declared kind (:meth:`hybridlab.parts.Family.generate`):

- ``transfer_step(kind, k, p, s, specimen, sp, ss, command, truth)``: tick ``k`` of the
  transfer system of kind ``kind`` loading the specimen of kind ``specimen``;

with ``kind`` the code :data:`TRANSFERS` gives the system's class. The static imports
below are also what puts those modules in the kernel cache's stamp of every kernel that
calls the dispatch.
"""

from __future__ import annotations

import numpy as np

from hybridlab.plants import actuator as actuator
from hybridlab.plants import delayed_actuator as delayed_actuator
from hybridlab.plants import eft_shear_frame as eft_shear_frame
from hybridlab.plants import eft_table as eft_table
from hybridlab.plants import force_actuator as force_actuator
from hybridlab.plants import ifdl as ifdl
from hybridlab.plants import linear_drive as linear_drive
from hybridlab.plants import mimo as mimo
from hybridlab.plants import scripted as scripted
from hybridlab.plants import servo_hydraulic as servo_hydraulic
from hybridlab.plants import shake_table as shake_table
from hybridlab.plants.transfer_kind import TRANSFERS

transfer_step = TRANSFERS.generate(__file__).transfer_step


def transfer_part(model: object, batch: int) -> tuple[int, np.ndarray, int]:
    """Kind code, per-member parameter rows ``(B, P)`` and state size of a transfer
    system.

    Raises
    ------
    hybridlab.parts.PartError
        When the model's class is not a declared transfer-system kind, naming it.
    """
    code, rows = TRANSFERS.pack(model, batch)
    return code, rows, TRANSFERS.of(model).state_of(model)
