"""Shake-table RTHS of a semi-actively controlled MR damper, 001 §2.3 (Fig. 7).

The structure (in 001 the isolated mass of §2.2) is computed; its deformation at the
damper is reproduced by the shake table, which strokes the MR damper; the load cell's
force goes back into the model. The control law sets the damper's current every tick.
Each tick ``k`` (500 Hz in 001):

1. take the damper force measured at tick ``k − 1`` and the slider friction
   ``F tanh(α ẋ)`` (001 §2.2; its Eq. (4) is missing from the text, this is the form its
   words give) at the present velocity, each into its device slot;
2. integrate the structure from ``t_{k−1}`` to ``t_k`` with them held;
3. pick up the stroke ``x`` and stroke velocity ``ẋ`` at the damper;
4. the control law turns ``x``, ``ẋ``, the ground acceleration and the measured force into
   the command current (:mod:`hybridlab.control.semi_active`);
5. command the table to ``x`` and the damper to that current.

With ``[lab] type = "numerical"`` the table is ideal: the damper is stroked exactly as the
structure moves, so the damper acts as a part of the structure model — the pure numerical
simulation of the same test file. The same method with any structure is the semi-active
structure of 000 §6.3–6.4 (the PNS sweeps).

Every tick records the energy balance of the computed structure (``energy_*``, J;
:mod:`hybridlab.integrators.substructure`). Both device forces, the measured damper force
and the slider friction, are held over the step, so ``energy_interface`` is the work of
both on the structure's increments at their devices (the energy the damper and the
slider took out of the structure); ``[run] energy = false`` leaves them out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from hybridlab.contracts import Limit, Pack, PhysicalSide, channel_index
from hybridlab.control.semi_active import STATE_SIZE as LAW_STATE
from hybridlab.control.semi_active import SemiActiveLaw, law_current, law_reset
from hybridlab.errors import ConfigError
from hybridlab.integrators import StructureIntegrator
from hybridlab.integrators.config_types import integrator_for
from hybridlab.integrators.substructure import (
    ENERGIES,
    NumericalSubstructure,
    as_excitation,
    device_response,
    dof_accelerations,
    dof_displacements,
    substructure_advance,
    substructure_energies,
    substructure_reset,
)
from hybridlab.integrators.substructure import P as SUB
from hybridlab.parts import FieldSpec, channels, layout, offsets, slot
from hybridlab.registry import (
    Context,
    Field,
    excitation_samples,
    method,
    part,
    read_limits,
)
from hybridlab.structures.builders import sdof

FIELDS = (
    ("n_dof", "1"), ("force", "1"), ("friction", "N"), ("friction_alpha", "s/m"),
    ("law", "1"), ("structure", "1"), ("law_state", "1"), ("structure_state", "1"),
)  # fmt: skip
"""The header of :func:`st_rths_step`'s row (:class:`~hybridlab.contracts.Pack`): the
DOFs, the damper force's channel index, the slider friction ``F`` and ``α`` of
``F tanh(α ẋ)``, then where the law's and the structure's rows and states start."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.friction]``)."""
ST_RTHS_STATE = (
    ("forces", "N", 2), ("law", "SI", LAW_STATE), ("structure", "SI", "the substructure's"),
)  # fmt: skip
"""The state of :func:`st_rths_step`: the device forces held over the step (the damper's,
the slider's), the law's state, the structure's."""
S = offsets(ST_RTHS_STATE)
"""Where the :data:`ST_RTHS_STATE` fields start (``s[S.forces : S.forces + 2]``)."""
ST_RTHS_OUTPUTS: tuple[FieldSpec, ...] = (
    ("ground_acceleration", "m/s^2"), ("isolation_displacement", "m"),
    ("isolation_velocity", "m/s"), ("absolute_acceleration", "m/s^2"),
    ("desired_force", "N"), ("current_command", "A"), ("friction_force", "N"),
    ("floor_displacement", "m", "floors"), ("floor_absolute_acceleration", "m/s^2", "floors"),
    *((f"energy_{name}", "J") for name in ENERGIES),
)  # fmt: skip
"""The outputs of :func:`st_rths_step`: the ground acceleration, the isolation layer's
displacement, velocity and absolute acceleration, the law's desired force and current
command, the friction force, each floor's displacement and absolute acceleration, the
substructure's energies (left out with ``energy = false``, the last fields)."""
OUT = layout(ST_RTHS_OUTPUTS, ("floors",))
"""Where the :data:`ST_RTHS_OUTPUTS` start for ``(n,)``."""


