"""Actuator RTHS whose numerical substructure is a nonlinear (yielding) structure.

The loop is that of :mod:`hybridlab.methods.rths` — the forces measured ``n`` samples
before ``t_k`` held over the step, the deformation at each device commanded (through the
compensator when there is one) — with the numerical substructure stepped by a
real-time-safe integrator of :mod:`hybridlab.integrators.nonlinear` instead of a fixed
linear map. Every tick records the energy balance of the numerical substructure (input,
kinetic, damping, strain, hysteretic and interface energy, and the balance error), and
the HHT scheme's Newton residual.

``[run] method = "rths"`` with ``[structure] type = "nonlinear_shear_building"`` builds
it; ``run.integrator`` is ``cr``, ``kr_alpha``, ``central_difference``,
``explicit_newmark``, ``hht`` or ``newmark`` (HHT with α = 0). The structure minus the
specimen (``[partition] remove_specimen``) is not offered: the yielding stories stay
numerical and the specimen is added at ``device_story``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.contracts import Limit, Pack, PhysicalSide
from hybridlab.control.compensation import Compensator, compensator_step
from hybridlab.errors import ConfigError
from hybridlab.integrators.nonlinear import (
    ENERGIES,
    NonlinearIntegrator,
    device_response,
    energies,
    newton_residual,
    nonlinear_advance,
    nonlinear_reset,
)
from hybridlab.methods.rths_interface import (
    INTERFACE_OUTPUTS,
    delayed_forces,
    interface_command_outputs,
    interface_indices,
)
from hybridlab.parts import FieldSpec, channels, layout, offsets, slot
from hybridlab.registry import Context, Field, excitation_samples, read_limits
from hybridlab.structures.nonlinear import NonlinearStructure

FIELDS = (
    ("n_dof", "1"), ("n_devices", "1"), ("forces", "1"), ("displacements", "1"),
    ("compensated", "1"), ("compensator_size", "1"), ("coupling_delay", "1"),
    ("history", "1"), ("structure", "1"), ("structure_state", "1"), ("compensator", "1"),
    ("compensator_state", "1"),
)  # fmt: skip
"""The header of :func:`nonlinear_rths_step`'s row (:class:`~hybridlab.contracts.Pack`):
the fields of :data:`hybridlab.methods.rths.FIELDS` but those of the reference structure."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.coupling_delay]``)."""
NONLINEAR_RTHS_OUTPUTS: tuple[FieldSpec, ...] = (
    *INTERFACE_OUTPUTS,
    *((f"energy_{name}", "J") for name in ENERGIES),
    ("newton_residual", "N"),
)
"""The outputs of :func:`nonlinear_rths_step`: those of every actuator RTHS, the energy
balance of the numerical substructure and the HHT scheme's Newton residual."""
OUT = layout(NONLINEAR_RTHS_OUTPUTS, ("floors", "devices"))
"""Where the :data:`NONLINEAR_RTHS_OUTPUTS` start for ``(n, n_dev)``."""


