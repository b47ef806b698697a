"""The interface of an actuator RTHS, common to every numerical substructure.

Whatever steps the numerical substructure — the linear maps of
:mod:`hybridlab.methods.rths`, the nonlinear integrators of
:mod:`hybridlab.methods.nonlinear_rths` or an OpenSees script of
:mod:`hybridlab.methods.rths_opensees` — the physical side is met the same way: one
actuator command and one measured force per experimental device, a measured displacement
of every device where a compensator closes its loop on it, and the same first output
channels (ground acceleration, floor displacements and velocities, command and target of
each device).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, PhysicalSide, channel_index
from hybridlab.control.compensation import Compensator
from hybridlab.errors import ConfigError
from hybridlab.parts import FieldSpec, channels


def interface_indices(
    side: PhysicalSide,
    n_devices: int,
    force_channels: Sequence[str],
    displacement_channels: Sequence[str] | None,
    compensator: Compensator | None,
) -> tuple[list[int], list[int]]:
    """The slots of the measured forces and displacements of ``side``'s measurements.

    Parameters
    ----------
    side
        The physical side: one command channel per device.
    n_devices
        Experimental devices of the numerical substructure.
    force_channels
        One measured force (N) per device.
    displacement_channels
        The measured displacements (m) a compensator uses; ``None``: the side's
        ``actuator_displacement`` when there is one device. Names the side does not
        measure are left out.
    compensator
        The delay compensator, which needs a measured displacement of every device.

    Raises
    ------
    ConfigError
        When the counts of devices, forces, commands or displacements disagree.
    """
    if n_devices < 1 or len(force_channels) != n_devices:
        raise ConfigError(
            "structure",
            n_devices,
            f"one experimental device per force channel ({tuple(force_channels)})",
        )
    if len(side.command_channels) != n_devices:
        raise ConfigError(
            "lab", len(side.command_channels), f"{n_devices} actuator commands, one per device"
        )
    forces = [channel_index(side.measurement_channels, c) for c in force_channels]
    names = [c.name for c in side.measurement_channels]
    if displacement_channels is None:
        displacement_channels = ("actuator_displacement",) if n_devices == 1 else ()
    displacements = [
        channel_index(side.measurement_channels, c) for c in displacement_channels if c in names
    ]
    if compensator is not None and len(displacements) != n_devices:
        raise ConfigError(
            "compensator", compensator.form, "a measured displacement of every device"
        )
    return forces, displacements


INTERFACE_OUTPUTS: tuple[FieldSpec, ...] = (
    ("ground_acceleration", "m/s^2"),
    ("floor_displacement", "m", "floors"),
    ("floor_velocity", "m/s", "floors"),
    ("displacement_command", "m", "devices"),
    ("target_displacement", "m", "devices"),
)
"""The first outputs of every actuator RTHS (a :func:`~hybridlab.parts.layout` over the
counts ``floors`` and ``devices``): the ground acceleration, the displacement and velocity
of each floor, the command and the target of each device."""


def interface_outputs(n_floors: int, n_devices: int) -> tuple[Channel, ...]:
    """The channels of :data:`INTERFACE_OUTPUTS`: ``ground_acceleration`` (m/s²),
    ``floor_displacement_i`` (m) and ``floor_velocity_i`` (m/s) of the ``n_floors``
    floors, ``displacement_command_j`` and ``target_displacement_j`` (m) of each device."""
    return channels(INTERFACE_OUTPUTS, floors=n_floors, devices=n_devices)


def interface_command_outputs(n_devices: int) -> tuple[str | None, ...]:
    """The output recording each device's command: ``displacement_command_j``, which
    follows the ramp of a safe stop (:mod:`hybridlab.engine.safe_stop`)."""
    return tuple(f"displacement_command_{j + 1}" for j in range(n_devices))


@njit(cache=True)
def delayed_forces(
    measured: np.ndarray, p: np.ndarray, forces: int, s: np.ndarray, h0: int, delay: int,
    f_dev: np.ndarray,
) -> None:  # fmt: skip
    """The coupling delay of the interface: ``f_dev[j]`` ← the force of device ``j``
    measured ``delay`` ticks ago (N), the measurement of this tick pushed into its history.

    ``measured[p[forces + j]]`` is device ``j``'s force read at ``t_k``; ``s[h0 :]`` holds
    the forces of ``t_{k−1} … t_{k−n}``, ``n = delay``, one row of ``f_dev.size`` per
    tick, newest first. With ``delay = 0`` the force is this tick's.
    """
    n_dev = f_dev.size
    for j in range(n_dev):
        f_now = measured[int(p[forces + j])]
        if delay == 0:
            f_dev[j] = f_now
            continue
        f_dev[j] = s[h0 + (delay - 1) * n_dev + j]
        for i in range(delay - 1, 0, -1):
            s[h0 + i * n_dev + j] = s[h0 + (i - 1) * n_dev + j]
        s[h0 + j] = f_now
