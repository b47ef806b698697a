"""Actuator-based real-time hybrid simulation (RTHS) in displacement control.

The structure is split at its experimental DOFs: the numerical substructure (mass, damping
and the stiffness of everything but the specimen) is integrated step by step; each
specimen is loaded by an actuator that imposes the numerical substructure's deformation at
its device, and the measured restoring force goes back into the model (OpenFresco's
element / setup / control / site split, with the identity as the setup: the command is
the deformation itself). Each tick:

1. take the specimen forces measured at the previous tick, ``f(k−1)`` — one sample of lag,
   as in every real-time hybrid test (DESIGN "Time and the clock");
2. integrate the numerical substructure from ``t_{k−1}`` to ``t_k`` with those forces held,
   each in its own device slot;
3. pick up the deformation ``d_j = Γ_jᵀ x`` at each device;
4. command each actuator to ``d_j`` (the identity interface transform);
5. the physical side applies the commands and returns the measured forces.

Holding the force measured one sample earlier over the step is a first-order coupling:
against the fully numerical structure the error falls in proportion to ``dt``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Limit, Pack, PhysicalSide, channel_index
from hybridlab.errors import ConfigError
from hybridlab.integrators import StructureIntegrator
from hybridlab.integrators.substructure import (
    NumericalSubstructure,
    as_excitation,
    device_response,
    dof_displacement,
    dof_velocity,
    substructure_advance,
    substructure_reset,
)

FIELDS = ("n_dof", "n_devices", "forces", "structure", "structure_state")
P_NDOF, P_NDEV, P_FORCES, P_STRUCT, P_SSTATE = range(5)


class RTHSTest:
    """Displacement-controlled actuator RTHS (module docstring) as a compiled part.

    Parameters
    ----------
    integrators
        Integrator of the numerical substructure (one, or one per batch member); its
        devices are the experimental DOFs, in the order of ``force_channels``.
    ground_acceleration
        ``(N,)`` or ``(B, N)`` ground acceleration (m/s²) at the samples.
    side
        The physical side: one displacement command per device, in device order, and the
        measured force of each.
    force_channels
        The measurement channel of each device's restoring force.
    batch
        Number of parallel runs ``B``.
    limits
        Trip limits the executor checks every tick; ``ramp_time`` (s) of the ramp-down.
    """

    name = "rths"
    summary = (
        ("floor_displacement_1", 1e3, "mm"),
        ("specimen_force", 1e-3, "kN"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.rths", "rths_step", "rths_reset")

    def __init__(
        self,
        integrators: Sequence[StructureIntegrator],
        ground_acceleration: np.ndarray,
        side: PhysicalSide,
        force_channels: Sequence[str] = ("specimen_force",),
        batch: int = 1,
        limits: Sequence[Limit] = (),
        ramp_time: float = 0.2,
    ) -> None:
        self.numerical = NumericalSubstructure(integrators, batch)
        n_dev = self.numerical.n_devices
        if n_dev < 1 or len(force_channels) != n_dev:
            raise ConfigError(
                "structure", n_dev, f"one experimental device per force channel ({force_channels})"
            )
        if len(side.command_channels) != n_dev:
            raise ConfigError(
                "lab", len(side.command_channels), f"{n_dev} actuator commands, one per device"
            )
        self.excitation = as_excitation(ground_acceleration, batch)
        self.n_steps = self.excitation.shape[1]
        self.dt = self.numerical.dt
        self.side = side
        self.batch = batch
        self.force_index = [channel_index(side.measurement_channels, c) for c in force_channels]
        self.limits = list(limits)
        self.ramp_time = ramp_time
        n = self.numerical.n
        self.output_channels = (
            Channel("ground_acceleration", "m/s^2"),
            *(Channel(f"floor_displacement_{i + 1}", "m") for i in range(n)),
            *(Channel(f"floor_velocity_{i + 1}", "m/s") for i in range(n)),
            *(Channel(f"displacement_command_{j + 1}", "m") for j in range(n_dev)),
        )
        self.integrators = list(integrators)
        self.attributes: dict[str, object] = {
            "dof_names": list(self.numerical.structure.dof_names)
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = getattr(self.side, "title", "remote physical side")
        return f"actuator RTHS, {self.numerical.n}-DOF numerical substructure, {lab}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`rths_step`."""
        pack = Pack(FIELDS, self.batch)
        n_dev = self.numerical.n_devices
        pack.add("n_dof", self.numerical.n)
        pack.add("n_devices", n_dev)
        pack.add("forces", np.array(self.force_index, dtype=float), (n_dev,))
        pack.add_block("structure", self.numerical.parameters)
        pack.add("structure_state", 2 * n_dev)
        return pack.array(), 2 * n_dev + self.numerical.state_size


@njit(cache=True)
def rths_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Numerical substructure at rest, no force measured yet."""
    s[:] = 0.0
    substructure_reset(p[int(p[P_STRUCT]) :], s[int(p[P_SSTATE]) :], ag[0])


@njit(cache=True)
def rths_step(
    k: int, scale: float, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring, steps 1–4); ``measured`` is the exchange of ``k − 1``.

    After a limit trip (``scale < 1``) the structure is held and the last commands are
    ramped to zero. State: ``[f_dev (n_dev), last command (n_dev), structure…]``.
    """
    n, n_dev = int(p[P_NDOF]), int(p[P_NDEV])
    ps, ss = p[int(p[P_STRUCT]) :], s[int(p[P_SSTATE]) :]
    f_dev = s[:n_dev]
    forces = int(p[P_FORCES])
    if scale == 1.0 and k > 0:  # steps 1–2: forces of tick k−1, each in its own slot
        for j in range(n_dev):
            f_dev[j] = measured[int(p[forces + j])]
        substructure_advance(ps, ss, ag[k - 1], ag[k], f_dev)
    for j in range(n_dev):
        if scale == 1.0:  # steps 3–4: the deformation at each device is its command
            s[n_dev + j] = device_response(ps, ss, j)[0]
        command[j] = s[n_dev + j] * scale
    out[0] = ag[k]
    for i in range(n):
        out[1 + i] = dof_displacement(ss, i)
        out[1 + n + i] = dof_velocity(ps, ss, i)
    for j in range(n_dev):
        out[1 + 2 * n + j] = command[j]
