"""Characterisation of the IFDL shaker on the rig, 000 §4.4.1 and §5.3.

Two experiments of the dissertation drive the shaker alone (the slab and the specimen
attached, no numerical structure):

- **open loop** (§4.4.1): a band-limited white-noise *command voltage* goes straight to the
  servo driver in velocity-control mode; the measured relative velocity of the shaker mass
  gives the transfer function Eq. (4.7);
- **closed loop** (§5.3, Fig. 5.14): a band-limited white-noise *velocity command* goes
  through the PID + band-pass compensation of Fig. 4.20; command against realised velocity
  gives the compensated transfer function ``H_io`` of Eq. (4.8).
"""

from __future__ import annotations

import numpy as np

from hybridlab.engine.physical_side import PhysicalSide
from hybridlab.engine.recorder import Recorder
from hybridlab.engine.result import Event
from hybridlab.errors import ConfigError
from hybridlab.methods.ifdl import Compensator, sensor_reading

CHARACTERISATION_SIGNALS: dict[str, str] = {
    "shaker_velocity_command": "m/s",
    "shaker_command_voltage": "V",
}


class ShakerCharacterisation:
    """Drive the shaker with a prescribed command, open or closed loop.

    Parameters
    ----------
    lab
        A lab that takes ``shaker_command_voltage``.
    command
        ``(N,)`` or ``(B, N)``: the command voltage (V) in open loop, the velocity command
        (m/s) in closed loop.
    dt
        Sample time (s).
    compensator
        ``None`` for the open-loop test; the Fig. 4.20 compensator for the closed loop.
    batch
        Number of parallel runs ``B``.
    """

    name = "shaker_characterisation"

    def __init__(
        self,
        lab: PhysicalSide,
        command: np.ndarray,
        dt: float,
        compensator: Compensator | None = None,
        batch: int = 1,
    ) -> None:
        if "shaker_command_voltage" not in lab.command_channels:
            raise ConfigError("lab.type", "ideal", "a lab with a shaker ('ifdl')")
        cmd = np.atleast_2d(np.asarray(command, dtype=float))
        self.lab = lab
        self.command_signal = np.broadcast_to(cmd, (batch, cmd.shape[1]))
        self.n_steps = cmd.shape[1]
        self.dt = dt
        self.compensator = compensator
        self.batch = batch
        self.signal_units = {**CHARACTERISATION_SIGNALS, **lab.measurement_channels}
        self.attributes: dict[str, object] = {"loop": "open" if compensator is None else "closed"}

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        loop = "open loop (command voltage)" if self.compensator is None else "closed loop"
        return f"IFDL shaker characterisation, {loop}"

    @property
    def events(self) -> list[Event]:
        """Events of the physical side (saturation, …)."""
        return list(getattr(self.lab, "events", []))

    def reset(self) -> None:
        """Rig and shaker at rest."""
        self.measurement = self.lab.reset(self.batch)
        if self.compensator is not None:
            self.compensator.reset(self.batch)

    def step(self, k: int, recorder: Recorder) -> None:
        """Tick ``k``: command → (compensation) → voltage → shaker → measurement."""
        m = self.measurement
        command = self.command_signal[:, k]
        if self.compensator is None:
            voltage = command
            velocity_command = np.zeros(self.batch)
        else:
            velocity_command = command
            voltage = self.compensator.step(
                command,
                sensor_reading(m, "shaker_relative_velocity"),
                sensor_reading(m, "shaker_relative_displacement"),
            )
        zero = np.zeros(self.batch)
        self.measurement = m = self.lab.exchange(
            k, {"shaker_command_voltage": voltage, "damper_current": zero}
        )
        sample = {"shaker_velocity_command": velocity_command, "shaker_command_voltage": voltage}
        sample.update({k2: v for k2, v in m.items() if k2 in self.signal_units})
        recorder.record(k, sample)
