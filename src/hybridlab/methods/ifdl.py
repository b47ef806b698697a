"""Inertia-force-driven hybrid loading (IFDL), 000 §3.3–3.4 and §4.5.

A hypothetical structure with a damper is integrated in real time; the damper itself is
the physical specimen on the IFDL slab, and the shaker is commanded so that the slab
replicates the structure's response at the damper location (000 §3.4.1:
``x_s = x_a``, ``ẋ_s = ẋ_a``, ``ẍ_s = ẍ_a``). Each tick follows the numbered procedure of
000 §3.3 (steps 1–7):

1. take the specimen force measured at the previous tick, ``f_D(n−1)`` — the one-step force
   lag of §3.4.3, unavoidable because ``f_D(n)`` is not known before the command of tick
   ``n`` is sent;
2. integrate the structure from ``t_{n−1}`` to ``t_n`` with that force held;
3. pick up ``x_a, ẋ_a, ẍ_a`` at the damper location;
4. compute the shaker force, Eq. (3.6)::

       f(n) = −m_s (ẍ_a(n) + 2 h_s ω_s ẋ_a(n) + ω_s² x_a(n)) − f_D(n−1)

   and the shaker relative-velocity command, Eq. (3.10)::

       ẋ_e(n) = ẋ_e(n−1) − Δt {ẍ_s(n−1) + (m_s/m_e)(ẍ_a(n) + 2 h_s ω_s ẋ_a(n)
                                                      + ω_s² x_a(n) + f_D(n−1)/m_s)}

5. send them to the physical side and read back the specimen force and slab response.

Only the response at the damper location is replicated, so SDOF and MDOF structures are
handled alike (§3.4.4).

Every tick records the energy balance of the hypothetical structure (``energy_*``, J;
:mod:`hybridlab.integrators.substructure`): ``energy_interface`` is the work of the held
specimen force ``f_D(n−1)`` on the structure's increments at the damper; ``[run] energy =
false`` leaves them out.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Limit, Pack, PhysicalSide, channel_index
from hybridlab.control.shaker_compensation import ShakerCompensator, compensator_step
from hybridlab.errors import ConfigError
from hybridlab.integrators import StructureIntegrator
from hybridlab.integrators.config_types import integrator_for
from hybridlab.integrators.substructure import (
    ENERGIES,
    NumericalSubstructure,
    as_excitation,
    device_response,
    dof_velocities,
    substructure_advance,
    substructure_energies,
    substructure_reset,
)
from hybridlab.integrators.substructure import P as SUB
from hybridlab.parts import FieldSpec, channels, layout, offsets, slot
from hybridlab.plants.ifdl import IFDLSlab
from hybridlab.registry import (
    Context,
    excitation_samples,
    method,
    read_limits,
)

FIELDS = (
    ("dt", "s"), ("slab_mass", "kg"), ("slab_damping_ratio", "1"), ("slab_omega", "rad/s"),
    ("shaker_mass", "kg"), ("current", "A"), ("controller", "1"), ("damper_force", "1"),
    ("slab_acceleration", "1"), ("shaker_relative_velocity", "1"),
    ("shaker_relative_displacement", "1"), ("n_floors", "1"), ("structure", "1"),
    ("compensator", "1"), ("structure_state", "1"), ("compensator_state", "1"),
)  # fmt: skip
"""The header of :func:`ifdl_step`'s row (:class:`~hybridlab.contracts.Pack`): the
sample, the controller's slab model ``m_s``, ``h_s``, ``ω_s`` and shaker mass ``m_e``,
the damper current, whether the tracking compensator is in the path (1) or not (0), the
channel indices of the four measurements, the recorded floors, then where the
structure's and the compensator's rows and states start."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.slab_mass]``)."""
IFDL_STATE = (("velocity_command", "m/s"), ("structure", "SI", "the substructure's"))
"""The head of :func:`ifdl_step`'s state: the shaker's velocity command, then the
structure's block (followed by the compensator's and the device forces)."""
S = offsets(IFDL_STATE)
"""Where the :data:`IFDL_STATE` fields start (``s[S.velocity_command]``)."""