class NonlinearRTHSTest:
    """Displacement-controlled actuator RTHS with a nonlinear numerical substructure.

    Parameters
    ----------
    integrator
        The nonlinear structure's integrator; its devices are the experimental DOFs.
    ground_acceleration
        ``(N,)`` ground acceleration (m/s²) at the samples.
    side
        The physical side: one displacement command and one measured force per device.
    force_channels
        The measurement channel of each device's restoring force.
    limits, ramp_time
        Trip limits and the ramp-down time (s).
    compensator
        The command's compensator, or ``None`` to command the target itself.
    displacement_channels
        The measured displacement of each device (for a compensator).
    coupling_delay
        ``n`` (samples): the step to ``t_k`` holds the forces measured at ``t_{k−n}``.
    """

    name = "rths"
    summary = (
        ("floor_displacement_1", 1e3, "mm"),
        ("specimen_force", 1e-3, "kN"),
        ("energy_input", 1e-3, "kJ"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.nonlinear_rths", "nonlinear_rths_step", "nonlinear_rths_reset")
    batch = 1

    def __init__(
        self,
        integrator: NonlinearIntegrator,
        ground_acceleration: np.ndarray,
        side: PhysicalSide,
        force_channels: tuple[str, ...] = ("specimen_force",),
        limits: list[Limit] | tuple[Limit, ...] = (),
        ramp_time: float = 0.2,
        *,
        compensator: Compensator | None = None,
        displacement_channels: tuple[str, ...] | None = None,
        coupling_delay: int = 0,
    ) -> None:
        if isinstance(coupling_delay, bool) or not isinstance(coupling_delay, int):
            raise ConfigError("coupling_delay", coupling_delay, "a whole number of samples")
        if coupling_delay < 0:
            raise ConfigError("coupling_delay", coupling_delay, "0 or more samples")
        n_dev = integrator.n_devices
        self.force_index, self.displacement_index = interface_indices(
            side, n_dev, force_channels, displacement_channels, compensator
        )
        self.numerical = integrator
        self.coupling_delay = coupling_delay
        self.excitation = np.ascontiguousarray(np.atleast_2d(ground_acceleration), dtype=float)
        self.n_steps = self.excitation.shape[1]
        self.dt = integrator.dt
        self.side = side
        self.compensator = compensator
        self.limits = list(limits)
        self.ramp_time = ramp_time
        n = integrator.n
        self.output_channels = channels(NONLINEAR_RTHS_OUTPUTS, floors=n, devices=n_dev)
        self.command_outputs: tuple[str | None, ...] = interface_command_outputs(n_dev)
        self.integrators: list[object] = []  # its guard is the integrator's own
        self.attributes: dict[str, object] = {
            "dof_names": list(integrator.structure.dof_names),
            "integrator": integrator.scheme_name,
            "damping": integrator.structure.damping_note,
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = getattr(self.side, "title", "remote physical side")
        return (
            f"actuator RTHS, {self.numerical.n}-DOF nonlinear numerical substructure "
            f"({self.numerical.scheme_name}), {lab}"
        )

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(1, P)`` and state size of :func:`nonlinear_rths_step`."""
        pack = Pack(tuple(name for name, _ in FIELDS), 1)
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
        pack.add("coupling_delay", self.coupling_delay)
        pack.add_block("structure", self.numerical.parameters)
        row = comp.row() if comp else np.zeros(1)
        pack.add_block("compensator", row)
        history = 2 * n_dev
        pack.add("history", history)
        head = history + self.coupling_delay * n_dev
        pack.add("structure_state", head)
        size = head + self.numerical.state_size
        pack.add("compensator_state", size)
        size += n_dev * c_size
        return pack.array(), size


@njit(cache=True)
def nonlinear_rths_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Numerical substructure at rest with virgin elements, no force measured yet."""
    s[:] = 0.0
    nonlinear_reset(p[int(p[P.structure]) :], s[int(p[P.structure_state]) :], ag[0])


@njit(cache=True)
def nonlinear_rths_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` of :mod:`hybridlab.methods.rths`'s loop on the nonlinear substructure.

    State: ``[f_dev (n_dev), command (n_dev), forces of t_{k−1} … t_{k−n},
    structure…, compensator of each device…]``.
    """
    n, n_dev = int(p[P.n_dof]), int(p[P.n_devices])
    counts = (n, n_dev)
    target = slot(OUT.target_displacement, counts)
    ps, ss = p[int(p[P.structure]) :], s[int(p[P.structure_state]) :]
    f_dev = s[:n_dev]
    forces, disp = int(p[P.forces]), int(p[P.displacements])
    delay, h0 = int(p[P.coupling_delay]), int(p[P.history])
    delayed_forces(measured, p, forces, s, h0, delay, f_dev)
    if k > 0:
        nonlinear_advance(ps, ss, ag[k - 1], ag[k], f_dev)
    pc = p[int(p[P.compensator]) :]
    c_size, c0 = int(p[P.compensator_size]), int(p[P.compensator_state])
    for j in range(n_dev):
        d, v, a = device_response(ps, ss, j)
        if p[P.compensated] > 0.0:
            xm = measured[int(p[disp + j])]
            sc = s[c0 + j * c_size : c0 + (j + 1) * c_size]
            s[n_dev + j] = compensator_step(pc, sc, d, v, a, xm)
        else:
            s[n_dev + j] = d
        command[j] = s[n_dev + j]
        out[target + j] = d
    out[slot(OUT.ground_acceleration, counts)] = ag[k]
    x, v = slot(OUT.floor_displacement, counts), slot(OUT.floor_velocity, counts)
    for i in range(n):
        out[x + i] = ss[i]
        out[v + i] = ss[n + i]
    at = slot(OUT.displacement_command, counts)
    for j in range(n_dev):
        out[at + j] = command[j]
    at = slot(OUT.energy_input, counts)
    energies(ps, ss, out[at : at + len(ENERGIES)])
    out[slot(OUT.newton_residual, counts)] = newton_residual(ps, ss)


INTEGRATOR_NAMES = {
    "cr": "cr",
    "kr_alpha": "kr-alpha",
    "central_difference": "central-difference",
    "explicit_newmark": "explicit-newmark",
    "hht": "hht",
    "newmark": "newmark",
}
"""``run.integrator`` names that step a nonlinear structure."""


def from_toml(ctx: Context, structure: NonlinearStructure) -> NonlinearRTHSTest:
    """``[run] method = "rths"`` with a nonlinear ``[structure]`` (module docstring)."""
    name = ctx.resolved["run"]["integrator"]
    if name not in INTEGRATOR_NAMES:
        raise ConfigError(
            "run.integrator",
            name,
            f"one of {', '.join(INTEGRATOR_NAMES)} for a nonlinear structure",
        )
    integrator = NonlinearIntegrator(
        structure, ctx.dt, INTEGRATOR_NAMES[name], **structure.integrator_options
    )
    split = ctx.values(
        "partition", {"remove_specimen": Field("bool", False), "coupling_delay": Field("int", 0)}
    )
    if split["remove_specimen"]:
        raise ConfigError(
            "partition.remove_specimen", True, "false with a nonlinear structure (module docs)"
        )
    ag = excitation_samples(ctx, ctx.build("excitation"))
    specimen = ctx.build("specimen")
    lab = ctx.build("lab", default={"type": "actuator"}).with_specimen(specimen)
    plant = lab.plant
    compensator = ctx.build("compensator", default={"type": "none"})
    limits = read_limits(ctx, plant.limit_kinds, plant.limit_presets)
    ramp_time = limits.pop("ramp_time")
    test = NonlinearRTHSTest(
        integrator,
        ag,
        lab,
        limits=lab.limits(limits),
        ramp_time=ramp_time,
        compensator=compensator,
        coupling_delay=split["coupling_delay"],
    )
    test.attributes.update(ctx.attributes)
    return test
