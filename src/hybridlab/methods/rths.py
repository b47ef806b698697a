"""Actuator-based real-time hybrid simulation (RTHS) in displacement control.

The structure is split at its experimental DOFs: the numerical substructure (mass, damping
and the stiffness of everything but the specimen) is integrated step by step; each
specimen is loaded by an actuator that imposes the numerical substructure's deformation at
its device, and the measured restoring force goes back into the model (OpenFresco's
element / setup / control / site split, with the identity as the setup: the command is
the deformation itself). Each tick:

1. take the specimen forces measured ``n`` samples before ``t_k``, ``f(t_{k−n})``, with
   ``n`` the *coupling delay* (below);
2. integrate the numerical substructure from ``t_{k−1}`` to ``t_k`` with those forces held,
   each in its own device slot;
3. pick up the deformation ``d_j = Γ_jᵀ x`` at each device (the target) with its rate and
   acceleration;
4. command each actuator to ``u_j = compensator(d_j, ḋ_j, d̈_j, x_m,j)``
   (:mod:`hybridlab.control.compensation`; without one, ``u_j = d_j``, the identity
   interface transform), ``x_m,j`` the measured displacement of tick ``k − 1``;
5. the physical side applies the commands and returns the measured forces.

The exchange of tick ``k − 1`` returns what the sensors read one sample after its command,
at ``t_k`` (DESIGN "Time and the clock"). With the coupling delay ``n = 0`` (the default)
that reading is used at once: the step ``t_{k−1} → t_k`` holds ``f(t_k)``, the force the
command of tick ``k − 1`` produced — a first-order coupling: against the fully numerical
structure the error falls in proportion to ``dt``. ``n > 0`` uses ``f(t_{k−n})``, kept in
a shift register of ``n`` samples per device; the RTHS benchmark's distributed model
feeds the measured force through a unit delay behind its discrete loop, which is
``n = 2`` here (``rths_benchmark.md`` "Partition": the step ``k → k+1`` uses the force of
tick ``k − 1``). Which ``n`` a real controller can realise is derived in ``docs/rths.md``.

Any linear structure of the core is the numerical substructure, integrated by any
integrator of :mod:`hybridlab.integrators` (all are explicit or unconditionally stable and
non-iterative for a linear structure: a fixed one-step map). Optionally a *reference*
structure — the whole structure simulated numerically under the same ground motion, e.g.
the benchmark's full frame — is stepped beside it and recorded as
``reference_displacement_i`` for the tracking and response criteria
(:mod:`hybridlab.analysis.rths`).

``[run] method = "rths"`` builds the test from ``[structure]`` (the whole structure, its
devices the experimental DOFs), ``[specimen]``, ``[lab]``, ``[compensator]``,
``[partition]`` and ``[limits]``. With ``[partition] remove_specimen = true`` the
numerical substructure is the structure minus the specimen's linear part (its stiffness
and damping) and the lab's moving mass at the experimental DOFs, and the structure itself
is the reference (the benchmark's ``M_n = M − diag(m_e, 0, 0)``, likewise ``C_n, K_n``).
``[partition] coupling_delay`` is ``n`` (samples, default 0). Every tick records the
energy balance of the numerical substructure (``energy_input``, ``energy_kinetic``,
``energy_damping``, ``energy_strain``, ``energy_interface``, ``energy_balance_error``, J;
:mod:`hybridlab.integrators.substructure`; ``[run] energy = false`` leaves them out):
``energy_interface`` is the work of the held measured forces on the substructure's
increments ``Δd_j`` at the devices, growing negative when a lagging physical side feeds
energy into the structure. With ``[structure] type =
"opensees"`` the numerical substructure is an OpenSees model stepped by OpenSees itself
(:mod:`hybridlab.methods.rths_opensees`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from hybridlab.contracts import Limit, Pack, PhysicalSide
from hybridlab.control.compensation import Compensator, compensator_step
from hybridlab.devices.specimen import KelvinVoigt, LinearSpring
from hybridlab.devices.viscous import LinearViscousDamper
from hybridlab.errors import ConfigError
from hybridlab.integrators import StructureIntegrator
from hybridlab.integrators.config_types import integrator_for
from hybridlab.integrators.substructure import (
    ENERGIES,
    NumericalSubstructure,
    ahead_advance,
    ahead_displacements,
    ahead_reset,
    ahead_state_size,
    as_excitation,
    device_response,
    dof_displacements,
    dof_velocities,
    substructure_advance,
    substructure_energies,
    substructure_reset,
)
from hybridlab.integrators.substructure import P as SUB
from hybridlab.methods import nonlinear_rths
from hybridlab.methods.rths_interface import (
    INTERFACE_OUTPUTS,
    delayed_forces,
    interface_command_outputs,
    interface_indices,
)
from hybridlab.parts import FieldSpec, channels, layout, offsets, slot
from hybridlab.registry import (
    Context,
    Field,
    excitation_samples,
    method,
    read_limits,
)
from hybridlab.structures.linear import LinearStructure
from hybridlab.structures.nonlinear import NonlinearStructure

FIELDS = (
    ("n_dof", "1"), ("n_devices", "1"), ("forces", "1"), ("displacements", "1"),
    ("compensated", "1"), ("compensator_size", "1"), ("n_reference", "1"),
    ("coupling_delay", "1"), ("history", "1"), ("structure", "1"), ("structure_state", "1"),
    ("compensator", "1"), ("compensator_state", "1"), ("reference", "1"),
    ("reference_state", "1"),
)  # fmt: skip
"""The header of :func:`rths_step`'s row (:class:`~hybridlab.contracts.Pack`): the DOFs
and devices, where each device's force and displacement channel indices start, whether a
compensator is fitted and its state size, the reference's DOFs, the coupling delay
(samples), where the forces of ``t_{k−1} … t_{k−n}`` start in the state, then where each
block starts: the substructure's row and state, the compensator's row and states, the
reference's row and state."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.coupling_delay]``)."""
RTHS_OUTPUTS: tuple[FieldSpec, ...] = (
    *INTERFACE_OUTPUTS,
    ("reference_displacement", "m", "references"),
    *((f"energy_{name}", "J") for name in ENERGIES),
)
"""The outputs of :func:`rths_step`: those of every actuator RTHS, the reference
structure's displacements, the substructure's energies (left out with ``energy = false``,
the last fields)."""
OUT = layout(RTHS_OUTPUTS, ("floors", "devices", "references"))
"""Where the :data:`RTHS_OUTPUTS` start for ``(n, n_dev, n_ref)``."""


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
    compensator
        The command's compensator (one for all devices, each with its own state); ``None``
        commands the target itself.
    displacement_channels
        The measurement channel of each device's displacement (for a compensator with
        feedback or adaptation); default ``actuator_displacement`` when the side has it.
    reference
        Integrators of the reference structure (one, or one per member), stepped without
        device forces and recorded as ``reference_displacement_i``.
    coupling_delay
        ``n`` (samples): the step to ``t_k`` holds the forces measured at ``t_{k−n}``
        (module docstring); 0 uses each reading at once, 2 is the RTHS benchmark's loop.
    energy
        Record the energy balance of the numerical substructure (``[run] energy``,
        default on).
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
        *,
        compensator: Compensator | None = None,
        displacement_channels: Sequence[str] | None = None,
        reference: Sequence[StructureIntegrator] = (),
        coupling_delay: int = 0,
        energy: bool = True,
    ) -> None:
        if isinstance(coupling_delay, bool) or not isinstance(coupling_delay, int):
            raise ConfigError("coupling_delay", coupling_delay, "a whole number of samples")
        if coupling_delay < 0:
            raise ConfigError("coupling_delay", coupling_delay, "0 or more samples")
        self.coupling_delay = coupling_delay
        self.numerical = NumericalSubstructure(integrators, batch, energy=energy)
        n_dev = self.numerical.n_devices
        self.force_index, self.displacement_index = interface_indices(
            side, n_dev, force_channels, displacement_channels, compensator
        )
        self.excitation = as_excitation(ground_acceleration, batch)
        self.n_steps = self.excitation.shape[1]
        self.dt = self.numerical.dt
        self.side = side
        self.batch = batch
        self.compensator = compensator
        self.reference = (
            NumericalSubstructure(reference, batch, energy=False) if reference else None
        )
        self.limits = list(limits)
        self.ramp_time = ramp_time
        n = self.numerical.n
        n_ref = self.reference.n if self.reference else 0
        recorded = RTHS_OUTPUTS if energy else RTHS_OUTPUTS[: -len(ENERGIES)]
        self.output_channels = channels(recorded, floors=n, devices=n_dev, references=n_ref)
        self.command_outputs: tuple[str | None, ...] = interface_command_outputs(n_dev)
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
        pack = Pack(tuple(name for name, _ in FIELDS), self.batch)
        n_dev = self.numerical.n_devices
        pack.add("n_dof", self.numerical.n)
        pack.add("n_devices", n_dev)
        pack.add("forces", np.array(self.force_index, dtype=float), (n_dev,))
        disp = self.displacement_index or [-1] * n_dev
        pack.add("displacements", np.array(disp, dtype=float), (n_dev,))
        comp = self.compensator
        c_size = comp.state_size if comp else 0
        pack.add("compensated", float(comp is not None))
        pack.add("compensator_size", c_size)
        ref = self.reference
        pack.add("n_reference", ref.n if ref else 0)
        pack.add("coupling_delay", self.coupling_delay)
        pack.add_block("structure", self.numerical.parameters)
        row = comp.row() if comp else np.zeros(1)
        pack.add_block("compensator", np.broadcast_to(row, (self.batch, row.size)).copy())
        pack.add_block("reference", ref.parameters if ref else np.zeros((self.batch, 1)))
        history = 2 * n_dev + (ref.n_devices if ref else 0)
        pack.add("history", history)
        head = history + self.coupling_delay * n_dev
        size = head + self.numerical.state_size
        pack.add("structure_state", head)
        pack.add("compensator_state", size)
        size += n_dev * c_size
        pack.add("reference_state", size)
        size += ahead_state_size(ref) if ref else 0
        return pack.array(), size


