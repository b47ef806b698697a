"""Actuator RTHS with an OpenSees model as the numerical substructure.

``[run] method = "rths"`` with ``[structure] type = "opensees"``
(:mod:`hybridlab.structures.opensees_model`). The tick is the one of
:mod:`hybridlab.methods.rths` (its steps 1–4: the forces of ``t_{k−n}``, one step of the
substructure with them held, the deformation at each device, its command), with the step
taken by OpenSees' ``analyze(1, dt)`` instead of the compiled one-step map. OpenSees is
Python to this process, so the executor calls :meth:`OpenSeesRTHS.step` once per tick
between its compiled pieces (``begin_tick``, then this step, then the exchange and
``end_tick``), in a virtual run as in a real-time one
(:func:`hybridlab.engine.realtime.run_realtime`).

The script sets the integrator; with Newmark's average acceleration (``integrator(
'Newmark', 0.5, 0.25)``) and ``[run] integrator = "newmark"`` on a native test of the same
structure, the two runs are the same to round-off (``tests/methods/test_rths_opensees.py``).

A displacement-imposed experimental DOF (``(node, dof, "displacement")`` in the script's
``experimental_dofs``) is commanded the explicit prediction ``d_{k+1}`` of
:class:`~hybridlab.structures.opensees_model.OpenSeesSubstructure`: the force measured
one sample later is the specimen's at the displacement the model is then stepped to, so
the coupling carries no lag of one sample and the run is second-order accurate
(``tests/methods/test_rths_opensees_imposed.py``); the model's reaction there is recorded
as ``model_reaction_j``. That force must be the current one: such a test has no coupling
delay.

**Interface energy.** Every tick records ``energy_interface`` (J), the work of the
measured forces on the model's increments at the experimental DOFs, with the sign of the
linear path (:mod:`hybridlab.integrators.substructure`),

    E_F,k = Σ_{i≤k} Σ_j (d_j,i − d_j,i−1) f̄_j,i,

``d_j`` the model's displacement at DOF ``j`` (``nodeDisp``). At a force-imposed DOF
``f̄_j,i = f_j,i``, the force the step to ``t_i`` holds (the linear path's quadrature: the
work the step applies); at a displacement-imposed DOF the forces are measured at the
imposed displacements, ``f_j,i`` at ``d_j,i``, so the step's work is their trapezoid,
``f̄_j,i = (f_j,i−1 + f_j,i)/2``. ``E_F`` is positive when the physical side takes
energy out of the model,
falling when a lagging side feeds energy in (the usual online stability indicator). The
balance error is not recorded: it needs the model's kinetic, damping and strain energies,
which OpenSees keeps inside its elements and does not report to openseespy in general
(a script's materials, damping and constraints are its own), and the input energy at the
model's masses, which only the script knows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Limit, PhysicalSide
from hybridlab.control.compensation import Compensator, compensator_step
from hybridlab.errors import ConfigError
from hybridlab.methods.rths_interface import (
    INTERFACE_OUTPUTS,
    interface_command_outputs,
    interface_indices,
    interface_outputs,
)
from hybridlab.parts import FieldSpec, starts
from hybridlab.structures.opensees_model import OpenSeesScript, OpenSeesSubstructure

OPENSEES_OUTPUTS: tuple[FieldSpec, ...] = (
    *INTERFACE_OUTPUTS,
    ("model_reaction", "N", "imposed"),
    ("energy_interface", "J"),
)
"""The outputs of :meth:`OpenSeesRTHS.step`: those of every actuator RTHS, the model's
reaction at each displacement-imposed device (named by the device's number) and the
interface work."""


class OpenSeesRTHS:
    """Displacement-controlled actuator RTHS on an OpenSees model (module docstring).

    Parameters
    ----------
    model
        The openseespy script; run when the test is built (to check it and count its
        experimental DOFs) and again when the run starts.
    dt
        Time step (s).
    ground_acceleration
        ``(N,)`` ground acceleration (m/s²) at the samples.
    side
        The physical side: one displacement command per experimental DOF, in their order.
    force_channels
        The measurement channel of each device's restoring force.
    limits, ramp_time
        Trip limits the executor checks every tick; the ramp-down (s).
    compensator
        The command's compensator (each device its own state), or ``None``.
    displacement_channels
        The measured displacement of each device (for a compensator with feedback).
    coupling_delay
        ``n`` (samples): the step to ``t_k`` holds the forces measured at ``t_{k−n}``.
    """

    name = "rths"
    summary = (
        ("floor_displacement_1", 1e3, "mm"),
        ("specimen_force", 1e-3, "kN"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.rths_opensees", "python_step", "python_reset")
    """The compiled method step of the generated loop: none, the step is :meth:`step`."""
    stepped_in_python = True
    batch = 1
    integrators: tuple = ()
    """No native integrator for the executor's guards: the script's own integrates."""

    def __init__(
        self,
        model: OpenSeesScript,
        dt: float,
        ground_acceleration: np.ndarray,
        side: PhysicalSide,
        force_channels: Sequence[str] = ("specimen_force",),
        limits: Sequence[Limit] = (),
        ramp_time: float = 0.2,
        *,
        compensator: Compensator | None = None,
        displacement_channels: Sequence[str] | None = None,
        coupling_delay: int = 0,
    ) -> None:
        if isinstance(coupling_delay, bool) or not isinstance(coupling_delay, int):
            raise ConfigError("coupling_delay", coupling_delay, "a whole number of samples")
        if coupling_delay < 0:
            raise ConfigError("coupling_delay", coupling_delay, "0 or more samples")
        self.model = model
        self.dt = float(dt)
        self.excitation = np.atleast_2d(np.asarray(ground_acceleration, dtype=float))
        if self.excitation.shape[0] != 1:
            raise ConfigError("excitation", self.excitation.shape, "one ground motion")
        self.n_steps = self.excitation.shape[1]
        self.substructure = model.start(self.dt, self.excitation[0])
        n_dev = self.substructure.n_devices
        self.force_index, self.displacement_index = interface_indices(
            side, n_dev, force_channels, displacement_channels, compensator
        )
        self.side = side
        self.compensator = compensator
        self.coupling_delay = coupling_delay
        self.limits = list(limits)
        self.ramp_time = ramp_time
        imposed = self.substructure.imposed
        if imposed and coupling_delay:
            raise ConfigError(
                "partition.coupling_delay",
                coupling_delay,
                "0 with a displacement-imposed DOF (its equation of motion takes the force "
                "measured at the displacement just commanded)",
            )
        if imposed:
            self.substructure.check_imposed()
        n = len(self.substructure.response)
        self.output_channels = (
            *interface_outputs(n, n_dev),
            *(Channel(f"model_reaction_{j + 1}", "N") for j in imposed),
            Channel("energy_interface", "J"),
        )
        # where each of the OPENSEES_OUTPUTS starts
        self.out = starts(OPENSEES_OUTPUTS, floors=n, devices=n_dev, imposed=len(imposed))
        self.command_outputs: tuple[str | None, ...] = interface_command_outputs(n_dev)
        self.attributes: dict[str, object] = {
            "dof_names": [f"node {node} dof {dof}" for node, dof in self.substructure.response],
            "opensees_script": str(model.script),
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = getattr(self.side, "title", "remote physical side")
        return f"actuator RTHS, OpenSees model {self.model.script.name}, {lab}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """No compiled method parameters or state (the step is :meth:`step`)."""
        return np.zeros((1, 1)), 1

    def open(self) -> None:
        """The model built afresh at rest, no force measured yet (before the first tick)."""
        self.substructure = self.model.start(self.dt, self.excitation[0])
        n_dev = self.substructure.n_devices
        self.history = np.zeros((self.coupling_delay, n_dev))
        self.f_dev = np.zeros(n_dev)
        comp = self.compensator
        self.compensator_row = comp.row() if comp else np.zeros(1)
        self.compensator_state = np.zeros((n_dev, comp.state_size if comp else 1))
        self.interface_energy = 0.0
        self.f_previous = np.zeros(n_dev)

    def step(self, k: int, measured: np.ndarray, command: np.ndarray, out: np.ndarray) -> None:
        """Tick ``k`` (:func:`hybridlab.methods.rths.rths_step`'s steps 1–4); ``measured``
        is the exchange of ``k − 1``."""
        sub: OpenSeesSubstructure = self.substructure
        n_dev = sub.n_devices
        now = measured[self.force_index]  # step 1: the forces of t_{k−n}, each in its slot
        if self.coupling_delay == 0:
            self.f_dev[:] = now
        else:
            self.f_dev[:] = self.history[-1]
            self.history[1:] = self.history[:-1]
            self.history[0] = now
        if k > 0:  # step 2, and its interface work (module docstring)
            before = sub.displacements()
            sub.advance(self.f_dev)
            work = self.f_dev.copy()
            imposed = sub.imposed
            work[imposed] = 0.5 * (self.f_previous[imposed] + self.f_dev[imposed])
            self.interface_energy += float((sub.displacements() - before) @ work)
        self.f_previous[:] = self.f_dev
        at = self.out
        for j in range(n_dev):
            d, v, a = sub.device(j)
            if self.compensator is not None:  # steps 3–4
                xm = float(measured[self.displacement_index[j]])
                state = self.compensator_state[j]
                command[j] = compensator_step(self.compensator_row, state, d, v, a, xm)
            else:
                command[j] = d
            out[at.displacement_command + j] = command[j]
            out[at.target_displacement + j] = d
        out[at.ground_acceleration] = self.excitation[0, k]
        x_all, v_all = sub.response_state()
        out[at.floor_displacement : at.floor_velocity] = x_all
        out[at.floor_velocity : at.displacement_command] = v_all
        for i, j in enumerate(sub.imposed):
            out[at.model_reaction + i] = sub.reaction[j]
        out[at.energy_interface] = self.interface_energy


@njit(cache=True)
def python_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """The compiled method step of a method stepped in Python: nothing (its
    :meth:`OpenSeesRTHS.step` follows ``begin_tick``)."""


@njit(cache=True)
def python_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Nothing to reset here (:meth:`OpenSeesRTHS.open` does)."""