IFDL_OUTPUTS: tuple[FieldSpec, ...] = (
    ("ground_acceleration", "m/s^2"), ("structure_displacement", "m"),
    ("structure_velocity", "m/s"), ("structure_acceleration", "m/s^2"),
    ("shaker_velocity_command", "m/s"), ("floor_velocity", "m/s", "floors"),
    *((f"energy_{name}", "J") for name in ENERGIES),
)  # fmt: skip
"""What the method records each tick: the ground acceleration, the structure's response at
the damper, the shaker's velocity command, the floor velocities of an MDOF structure (none
of an SDOF one) and the energies (left out with ``energy = false``, the last fields)."""
OUT = layout(IFDL_OUTPUTS, ("floors",))
"""Where the :data:`IFDL_OUTPUTS` start for ``(n_floors,)``."""


class IFDLTest:
    """The IFDL real-time hybrid test loop (000 §3.3 steps 1–7, §4.5) as a compiled part.

    Parameters
    ----------
    integrators
        Integrator of the hypothetical structure (one, or one per batch member); the
        structure's first device is the specimen, its other device slots get no force.
    ground_acceleration
        ``(N,)`` or ``(B, N)`` ground acceleration ``z̈`` (m/s²) at the samples.
    side
        The physical side; its channels must include the rig's ``damper_force``,
        ``slab_acceleration``, ``shaker_relative_velocity`` and
        ``shaker_relative_displacement``, and its first command is the drive.
    slab
        The controller's model of the slab (Eq. (3.6) parameters).
    shaker_mass
        The controller's value of ``m_e`` (kg).
    batch
        Number of parallel runs ``B``.
    damper_current
        Constant current command of the specimen (A), ``(B,)`` or scalar.
    compensator
        Tracking compensator in the command path (000 Fig. 4.20): turns the Eq. (3.10)
        velocity command into the drive; ``None`` sends the Eq. (3.6) force itself.
    limits
        Trip limits the executor checks every tick; ``ramp_time`` the time over which a
        stop ramps the commands to rest (:mod:`hybridlab.engine.safe_stop`).
    energy
        Record the energy balance of the structure (``[run] energy``, default on).
    """

    name = "ifdl"
    summary = (
        ("slab_displacement", 1e2, "cm"),
        ("damper_force", 1e-3, "kN"),
        ("shaker_force", 1e-3, "kN"),
        ("shaker_relative_velocity", 1e2, "kine"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.ifdl", "ifdl_step", "ifdl_reset")

    def __init__(
        self,
        integrators: Sequence[StructureIntegrator],
        ground_acceleration: np.ndarray,
        side: PhysicalSide,
        slab: IFDLSlab,
        shaker_mass: float,
        batch: int = 1,
        damper_current: float | np.ndarray = 0.0,
        compensator: ShakerCompensator | None = None,
        limits: Sequence[Limit] = (),
        ramp_time: float = 0.2,
        energy: bool = True,
    ) -> None:
        self.numerical = NumericalSubstructure(integrators, batch, energy=energy)
        structure = self.numerical.structure
        if structure.n_devices < 1:
            raise ConfigError("structure", structure.device_names, "a structure with a damper")
        self.excitation = as_excitation(ground_acceleration, batch)
        self.n_steps = self.excitation.shape[1]
        self.dt = self.numerical.dt
        self.side = side
        self.slab = slab
        self.shaker_mass = shaker_mass
        self.batch = batch
        self.damper_current = np.broadcast_to(np.asarray(damper_current, float), (batch,))
        self.compensator = compensator
        self.limits = list(limits)
        self.ramp_time = ramp_time
        self.command_outputs: tuple[str | None, ...] = ()  # the drive is not recorded
        n = structure.n_dof
        self.n_floors = n if n > 1 else 0
        recorded = IFDL_OUTPUTS if energy else IFDL_OUTPUTS[: -len(ENERGIES)]
        self.output_channels = channels(recorded, floors=self.n_floors)
        self.integrators = list(integrators)
        self.attributes: dict[str, object] = {
            "dof_names": list(structure.dof_names),
            "slab_mass": slab.mass,
            "shaker_mass": shaker_mass,
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = getattr(self.side, "title", "remote physical side")
        return f"IFDL hybrid test, {self.numerical.n}-DOF structure, {lab}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`ifdl_step`."""
        b = self.batch
        pack = Pack(tuple(name for name, _ in FIELDS), b)
        slab = self.slab
        pack.add("dt", self.dt)
        pack.add("slab_mass", slab.mass)
        pack.add("slab_damping_ratio", slab.damping_ratio)
        pack.add("slab_omega", slab.omega)
        pack.add("shaker_mass", self.shaker_mass)
        pack.add("current", self.damper_current)
        pack.add("controller", 0.0 if self.compensator is None else 1.0)
        channels = self.side.measurement_channels
        for name in (
            "damper_force",
            "slab_acceleration",
            "shaker_relative_velocity",
            "shaker_relative_displacement",
        ):
            try:
                pack.add(name, channel_index(channels, name))
            except KeyError as err:
                raise ConfigError(
                    "lab", name, f"a physical side that measures it ({err})"
                ) from None
        pack.add("n_floors", self.n_floors)
        pack.add_block("structure", self.numerical.parameters)
        comp = self.compensator
        pack.add_block("compensator", comp.parameters(b) if comp else np.zeros((b, 1)))
        size_struct = self.numerical.state_size
        pack.add("structure_state", S.structure)
        pack.add("compensator_state", S.structure + size_struct)
        n_dev = self.numerical.n_devices
        # the device-force vector of the structure sits in the method state's head
        size = S.structure + size_struct + (comp.state_size if comp else 0) + n_dev
        return pack.array(), size


@njit(cache=True)
def shaker_force(
    m_s: float, h_s: float, w_s: float, x_a: float, v_a: float, a_a: float, f_d: float
) -> float:
    """Motor force that makes the slab replicate the structure, 000 Eq. (3.6) (N).

    ``f = −m_s (ẍ_a + 2 h_s ω_s ẋ_a + ω_s² x_a) − f_D``, with the structure's response at
    the damper ``x_a`` (m), ``ẋ_a`` (m/s), ``ẍ_a`` (m/s²) and the specimen force ``f_D``
    (N) measured one tick earlier; ``m_s`` (kg), ``h_s`` (–), ``ω_s`` (rad/s) are the
    controller's slab model.
    """
    return -m_s * (a_a + 2.0 * h_s * w_s * v_a + w_s**2 * x_a) - f_d


@njit(cache=True)
def shaker_velocity_command(
    previous: float, slab_acceleration: float, force: float, shaker_mass: float, dt: float
) -> float:
    """Shaker relative-velocity command, 000 Eq. (3.10) (m/s).

    Eq. (3.10) is Eq. (3.9) with ``ẍ_s(n)`` and ``f_D(n)`` replaced by the values of the
    previous tick. Written with the force of Eq. (3.6) (which already carries ``f_D(n−1)``):
    ``ẋ_e(n) = ẋ_e(n−1) + Δt (f(n)/m_e − ẍ_s(n−1))``, identical term by term to Eq. (3.10);
    ``ẍ_s(n−1)`` the measured slab acceleration (m/s²), ``m_e`` (kg), ``Δt`` (s).
    """
    return previous + dt * (force / shaker_mass - slab_acceleration)


@njit(cache=True)
def ifdl_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Structure at rest, no command yet, no force measured."""
    s[:] = 0.0
    substructure_reset(p[int(p[P.structure]) :], s[int(p[P.structure_state]) :], ag[0])


@njit(cache=True)
def ifdl_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` of 000 §3.3 (module docstring); ``measured`` is the exchange of ``k − 1``."""
    ps, ss = p[int(p[P.structure]) :], s[int(p[P.structure_state]) :]
    n_dev = int(ps[SUB.n_devices])
    f_dev = s[s.size - n_dev :]
    f_d = measured[int(p[P.damper_force])]
    if k > 0:
        # steps 1–2: integrate t_{k−1} → t_k with the force measured at tick k−1 held;
        # the specimen's force goes into its own device slot only
        f_dev[0] = f_d
        substructure_advance(ps, ss, ag[k - 1], ag[k], f_dev)
    x_a, v_a, a_a = device_response(ps, ss, 0)  # step 3: response at the damper
    # step 4: Eq. (3.6) and (3.10)
    drive = shaker_force(
        p[P.slab_mass], p[P.slab_damping_ratio], p[P.slab_omega], x_a, v_a, a_a, f_d
    )
    s[S.velocity_command] = shaker_velocity_command(
        s[S.velocity_command],
        measured[int(p[P.slab_acceleration])],
        drive,
        p[P.shaker_mass],
        p[P.dt],
    )
    if p[P.controller] > 0.0:  # PID + band-pass compensation, Fig. 4.20 (000 §4.5 step 5)
        pc, sc = p[int(p[P.compensator]) :], s[int(p[P.compensator_state]) :]
        drive = compensator_step(
            pc,
            sc,
            s[S.velocity_command],
            measured[int(p[P.shaker_relative_velocity])],
            measured[int(p[P.shaker_relative_displacement])],
        )
    command[0] = drive
    command[1] = p[P.current]
    n_floors = int(p[P.n_floors])
    floors = (n_floors,)
    out[slot(OUT.ground_acceleration, floors)] = ag[k]
    out[slot(OUT.structure_displacement, floors)] = x_a
    out[slot(OUT.structure_velocity, floors)] = v_a
    out[slot(OUT.structure_acceleration, floors)] = a_a
    out[slot(OUT.shaker_velocity_command, floors)] = s[S.velocity_command]
    if n_floors > 0:  # an MDOF structure (a call costs reference counts even when empty)
        at = slot(OUT.floor_velocity, floors)
        dof_velocities(ps, ss, out[at : at + n_floors])
    if ps[SUB.energy] > 0.0:
        at = slot(OUT.energy_input, floors)
        substructure_energies(ps, ss, out[at : at + len(ENERGIES)])


@method("ifdl", ("structure", "excitation", "specimen", "lab", "controller", "sensors", "limits"))
def _from_toml(ctx: Context) -> IFDLTest:
    """``[run] method = "ifdl"``: one batch member of an IFDL test from its tables."""
    structure = ctx.build("structure")
    integrator = integrator_for(ctx, structure)
    ag = excitation_samples(ctx, ctx.build("excitation"))
    specimen = ctx.build("specimen")
    current = ctx.resolved["specimen"].get("current", 0.0)
    lab = ctx.build("lab", default={"type": "ideal"}).with_specimen(specimen)
    plant = lab.plant
    compensator = None
    if plant.controller_default is not None:  # a drive that needs a tracking controller
        compensator = ctx.build("controller", default=plant.controller_default)
    elif ctx.table("controller", required=False):
        raise ConfigError("controller", "(table)", f"no [controller] with the {plant.title}")
    limits = read_limits(ctx, plant.limit_kinds, plant.limit_presets)
    ramp_time = limits.pop("ramp_time")
    test = IFDLTest(
        [integrator],
        ag,
        lab,
        plant.slab,
        plant.shaker_mass,
        damper_current=current,
        compensator=compensator,
        limits=lab.limits(limits),
        ramp_time=ramp_time,
        energy=ctx.resolved["run"]["energy"],
    )
    test.attributes.update(ctx.attributes)
    return test