@njit(cache=True)
def rths_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Numerical substructure (and reference) at rest, no force measured yet."""
    s[:] = 0.0
    substructure_reset(p[int(p[P.structure]) :], s[int(p[P.structure_state]) :], ag[0])
    if p[P.n_reference] > 0:
        ahead_reset(p[int(p[P.reference]) :], s[int(p[P.reference_state]) :], ag[0])


@njit(cache=True)
def rths_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring, steps 1–4); ``measured`` is the exchange of ``k − 1``.

    State: ``[f_dev (n_dev), command (n_dev), zero forces of the reference, forces of
    t_{k−1} … t_{k−n} (n × n_dev), structure…, compensator of each device…,
    reference…]``. The energies of the substructure are recorded last.
    """
    n, n_dev = int(p[P.n_dof]), int(p[P.n_devices])
    ps, ss = p[int(p[P.structure]) :], s[int(p[P.structure_state]) :]
    f_dev = s[:n_dev]
    forces, disp = int(p[P.forces]), int(p[P.displacements])
    n_ref = int(p[P.n_reference])
    counts = (n, n_dev, n_ref)
    target = slot(OUT.target_displacement, counts)
    delay, h0 = int(p[P.coupling_delay]), int(p[P.history])
    delayed_forces(measured, p, forces, s, h0, delay, f_dev)  # step 1: the forces of t_{k−n}
    if k > 0:  # step 2
        substructure_advance(ps, ss, ag[k - 1], ag[k], f_dev)
        if n_ref > 0:
            pr, sr = p[int(p[P.reference]) :], s[int(p[P.reference_state]) :]
            ahead_advance(pr, sr, ag, k, s[2 * n_dev : int(p[P.history])])
    pc = p[int(p[P.compensator]) :]
    c_size, c0 = int(p[P.compensator_size]), int(p[P.compensator_state])
    for j in range(n_dev):
        d, v, a = device_response(ps, ss, j)
        if p[P.compensated] > 0.0:  # steps 3–4: the command for the deformation at each device
            xm = measured[int(p[disp + j])]
            sc = s[c0 + j * c_size : c0 + (j + 1) * c_size]
            s[n_dev + j] = compensator_step(pc, sc, d, v, a, xm)
        else:
            s[n_dev + j] = d
        command[j] = s[n_dev + j]
        out[target + j] = d
    out[slot(OUT.ground_acceleration, counts)] = ag[k]
    x, v = slot(OUT.floor_displacement, counts), slot(OUT.floor_velocity, counts)
    dof_displacements(ps, ss, out[x : x + n])
    dof_velocities(ps, ss, out[v : v + n])
    at = slot(OUT.displacement_command, counts)
    for j in range(n_dev):
        out[at + j] = command[j]
    if n_ref > 0:
        pr, sr = p[int(p[P.reference]) :], s[int(p[P.reference_state]) :]
        at = slot(OUT.reference_displacement, counts)
        ahead_displacements(pr, sr, out[at : at + n_ref])
    if ps[SUB.energy] > 0.0:
        at = slot(OUT.energy_input, counts)
        substructure_energies(ps, ss, out[at : at + len(ENERGIES)])


