"""Impulse-hammer tests of a flexible truss with a proof-mass actuator (002 §3–4).

The truss is a small FE model (``[structure] type = "fe"``, usually Guyan-reduced to its
translations with modal damping, 002 §2.3), the proof-mass actuator (``[actuator]``) is
fixed at one node and either inactive (its housing and proof mass a dead mass, 002 §3.1),
tuned as a passive absorber (002 Eq. (5) or a given frequency) or driven by velocity
feedback from two sensors (``[feedback]``, 002 §4). ``[hammer]`` strikes one node with a
half-sine force pulse and the accelerations of the response nodes are recorded, the
virtual counterpart of the inertance measurements of 002 Figs. 3, 4 and 6.

The whole loop — truss, actuator and feedback law — is linear, so each member runs as one
compiled linear block: its first-order matrix ``A`` (closed loop, :mod:`hybridlab.control.
output_feedback`) is discretised exactly with the hammer force held over each step (ZOH),
``z_{k+1} = Φ z_k + Γ f_k`` with ``Φ = e^{A dt}``; the outputs are ``y_k = Y z_k + Y_f f_k``.
The feedback acts without the one-sample lag of a hybrid test's exchange: here the
actuator force is part of the numerical model (the lab side only echoes it). The block is
not the numerical substructure's (:mod:`hybridlab.integrators.substructure`), which steps
symmetric second-order structures: the feedback makes this loop's damping non-symmetric,
and integrating accelerometers add first-order states (docs/decisions.md).

``[stability_map]`` gives the gain grid of ``hybridlab stability-map``; the map (largest
real part of the closed-loop eigenvalues at every gain pair) is kept with the result.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from numba import njit

from hybridlab.contracts import Channel, Pack
from hybridlab.control.absorbers import mdof_tuning
from hybridlab.control.output_feedback import (
    StabilityMap,
    closed_loop_matrix,
    integrating_accelerometers,
    stability_map,
    velocity_output_matrix,
)
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import offsets
from hybridlab.plants.proof_mass import LOWEST_TUNING_HZ, PROOF_MASS_002, ProofMassActuator
from hybridlab.plants.scripted import ScriptedSide
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, method, within
from hybridlab.structures.fe.model import GrillageModel
from hybridlab.structures.fe.tables import GRILLAGE_FIELDS, linear_structure, read_grillage
from hybridlab.structures.linear import LinearStructure
from hybridlab.structures.modal import eigen

ACTUATOR_FIELDS = {
    "node": Field("int", 8),
    "proof_mass": Field("mass", PROOF_MASS_002),
    "housing_mass": Field("mass", 0.5),
    "tuning": Field("str", "eq5", choices=("inactive", "eq5", "frequency")),
    "mode": Field("int", 4),
    "frequency": Field("frequency", None),
    "damping_ratio": Field("ratio", None),
    "lowest_tuning": Field("frequency", LOWEST_TUNING_HZ),
}
"""``[actuator]``: where, how heavy, and how it is tuned (``eq5``: 002 Eq. (5) on
``mode`` with Den Hartog's damping; ``frequency``: the given ``frequency`` and
``damping_ratio``; ``inactive``: a dead mass)."""

FEEDBACK_FIELDS = {
    "sensors": Field("int", [1, 4], many=True),
    "gains": Field("damping", [0.0, 0.0], many=True),
    "sensor_type": Field("str", "velocity", choices=("velocity", "integrated_acceleration")),
    "integrator_corner": Field("frequency", 0.0),
}
"""``[feedback]``: ``f_g = g₁ v(node a) + g₂ v(node b)`` (002 Eq. (7)–(10))."""

HAMMER_FIELDS = {
    "node": Field("int", 8),
    "peak_force": Field("force", 10.0),
    "pulse_duration": Field("time", 2e-3),
    "responses": Field("int", [1, 8], many=True),
}
"""``[hammer]``: a half-sine pulse at ``node``; accelerations at the ``responses``."""

MAP_FIELDS = {
    "g1_from": Field("damping", -20.0),
    "g1_to": Field("damping", 30.0),
    "g2_from": Field("damping", -20.0),
    "g2_to": Field("damping", 20.0),
    "step": Field("damping", 5.0),
}
"""``[stability_map]``: the gain grid (002 Table 6's by default)."""


def _grid(start: float, stop: float, step: float, key: str) -> np.ndarray:
    if not step > 0 or stop < start:
        raise ConfigError(key, (start, stop, step), "from <= to and a positive step")
    count = int(np.floor((stop - start) / step + 1e-9)) + 1
    return start + step * np.arange(count)


@dataclass(frozen=True, eq=False)
class TrussControlModel:
    """A truss with a proof-mass actuator and a velocity-feedback law (module docstring).

    Attributes
    ----------
    grillage
        The FE model.
    structure
        The (reduced, damped) truss without the actuator.
    actuator
        The actuator (``None`` when inactive: then a dead mass in ``model``).
    model
        The open-loop model, 002 Eq. (3) (``n + 1`` DOFs), or the truss with the dead mass.
    actuator_dof
        DOF index of the actuator's node in ``model``.
    sensor_dofs
        DOF indices of the two sensors in ``model``.
    gains
        ``[g₁, g₂]`` (N·s/m).
    corner
        Integrator corner (Hz) when the sensors are integrated accelerometers, else ``None``.
    g1, g2
        The stability-map grid (N·s/m).
    """

    grillage: GrillageModel
    structure: LinearStructure
    actuator: ProofMassActuator | None
    model: LinearStructure
    actuator_dof: int
    sensor_dofs: tuple[int, ...]
    gains: np.ndarray
    corner: float | None
    g1: np.ndarray
    g2: np.ndarray

    @property
    def actuator_input(self) -> np.ndarray:
        """``B_OL`` (zeros when the actuator is inactive)."""
        if self.actuator is None:
            return np.zeros(self.model.n_dof)
        return -self.model.devices[:, 0]

    @property
    def output_matrix(self) -> np.ndarray:
        """The velocity output matrix ``C`` of 002 Eq. (8)."""
        return velocity_output_matrix(self.model.n_dof, self.sensor_dofs)

    def state_matrix(self) -> np.ndarray:
        """First-order matrix of the closed loop (state ``[q, q̇]``, or ``[q, q̇, v̂]``)."""
        m = self.model
        args = (m.mass, m.damping, m.stiffness, self.actuator_input, self.output_matrix)
        if self.corner is None:
            return closed_loop_matrix(*args, self.gains)
        return integrating_accelerometers(*args, self.gains, self.corner)

    def map(self) -> StabilityMap:
        """The stability map over :attr:`g1` × :attr:`g2` (with the integrating
        accelerometers when :attr:`corner` is set)."""
        if self.actuator is None:
            raise ConfigError("actuator.tuning", "inactive", "an active actuator for a gain map")
        m = self.model
        return stability_map(
            m.mass, m.damping, m.stiffness, self.actuator_input, self.output_matrix,
            self.g1, self.g2, self.corner,
        )  # fmt: skip


def _node_dof(structure: LinearStructure, node: int, key: str) -> int:
    name = f"w{node}"
    if name not in structure.dof_names:
        raise ConfigError(key, node, "a free node of the truss (not clamped)")
    return structure.dof_names.index(name)


def _actuator(v: dict[str, Any], structure: LinearStructure, dof: int) -> ProofMassActuator | None:
    if v["tuning"] == "inactive":
        return None
    if v["tuning"] == "frequency":
        for name in ("frequency", "damping_ratio"):
            if v[name] is None:
                raise ConfigError(
                    f"actuator.{name}", "(missing)", "a value for tuning 'frequency'"
                )
        f_a, zeta_a = v["frequency"], v["damping_ratio"]
    else:
        frequencies, modes = eigen(structure)
        mode = v["mode"]
        if not 1 <= mode <= frequencies.size:
            raise ConfigError("actuator.mode", mode, f"a mode number from 1 to {frequencies.size}")
        t = mdof_tuning(
            frequencies[mode - 1], modes[dof, mode - 1], v["proof_mass"], v["housing_mass"]
        )
        f_a = t.frequency
        zeta_a = t.damping / (2.0 * v["proof_mass"] * 2.0 * np.pi * f_a)
    with within("actuator"):
        return ProofMassActuator.tuned(
            v["proof_mass"], v["housing_mass"], f_a, zeta_a, v["lowest_tuning"]
        )


def build_truss(ctx: Context) -> TrussControlModel:
    """Read ``[structure]``, ``[actuator]``, ``[feedback]`` and ``[stability_map]``."""
    raw = ctx.table("structure")
    if raw.get("type") != "fe":
        raise ConfigError("structure.type", raw.get("type"), "'fe' (a truss of the FE tool)")
    sv = ctx.read({k: v for k, v in raw.items() if k != "type"}, "structure", GRILLAGE_FIELDS)
    grillage = read_grillage(sv, ctx)
    ctx.resolved["structure"] = {"type": "fe", **sv}
    with within("structure"):
        structure = linear_structure(grillage, sv["reduce_to"], sv["damping_ratio"])
    av = ctx.values("actuator", ACTUATOR_FIELDS)
    dof = _node_dof(structure, av["node"], "actuator.node")
    actuator = _actuator(av, structure, dof)
    if actuator is None:
        mass = np.array(structure.mass)
        mass[dof, dof] += av["proof_mass"] + av["housing_mass"]
        model = LinearStructure(
            mass, structure.damping, structure.stiffness, structure.influence,
            dof_names=structure.dof_names,
        )  # fmt: skip
    else:
        model = actuator.coupled(structure, dof)
    fv = ctx.values("feedback", FEEDBACK_FIELDS)
    sensors = tuple(_node_dof(structure, n, "feedback.sensors") for n in fv["sensors"])
    gains = np.asarray(fv["gains"], dtype=float)
    if len(sensors) != 2 or gains.shape != (2,):
        raise ConfigError("feedback", (fv["sensors"], list(gains)), "two sensors and two gains")
    if actuator is None and np.any(gains != 0.0):
        raise ConfigError("feedback.gains", list(gains), "zero gains with an inactive actuator")
    corner = fv["integrator_corner"] if fv["sensor_type"] == "integrated_acceleration" else None
    mv = ctx.values("stability_map", MAP_FIELDS)
    g1 = _grid(mv["g1_from"], mv["g1_to"], mv["step"], "stability_map.g1")
    g2 = _grid(mv["g2_from"], mv["g2_to"], mv["step"], "stability_map.g2")
    return TrussControlModel(
        grillage, structure, actuator, model, dof, sensors, gains, corner, g1, g2
    )


def load_truss(path: str | Path) -> TrussControlModel:
    """The truss of a test file (:func:`build_truss`; batch lists take their first value)."""
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: no such test file")
    try:
        config = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None
    return build_truss(Context(config, path.parent))


def hammer_pulse(peak: float, width: float, dt: float, n_steps: int) -> np.ndarray:
    """Half-sine force ``F sin(π t / T)`` for ``0 ≤ t ≤ T``, then zero (N), at ``k·dt``."""
    t = dt * np.arange(n_steps)
    return np.where(t <= width, peak * np.sin(np.pi * np.clip(t / width, 0.0, 1.0)), 0.0)


FIELDS = (
    ("n_state", "1"), ("n_out", "1"), ("command_out", "1"), ("phi", "1"), ("gamma", "1"),
    ("out", "1"), ("feedthrough", "1"),
)  # fmt: skip
"""The header of :func:`truss_step`'s row (:class:`~hybridlab.contracts.Pack`): the
states and outputs, the output the lab side echoes as its command (−1: none), then where
``Φ``, ``Γ``, the output rows and their feedthrough start."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.phi]``)."""


class ProofMassControlTest:
    """Impulse-hammer test of :class:`TrussControlModel` as a compiled linear block.

    Parameters
    ----------
    truss
        The truss, its actuator and its feedback law.
    hammer_node
        Node struck by the hammer.
    responses
        Nodes whose accelerations are recorded.
    force
        ``(N,)`` hammer force at the samples (N).
    dt
        Sample time (s); the loop is discretised exactly (ZOH) at it.
    keep_map
        Compute the stability map and keep it with the result (a batch keeps the first
        member's attributes, so the other members skip it).
    """

    name = "proof_mass_control"
    summary: tuple[tuple[str, float, str], ...] = ()
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.proof_mass_control", "truss_step", "truss_reset")
    command_outputs: tuple[str | None, ...] = ()

    def __init__(
        self,
        truss: TrussControlModel,
        hammer_node: int,
        responses: tuple[int, ...],
        force: np.ndarray,
        dt: float,
        keep_map: bool = True,
    ) -> None:
        self.truss = truss
        self.dt = dt
        self.batch = 1
        self.excitation = np.ascontiguousarray(np.atleast_2d(force))
        self.n_steps = self.excitation.shape[1]
        self.limits: list = []
        self.ramp_time = 0.0
        self.integrators: list = []
        model = truss.model
        n = model.n_dof
        hammer = _node_dof(truss.structure, hammer_node, "hammer.node")
        response = [_node_dof(truss.structure, r, "hammer.responses") for r in responses]
        a = truss.state_matrix()
        size = a.shape[0]
        load = np.zeros(size)
        load[n : 2 * n] = np.linalg.solve(model.mass, np.eye(n)[hammer])
        if size > 2 * n:  # integrated accelerometers feel the hammer's acceleration too
            load[2 * n :] = truss.output_matrix @ load[n : 2 * n]
        block = np.zeros((size + 1, size + 1))
        block[:size, :size] = a
        block[:size, size] = load
        zoh = scipy.linalg.expm(block * dt)
        self.phi, self.gamma = zoh[:size, :size], zoh[:size, size]
        rows, feed, channels = [], [], [Channel("hammer_force", "N")]
        for r, node in zip(response, responses, strict=True):
            rows.append(a[n + r])
            feed.append(load[n + r])
            channels.append(Channel(f"acceleration_w{node}", "m/s^2"))
        for r, node in zip(truss.sensor_dofs, _sensor_nodes(truss), strict=True):
            row = np.zeros(size)
            row[n + r] = 1.0
            rows.append(row)
            feed.append(0.0)
            channels.append(Channel(f"velocity_w{node}", "m/s"))
        if truss.actuator is not None:
            stroke = np.zeros(size)
            stroke[n - 1], stroke[truss.actuator_dof] = 1.0, -1.0
            force_row = np.zeros(size)
            if truss.corner is None:
                force_row[n : 2 * n] = truss.gains @ truss.output_matrix
            else:
                force_row[2 * n :] = truss.gains
            rows += [stroke, force_row]
            feed += [0.0, 0.0]
            channels += [Channel("proof_mass_stroke", "m"), Channel("generated_force", "N")]
        self.summary = ((channels[1].name, 1.0, "m/s^2"),)
        if truss.actuator is not None:
            self.summary += (("proof_mass_stroke", 1e3, "mm"), ("generated_force", 1.0, "N"))
        self.out_matrix = np.array(rows)
        self.feedthrough = np.array(feed)
        self.output_channels = tuple(channels)
        self.side = VirtualLab(
            ScriptedSide((), np.zeros((1, 0)), (Channel("generated_force_command", "N"),))
        )
        self.attributes: dict[str, object] = {
            "hammer_node": hammer_node,
            "response_nodes": list(responses),
            "dof_names": list(model.dof_names),
        }
        if keep_map and truss.actuator is not None:
            grid = truss.map()
            self.attributes["stability_map"] = {
                "g1": grid.g1.tolist(),
                "g2": grid.g2.tolist(),
                "max_real": grid.max_real.tolist(),
                "gains": truss.gains.tolist(),
            }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        t = self.truss
        what = (
            "inactive actuator"
            if t.actuator is None
            else (
                f"actuator tuned to {t.actuator.frequency:.3g} Hz, gains "
                f"{t.gains[0]:g}, {t.gains[1]:g} N·s/m"
            )
        )
        return f"impulse-hammer test of a {t.structure.n_dof}-DOF truss, {what}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(1, P)`` and state size of :func:`truss_step`."""
        size = self.phi.shape[0]
        pack = Pack(tuple(name for name, _ in FIELDS), 1)
        pack.add("n_state", size)
        pack.add("n_out", self.out_matrix.shape[0])
        # the generated force (the last output) is the command the lab side echoes
        pack.add("command_out", self.out_matrix.shape[0] if self.truss.actuator else -1)
        pack.add("phi", self.phi, self.phi.shape)
        pack.add("gamma", self.gamma, (size,))
        pack.add("out", self.out_matrix, self.out_matrix.shape)
        pack.add("feedthrough", self.feedthrough, (self.feedthrough.size,))
        return pack.array(), 2 * size


def _sensor_nodes(truss: TrussControlModel) -> tuple[int, ...]:
    return tuple(int(truss.model.dof_names[d][1:]) for d in truss.sensor_dofs)


@njit(cache=True)
def truss_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """At rest before the hammer strikes."""
    s[:] = 0.0


@njit(cache=True)
def truss_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: outputs at ``t_k``, then ``z ← Φ z + Γ f_k``. State: ``[z, scratch]``."""
    m, n_out = int(p[P.n_state]), int(p[P.n_out])
    phi, gamma = int(p[P.phi]), int(p[P.gamma])
    rows, feed = int(p[P.out]), int(p[P.feedthrough])
    out[0] = ag[k]
    force = out[0:1]
    z = s[:m]
    linear_map(p[rows : rows + n_out * m], p[feed : feed + n_out], z, force, out[1 : 1 + n_out])
    command[0] = out[int(p[P.command_out])] if p[P.command_out] > 0 else 0.0
    linear_map(p[phi : phi + m * m], p[gamma : gamma + m], z, force, s[m : 2 * m])
    z[:] = s[m : 2 * m]


@method("proof_mass_control", ("structure", "actuator", "feedback", "hammer", "stability_map"))
def _from_toml(ctx: Context) -> ProofMassControlTest:
    """``[run] method = "proof_mass_control"``: an impulse-hammer test of the truss."""
    truss = build_truss(ctx)
    hv = ctx.values("hammer", HAMMER_FIELDS)
    duration = ctx.resolved["run"]["duration"]
    if duration is None:
        raise ConfigError("run.duration", "(missing)", "the length of the record, e.g. '4 s'")
    n_steps = int(np.floor(duration / ctx.dt + 1e-9)) + 1
    force = hammer_pulse(hv["peak_force"], hv["pulse_duration"], ctx.dt, n_steps)
    ctx.excitation_frequency = 0.5 / hv["pulse_duration"]  # the half sine's own frequency
    return ProofMassControlTest(
        truss, hv["node"], tuple(hv["responses"]), force, ctx.dt, keep_map=ctx.member == 0
    )