class ShakeTableRTHS:
    """The loop of 001 §2.3 (module docstring) as a compiled part.

    Parameters
    ----------
    integrators
        Integrator of the structure (one per member, or shared); device 1 is the damper,
        device 2 (when ``friction > 0``) the slider.
    ground_acceleration
        ``(N,)`` or ``(B, N)`` (m/s²).
    side
        The physical side: a shake table (or the ideal one) with the MR damper.
    law
        The control law.
    friction, friction_alpha
        Slider friction ``F`` (N) and ``α`` (s/m) of ``F tanh(α ẋ)``; 0 for none.
    batch
        Number of parallel runs.
    limits, ramp_time
        Trip limits and the ramp-down time (s).
    energy
        Record the energy balance of the structure (``[run] energy``, default on).
    """

    name = "shake_table_rths"
    summary = (
        ("isolation_displacement", 1e3, "mm"),
        ("absolute_acceleration", 100.0, "gal"),
        ("damper_force", 1e-3, "kN"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.shake_table_rths", "st_rths_step", "st_rths_reset")

    def __init__(
        self,
        integrators: Sequence[StructureIntegrator],
        ground_acceleration: np.ndarray,
        side: PhysicalSide,
        law: SemiActiveLaw,
        friction: float = 0.0,
        friction_alpha: float = 200.0,
        batch: int = 1,
        limits: Sequence[Limit] = (),
        ramp_time: float = 0.2,
        energy: bool = True,
    ) -> None:
        self.numerical = NumericalSubstructure(
            integrators, batch, accelerations=True, energy=energy
        )
        need = 2 if friction > 0 else 1
        if self.numerical.n_devices != need:
            raise ConfigError(
                "structure",
                f"{self.numerical.n_devices} devices",
                f"{need} device(s): the damper" + (" and the slider" if need == 2 else ""),
            )
        names = [c.name for c in side.command_channels]
        if names[:3] != ["table_displacement_command", "table_velocity_command",
                         "damper_current_command"]:  # fmt: skip
            raise ConfigError("lab.type", names, "'shake_table' or 'numerical'")
        self.excitation = as_excitation(ground_acceleration, batch)
        self.n_steps = self.excitation.shape[1]
        self.dt = self.numerical.dt
        self.side, self.law, self.batch = side, law, batch
        self.friction, self.friction_alpha = friction, friction_alpha
        self.force_index = channel_index(side.measurement_channels, "damper_force")
        self.limits, self.ramp_time = list(limits), ramp_time
        n = self.numerical.n
        recorded = ST_RTHS_OUTPUTS if energy else ST_RTHS_OUTPUTS[: -len(ENERGIES)]
        self.output_channels = channels(recorded, floors=n)
        self.command_outputs: tuple[str | None, ...] = (None, None, "current_command")
        self.integrators = list(integrators)
        self.attributes: dict[str, object] = {
            "dof_names": list(self.numerical.structure.dof_names)
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = getattr(self.side, "title", "remote physical side")
        return f"shake-table RTHS of an MR damper, {self.numerical.n}-DOF structure, {lab}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`st_rths_step`."""
        pack = Pack(tuple(name for name, _ in FIELDS), self.batch)
        pack.add("n_dof", self.numerical.n)
        pack.add("force", self.force_index)
        pack.add("friction", self.friction)
        pack.add("friction_alpha", self.friction_alpha)
        pack.add_block("law", self.law.parameters(self.batch))
        pack.add_block("structure", self.numerical.parameters)
        pack.add("law_state", S.law)
        pack.add("structure_state", S.structure)
        return pack.array(), S.structure + self.numerical.state_size


@njit(cache=True)
def st_rths_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Structure at rest, no force measured, the law's estimates at rest."""
    s[:] = 0.0
    law_reset(p[int(p[P.law]) :], s[int(p[P.law_state]) :])
    substructure_reset(p[int(p[P.structure]) :], s[int(p[P.structure_state]) :], ag[0])


@njit(cache=True)
def st_rths_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring, steps 1–5); ``measured`` is the exchange of ``k − 1``."""
    n = int(p[P.n_dof])
    ps, ss = p[int(p[P.structure]) :], s[int(p[P.structure_state]) :]
    forces = s[S.forces : S.forces + 2]
    fmeas = measured[int(p[P.force])]
    if k > 0:  # steps 1–2
        forces[0] = fmeas
        v_now = device_response(ps, ss, 0)[1]
        forces[1] = p[P.friction] * np.tanh(p[P.friction_alpha] * v_now)
        n_dev = int(ps[SUB.n_devices])
        substructure_advance(ps, ss, ag[k - 1], ag[k], forces[:n_dev])
    x, v, a = device_response(ps, ss, 0)  # step 3
    current, desired = law_current(  # step 4
        k, p[int(p[P.law]) :], s[int(p[P.law_state]) :], x, v, ag[k], fmeas
    )
    command[0], command[1], command[2] = x, v, current  # step 5
    floors = (n,)
    out[slot(OUT.ground_acceleration, floors)] = ag[k]
    out[slot(OUT.isolation_displacement, floors)] = x
    out[slot(OUT.isolation_velocity, floors)] = v
    out[slot(OUT.absolute_acceleration, floors)] = a + ag[k]
    out[slot(OUT.desired_force, floors)] = desired
    out[slot(OUT.current_command, floors)] = current
    out[slot(OUT.friction_force, floors)] = forces[1]
    at = slot(OUT.floor_displacement, floors)
    dof_displacements(ps, ss, out[at : at + n])
    at = slot(OUT.floor_absolute_acceleration, floors)
    dof_accelerations(ps, ss, out[at : at + n])
    for i in range(n):
        out[at + i] += ag[k]
    if ps[SUB.energy] > 0.0:
        at = slot(OUT.energy_input, floors)
        substructure_energies(ps, ss, out[at : at + len(ENERGIES)])


_FRICTION = {"force": Field("force", 0.0), "alpha": Field("dimensionless", 200.0)}


@method(
    "shake_table_rths",
    ("structure", "excitation", "control_law", "specimen", "lab", "friction", "limits"),
)
def _from_toml(ctx: Context) -> ShakeTableRTHS:
    """``[run] method = "shake_table_rths"`` (module docstring)."""
    fr = ctx.values("friction", _FRICTION)
    structure = ctx.build("structure")
    excitation = excitation_samples(ctx, ctx.build("excitation"))
    law = ctx.build("control_law", default={"type": "passive"})
    specimen = ctx.build("specimen", default={"type": "bingham"})
    lab = ctx.build("lab", default={"type": "numerical"}).with_specimen(specimen)
    given = read_limits(ctx, lab.plant.limit_kinds, lab.plant.limit_presets)
    ramp = given.pop("ramp_time")
    return ShakeTableRTHS(
        [integrator_for(ctx, structure)],
        excitation,
        lab,
        law,
        friction=fr["force"],
        friction_alpha=fr["alpha"],
        limits=lab.limits(given),
        ramp_time=ramp,
        energy=ctx.resolved["run"]["energy"],
    )


@part(
    "structure",
    "base_isolation",
    {
        "mass": Field("mass", 14.863e3),
        "stiffness": Field("stiffness", 42.3e3),
        "damping_ratio": Field("ratio", 0.0358),
    },
)
def _base_isolation(v: dict[str, Any], ctx: Context) -> Any:
    """001 §2.2: the isolated mass on laminated rubber (14.863 t, 42.3 kN/m, 3.58 %), the
    damper and the linear slider as its two devices."""
    m, k = v["mass"], v["stiffness"]
    return sdof(m, np.sqrt(k / m) / (2 * np.pi), v["damping_ratio"], ("damper", "slider"))