def linear_part(specimen: object) -> tuple[float, float]:
    """``(k, c)`` of a linear specimen (N/m, N·s/m): spring, dashpot or both."""
    if isinstance(specimen, LinearSpring):
        return float(specimen.stiffness), 0.0
    if isinstance(specimen, KelvinVoigt):
        return float(specimen.stiffness), float(specimen.damping)
    if isinstance(specimen, LinearViscousDamper):
        return 0.0, float(specimen.c)
    raise ConfigError(
        "partition.remove_specimen",
        True,
        "a linear specimen (linear_spring, kelvin_voigt or viscous) to remove",
    )


def split_structure(
    structure: LinearStructure, mass: float, damping: float, stiffness: float
) -> LinearStructure:
    """The numerical substructure: ``structure`` minus ``Γ diag(m, c, k) Γᵀ`` at its
    devices (kg, N·s/m, N/m); the benchmark's ``M_n = M − diag(m_e, 0, 0)``, likewise
    ``C_n``, ``K_n`` (``rths_benchmark.md`` "Partition").

    The ground still loads the whole mass: the measured force ``m ẍ + c ẋ + k x`` is
    relative (the actuator stands on the strong floor), so the split equation is
    ``M_n ẍ + C_n ẋ + K_n x = −M ι ẍ_g − Γ f``, and the substructure's influence vector is
    ``ι_n = M_n⁻¹ M ι`` (the benchmark's ``B = −M_n⁻¹ M ι``). With ``ι`` kept, the
    numerical floors would miss ``m ẍ_g`` and J4 of case 1 falls by 0.55 %.
    """
    g = structure.devices @ structure.devices.T
    numerical_mass = structure.mass - mass * g
    return LinearStructure(
        mass=numerical_mass,
        damping=structure.damping - damping * g,
        stiffness=structure.stiffness - stiffness * g,
        influence=np.linalg.solve(numerical_mass, structure.mass @ structure.influence).astype(
            np.float64, copy=False
        ),
        devices=structure.devices,
        dof_names=structure.dof_names,
        device_names=structure.device_names,
    )


@method(
    "rths",
    ("structure", "excitation", "specimen", "lab", "compensator", "partition", "limits"),
)
def _from_toml(ctx: Context) -> Any:
    """``[run] method = "rths"``: one batch member of an actuator RTHS (module docstring);
    a nonlinear ``[structure]`` is :mod:`hybridlab.methods.nonlinear_rths`'s, an OpenSees
    script :mod:`hybridlab.methods.rths_opensees`'s."""
    structure = ctx.build("structure")
    if isinstance(structure, NonlinearStructure):
        return nonlinear_rths.from_toml(ctx, structure)
    ag = excitation_samples(ctx, ctx.build("excitation"))
    lab = ctx.build("lab", default={"type": "actuator"})
    specimen = None
    if not hasattr(lab, "force_channels"):  # one side, loading [specimen]; several: their own
        specimen = ctx.build("specimen")
        lab = lab.with_specimen(specimen)
    plant = lab.plant
    split = ctx.values(
        "partition", {"remove_specimen": Field("bool", False), "coupling_delay": Field("int", 0)}
    )
    compensator = ctx.build("compensator", default={"type": "none"})
    if isinstance(compensator, tuple):
        raise ConfigError("compensator.actuator", 0, "1 or 2: one set for every device")
    limits = read_limits(ctx, plant.limit_kinds, plant.limit_presets)
    ramp_time = limits.pop("ramp_time")
    if not isinstance(structure, LinearStructure):  # an OpenSees script
        from hybridlab.methods.rths_opensees import OpenSeesRTHS

        if split["remove_specimen"]:
            raise ConfigError(
                "partition.remove_specimen",
                True,
                "false with an OpenSees structure (its script models the numerical "
                "substructure itself)",
            )
        test: RTHSTest | OpenSeesRTHS = OpenSeesRTHS(
            structure,
            ctx.dt,
            ag,
            lab,
            limits=lab.limits(limits),
            ramp_time=ramp_time,
            compensator=compensator,
            coupling_delay=split["coupling_delay"],
        )
        test.attributes.update(ctx.attributes)
        return test
    numerical, reference = structure, []
    if split["remove_specimen"]:
        k, c = linear_part(specimen)
        numerical = split_structure(structure, float(getattr(plant, "moving_mass", 0.0)), c, k)
        reference = [integrator_for(ctx, structure)]
    integrator = integrator_for(ctx, numerical)
    test = RTHSTest(
        [integrator],
        ag,
        lab,
        force_channels=getattr(lab, "force_channels", ("specimen_force",)),
        displacement_channels=getattr(lab, "displacement_channels", None),
        limits=lab.limits(limits),
        ramp_time=ramp_time,
        compensator=compensator,
        reference=reference,
        coupling_delay=split["coupling_delay"],
        energy=ctx.resolved["run"]["energy"],
    )
    test.attributes.update(ctx.attributes)
    return test
