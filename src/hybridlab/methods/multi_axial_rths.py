"""Multi-axial RTHS: several actuators load the interface DOFs through a rigid coupler.

The structure is split at its interface DOFs (the maRTHS benchmark: translation ``x`` and
rotation ``θ`` of the first-story bay, ``../shared/benchmarks/marths.md``). The numerical
substructure is integrated by Newmark's average-acceleration scheme in the package's
incremental form; the experimental setup (:mod:`hybridlab.plants.coupler`) maps the trial
DOFs to actuator strokes and the measured strokes back; a multi-input plant
(:mod:`hybridlab.plants.mimo`) moves the actuators. Each tick ``k`` (marths.md "Order of
one step"; ``measured`` is what the sensors read at ``t_k``):

1. the measured strokes ``s_m`` → the setup's inverse → the trial estimates ``d̂_k``;
2. the interface force of the physical part's model, ``F_k = K_f d̂ + C_f ḋ̂ + M_f d̈̂``
   with backward differences (0 at ``k = 0``) — the package has no load cells and
   computes the restoring force of the bay from the measured motion;
3. one Newmark step of the numerical substructure to ``t_k`` with ``F_k`` at the force
   DOFs (no extra delay), and of the reference structure with no force;
4. the targets: the trial DOFs of the new state ``d_k = S U_k`` → the setup's forward
   map → the target strokes ``s_t``;
5. the command of each actuator from its own compensator, ``u_i = G_i(s_t,i, s_m,i)``
   (:mod:`hybridlab.control.compensation`; the RLS form for the benchmark);
6. the lab applies the commands over ``[t_k, t_{k+1})``: the loop's only delay.

**Newmark (marths.md "Numerical integration").** With ``a₀ … a₇`` of ``γ = ½``,
``β = ¼``, ``K̄ = K + a₀ M + a₁ C`` inverted once,

    R = M (a₀U + a₂V + a₃A) + C (a₁U + a₄V + a₅A) − Γ F − M_g ι ẍ_g,k,   U⁺ = K̄⁻¹ R,
    A⁺ = a₀ (U⁺ − U) − a₂ V − a₃ A,   V⁺ = V + a₆ A + a₇ A⁺,

the acceleration carried from step to step (the frame's rotations are massless, so there
is no ``M⁻¹``). ``M_g`` is the whole frame's mass: the bay's measured force is relative
(its actuators stand on the strong floor), so the ground still loads the mass the
partition removed (as :func:`hybridlab.methods.rths.split_structure`).

**Energy balance** (relative motion; Uang & Bertero 1990), in J, of the numerical
substructure, from its own ``M``, ``C``, ``K`` and the load ``M_g ι``, with the channels
and the trapezoid sums of :mod:`hybridlab.integrators.substructure`: from
``M Ü + C U̇ + K U = −M_g ι ẍ_g − Γ F`` times ``dU``, each step ``t_{k−1} → t_k``
accumulates, with ``ΔU = U_k − U_{k−1}``::

    E_I = −Σ ΔUᵀ M_g ι (ẍ_g,k−1 + ẍ_g,k)/2     input
    E_D = Σ ΔUᵀ C (U̇_k−1 + U̇_k)/2              damping
    E_F = Σ ΔUᵀ Γ (F_k−1 + F_k)/2               interface (into the physical part)

and the state gives ``E_K = ½ U̇ᵀ M U̇`` and ``E_S = ½ Uᵀ K U``; the balance error is
``E_I − E_K − E_D − E_S − E_F``. The interface force enters the trapezoid as the load
does: Newmark's scheme holds equilibrium at both ends of the step, with ``F_{k−1}`` and
``F_k``, not a force held over it. For γ = ½, β = ¼ and symmetric ``M``, ``C``, ``K``
these sums are the scheme's own energy identity, so the balance error is round-off
(up to the first step's start from rest, ``A_0 = 0``, with ``ẍ_g,0`` and ``F_0`` that
may differ from 0); the interface energy carries what the loop's delay and the physical
part's model do (``[run] energy = false`` leaves the channels out).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Limit, Pack, PhysicalSide, channel_index
from hybridlab.control.compensation import Compensator, compensator_step
from hybridlab.errors import ConfigError
from hybridlab.integrators.substructure import ENERGIES
from hybridlab.parts import offsets, slot
from hybridlab.plants.coupler import (
    IDENTITY,
    C,
    G,
    RigidLinkSetup,
    setup_forward,
    setup_inverse,
    setup_scratch_size,
)
from hybridlab.registry import (
    Context,
    Field,
    excitation_samples,
    method,
    part,
    read_limits,
)
from hybridlab.structures.marths import (
    STORY_DOFS,
    THETA_DOF,
    THETA_FREE_DOF,
    X_DOF,
    Frame,
    bay_model,
    reference_frame,
)

FIELDS = (
    ("n_dof", "1"), ("n_trial", "1"), ("n_act", "1"), ("n_force", "1"), ("n_response", "1"),
    ("dt", "s"), ("newmark", "1"), ("trial_map", "1"), ("trial_dofs", "1"),
    ("force_dofs", "1"), ("response_dofs", "1"), ("force_model", "1"), ("measured", "1"),
    ("setup", "1"), ("compensator_size", "1"), ("compensator_width", "1"),
    ("compensators", "1"), ("numerical_state", "1"), ("reference_state", "1"),
    ("compensator_state", "1"), ("scratch", "1"), ("energy", "1"),
    ("energy_matrices", "1"), ("energy_state", "1"),
)  # fmt: skip
"""The header of :func:`marths_step`'s row (:class:`~hybridlab.contracts.Pack`): the
DOFs, trial DOFs, actuators, interface forces and recorded responses, the sample, where
the Newmark maps, the trial map and DOFs, the force and response DOFs, the force model,
the strokes' channel indices and the setup's row start, each compensator's state size
(−1: none) and row width, where their rows start, where the numerical, reference and
compensator states and the scratch start, the energy flag (1: recorded), where the
energy matrices and the energies' state start."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.n_act]``)."""


@dataclass(frozen=True)
class NewmarkSubstructure:
    """A linear structure for the package's Newmark scheme (module docstring).

    Attributes
    ----------
    mass, damping, stiffness
        ``M``, ``C``, ``K`` (n × n; SI); ``M`` may be singular.
    ground_load
        ``M_g ι`` (n,): the ground acceleration's load per unit acceleration (kg).
    force_dofs
        The DOFs (0-based) the interface forces act on, one per force.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    ground_load: np.ndarray
    force_dofs: tuple[int, ...]

    def maps(self, dt: float) -> np.ndarray:
        """``[P_U, P_V, P_A (n × n each), G_F (n × n_f), g (n), a₀, a₂, a₃, a₆, a₇]``:
        ``U⁺ = P_U U + P_V V + P_A A + G_F F + g ẍ_g``."""
        beta, gamma = 0.25, 0.5
        a0, a1, a2 = 1 / (beta * dt * dt), gamma / (beta * dt), 1 / (beta * dt)
        a3, a4, a5 = 1 / (2 * beta) - 1, gamma / beta - 1, dt / 2 * (gamma / beta - 2)
        a6, a7 = dt * (1 - gamma), gamma * dt
        m, c, k = self.mass, self.damping, self.stiffness
        kbar_inv = np.linalg.inv(k + a0 * m + a1 * c)
        gamma_f = np.zeros((m.shape[0], len(self.force_dofs)))
        for j, dof in enumerate(self.force_dofs):
            gamma_f[dof, j] = 1.0
        blocks = (
            kbar_inv @ (a0 * m + a1 * c),
            kbar_inv @ (a2 * m + a4 * c),
            kbar_inv @ (a3 * m + a5 * c),
            -kbar_inv @ gamma_f,
            -kbar_inv @ self.ground_load,
        )
        return np.concatenate([b.ravel() for b in blocks] + [np.array([a0, a2, a3, a6, a7])])

    def energy_matrices(self) -> np.ndarray:
        """``[M, C, K (n × n each), M_g ι (n)]`` for the energy sums (module docstring)."""
        blocks = (self.mass, self.damping, self.stiffness, self.ground_load)
        return np.concatenate([np.asarray(b, float).ravel() for b in blocks])


@dataclass(frozen=True)
class InterfaceForce:
    """The physical part's restoring force as a linear model of the trial DOFs.

    ``F = K_f d + C_f ḋ + M_f d̈`` (n_f × n_t each), the rates by backward differences;
    for the benchmark's bay :meth:`hybridlab.structures.marths.Bay.interface_matrices`.
    """

    stiffness: np.ndarray
    damping: np.ndarray
    mass: np.ndarray

    def row(self) -> np.ndarray:
        """``[K_f, C_f, M_f]`` packed row by row."""
        return np.concatenate([self.stiffness.ravel(), self.damping.ravel(), self.mass.ravel()])


class MultiAxialRTHS:
    """The multi-axial RTHS of the module docstring as a compiled part.

    Parameters
    ----------
    numerical, reference
        The numerical substructure and the whole structure (its reference run).
    trial_dofs, trial_signs
        The trial DOFs: ``d_j = sign_j U[dof_j]`` (0-based DOFs).
    response_dofs
        Further DOFs recorded for the criteria (numerical and reference).
    force
        The physical part's force model at ``numerical.force_dofs``.
    setup
        The experimental setup (trial DOFs ↔ actuator strokes).
    side
        The physical side: one command per actuator, ``measured_displacement_i`` each.
    compensators
        One compensator per actuator (``None``: the target stroke is the command).
    ground_acceleration
        ``(N,)`` ground acceleration (m/s²).
    trial_units
        Unit of each trial DOF (``"m"`` or ``"rad"``).
    energy
        Record the energy balance of the numerical substructure (module docstring;
        ``[run] energy``, default on).
    """

    name = "multi_axial_rths"
    summary = (
        ("trial_displacement_1", 1e3, "mm"),
        ("trial_displacement_2", 1.0, "rad"),
        ("command_voltage_1", 1.0, "V"),
        ("command_voltage_2", 1.0, "V"),
    )
    """Peaks ``hybridlab run`` prints: the trial DOFs and each actuator's drive voltage
    (the realisability check, :data:`hybridlab.plants.mimo.MARTHS_VOLTAGE_LIMIT`)."""
    kernel = ("hybridlab.methods.multi_axial_rths", "marths_step", "marths_reset")

    def __init__(
        self,
        numerical: NewmarkSubstructure,
        reference: NewmarkSubstructure,
        trial_dofs: Sequence[int],
        trial_signs: Sequence[float],
        response_dofs: Sequence[int],
        force: InterfaceForce,
        setup: RigidLinkSetup,
        side: PhysicalSide,
        compensators: Sequence[Compensator] | None,
        ground_acceleration: np.ndarray,
        dt: float,
        limits: Sequence[Limit] = (),
        ramp_time: float = 0.2,
        trial_units: Sequence[str] = ("m", "rad"),
        energy: bool = True,
    ) -> None:
        n_t, n_a = len(trial_dofs), setup.n_actuators
        if len(setup.dofs) != n_t or len(trial_signs) != n_t:
            raise ConfigError("setup.dofs", list(setup.dofs), f"{n_t} trial DOFs")
        if len(side.command_channels) != n_a:
            raise ConfigError("lab", len(side.command_channels), f"{n_a} actuator commands")
        f = force.stiffness.shape
        if f != (len(numerical.force_dofs), n_t):
            raise ConfigError("partition", f, "one force row per force DOF, a column per DOF")
        if compensators is not None and len(compensators) != n_a:
            raise ConfigError("compensator", len(compensators), f"{n_a}, one per actuator")
        self.numerical, self.reference = numerical, reference
        self.trial_dofs, self.trial_signs = list(trial_dofs), list(trial_signs)
        self.response_dofs = list(response_dofs)
        self.force, self.setup, self.side = force, setup, side
        self.compensators = list(compensators) if compensators else []
        self.excitation = np.ascontiguousarray(np.atleast_2d(ground_acceleration))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.batch = 1
        self.limits = list(limits)
        self.ramp_time = ramp_time
        self.energy = energy
        self.integrators: list = []
        self.measured_index = [
            channel_index(side.measurement_channels, f"measured_displacement_{i + 1}")
            for i in range(n_a)
        ]
        units = list(trial_units)
        n_r = len(self.response_dofs)
        self.output_channels = (
            Channel("ground_acceleration", "m/s^2"),
            *(Channel(f"trial_displacement_{j + 1}", units[j]) for j in range(n_t)),
            *(Channel(f"estimated_displacement_{j + 1}", units[j]) for j in range(n_t)),
            *(Channel(f"reference_trial_displacement_{j + 1}", units[j]) for j in range(n_t)),
            *(Channel(f"response_displacement_{j + 1}", "m") for j in range(n_r)),
            *(Channel(f"reference_response_displacement_{j + 1}", "m") for j in range(n_r)),
            *(Channel(f"target_stroke_{i + 1}", "m") for i in range(n_a)),
            *(Channel(f"stroke_command_{i + 1}", "m") for i in range(n_a)),
            *(Channel(f"interface_force_{j + 1}", "N") for j in range(len(force.stiffness))),
            *(Channel(f"energy_{name}", "J") for name in (ENERGIES if energy else ())),
        )
        self.command_outputs: tuple[str | None, ...] = tuple(
            f"stroke_command_{i + 1}" for i in range(n_a)
        )
        self.attributes: dict[str, object] = {
            "trial_dofs": [d + 1 for d in self.trial_dofs],
            "response_dofs": [d + 1 for d in self.response_dofs],
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        n = self.numerical.mass.shape[0]
        lab = getattr(self.side, "title", "remote physical side")
        return (
            f"multi-axial RTHS, {n}-DOF numerical substructure, "
            f"{self.setup.n_actuators} actuators, {lab}"
        )

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(1, P)`` and state size of :func:`marths_step`."""
        pack = Pack(tuple(name for name, _ in FIELDS), 1)
        n = self.numerical.mass.shape[0]
        n_t, n_a = len(self.trial_dofs), self.setup.n_actuators
        n_f, n_r = len(self.numerical.force_dofs), len(self.response_dofs)
        for name, value in (
            ("n_dof", n),
            ("n_trial", n_t),
            ("n_act", n_a),
            ("n_force", n_f),
            ("n_response", n_r),
            ("dt", self.dt),
        ):
            pack.add(name, value)
        nm = self.numerical.maps(self.dt)
        rm = self.reference.maps(self.dt)
        pack.add("newmark", np.concatenate((nm, rm)), (nm.size + rm.size,))
        pack.add("trial_map", np.array(self.trial_signs, float), (n_t,))
        pack.add("trial_dofs", np.array(self.trial_dofs, float), (n_t,))
        pack.add("force_dofs", np.array(self.numerical.force_dofs, float), (n_f,))
        pack.add("response_dofs", np.array(self.response_dofs or [0], float), (max(n_r, 1),))
        fm = self.force.row()
        pack.add("force_model", fm, (fm.size,))
        pack.add("measured", np.array(self.measured_index, float), (n_a,))
        srow = self.setup.row()
        pack.add("setup", srow, (srow.size,))
        rows = [c.row() for c in self.compensators] or [np.zeros(1)]
        width = max(r.size for r in rows)
        comp = np.zeros((len(rows), width))
        for i, r in enumerate(rows):
            comp[i, : r.size] = r
        c_size = max((c.state_size for c in self.compensators), default=0)
        pack.add("compensator_size", c_size if self.compensators else -1)
        pack.add("compensator_width", width)
        pack.add("compensators", comp.ravel(), (comp.size,))
        # state: trial estimates [d, ḋ] (2 n_t), last commands (n_a), strokes (n_a),
        # F (n_f), pose (3), numerical [U, V, A, U⁺] (4n), reference (4n), compensators
        head = 2 * n_t + 2 * n_a + n_f + 3
        pack.add("numerical_state", head)
        pack.add("reference_state", head + 4 * n)
        pack.add("compensator_state", head + 8 * n)
        scratch = head + 8 * n + n_a * max(c_size, 0)
        pack.add("scratch", scratch)
        pack.add("energy", 1.0 if self.energy else 0.0)
        em = self.numerical.energy_matrices()
        pack.add("energy_matrices", em, (em.size,))
        # energies: E_I, E_D, E_F (3), F_{k−1} (n_f), U_{k−1} and U̇_{k−1} (2n)
        energy_state = scratch + setup_scratch_size(n_a) + 2 * n_t
        pack.add("energy_state", energy_state)
        return pack.array(), energy_state + 3 + n_f + 2 * n


@njit(cache=True)
def marths_reset(p: np.ndarray, s: np.ndarray, ag: np.ndarray) -> None:
    """Structures at rest, nothing measured yet."""
    s[:] = 0.0


@njit(cache=True)
def _newmark(nm: np.ndarray, n: int, n_f: int, s: np.ndarray, f: np.ndarray, ag: float) -> None:
    """One step of the module docstring's Newmark scheme; ``s = [U, V, A, scratch]``."""
    nn = n * n
    pu, pv, pa, gf = 0, nn, 2 * nn, 3 * nn
    g = gf + n * n_f
    c = g + n
    a0, a2, a3, a6, a7 = nm[c], nm[c + 1], nm[c + 2], nm[c + 3], nm[c + 4]
    u, v, a, un = s[:n], s[n : 2 * n], s[2 * n : 3 * n], s[3 * n : 4 * n]
    for i in range(n):
        total = nm[g + i] * ag
        row = i * n
        for j in range(n):
            total += nm[pu + row + j] * u[j] + nm[pv + row + j] * v[j] + nm[pa + row + j] * a[j]
        for j in range(n_f):
            total += nm[gf + i * n_f + j] * f[j]
        un[i] = total
    for i in range(n):
        a_new = a0 * (un[i] - u[i]) - a2 * v[i] - a3 * a[i]
        v[i] = v[i] + a6 * a[i] + a7 * a_new
        a[i] = a_new
        u[i] = un[i]


@njit(cache=True)
def _energy_step(
    em: np.ndarray, n: int, fdof: np.ndarray, s: np.ndarray, e: np.ndarray,
    force: np.ndarray, ag0: float, ag1: float,
) -> None:  # fmt: skip
    """Add the step's input, damping and interface energy (J, module docstring):
    ``s = [U, U̇, …]`` after it, ``e = [E_I, E_D, E_F, F_{k−1}, U_{k−1}, U̇_{k−1}]``."""
    n_f = force.size
    c, mg = n * n, 3 * n * n
    old = 3 + n_f
    work_input, damping, interface = 0.0, 0.0, 0.0
    for i in range(n):
        du = s[i] - e[old + i]
        work_input += du * em[mg + i]
        inner = 0.0
        for j in range(n):
            inner += em[c + i * n + j] * (e[old + n + j] + s[n + j])
        damping += du * inner
    for j in range(n_f):
        dof = int(fdof[j])
        interface += (s[dof] - e[old + dof]) * (e[3 + j] + force[j])
    e[0] -= work_input * 0.5 * (ag0 + ag1)
    e[1] += 0.5 * damping
    e[2] += 0.5 * interface


@njit(cache=True)
def _energies(em: np.ndarray, n: int, s: np.ndarray, e: np.ndarray, out: np.ndarray) -> None:
    """:data:`ENERGIES` into ``out[:6]``: ``E_I``, ``½ U̇ᵀ M U̇``, ``E_D``, ``½ Uᵀ K U``,
    ``E_F`` and the balance error (module docstring)."""
    kinetic, strain = 0.0, 0.0
    k0 = 2 * n * n
    for i in range(n):
        mv, ku = 0.0, 0.0
        for j in range(n):
            mv += em[i * n + j] * s[n + j]
            ku += em[k0 + i * n + j] * s[j]
        kinetic += s[n + i] * mv
        strain += s[i] * ku
    out[0], out[1], out[2] = e[0], 0.5 * kinetic, e[1]
    out[3], out[4] = 0.5 * strain, e[2]
    out[5] = out[0] - out[1] - out[2] - out[3] - out[4]


@njit(cache=True)
def marths_step(
    k: int, p: np.ndarray, s: np.ndarray, ag: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring, steps 1–5)."""
    n, n_t, n_a = int(p[P.n_dof]), int(p[P.n_trial]), int(p[P.n_act])
    n_f, n_r, dt = int(p[P.n_force]), int(p[P.n_response]), p[P.dt]
    nm = p[int(p[P.newmark]) :]
    map_size = 3 * n * n + n * n_f + n + 5
    rm = nm[map_size:]
    tmap, tdof = int(p[P.trial_map]), int(p[P.trial_dofs])
    fm = p[int(p[P.force_model]) :]
    ps = p[int(p[P.setup]) :]
    meas = int(p[P.measured])
    d_est, rate = s[:n_t], s[n_t : 2 * n_t]
    last = s[2 * n_t : 2 * n_t + n_a]
    strokes = s[2 * n_t + n_a : 2 * n_t + 2 * n_a]
    force = s[2 * n_t + 2 * n_a : 2 * n_t + 2 * n_a + n_f]
    pose = s[2 * n_t + 2 * n_a + n_f : 2 * n_t + 2 * n_a + n_f + 3]
    ns = s[int(p[P.numerical_state]) : int(p[P.numerical_state]) + 4 * n]
    rs = s[int(p[P.reference_state]) : int(p[P.reference_state]) + 4 * n]
    scratch = s[int(p[P.scratch]) :]
    energy = p[P.energy] > 0.0
    em = p[int(p[P.energy_matrices]) :]
    es = s[int(p[P.energy_state]) :]
    fdof = p[int(p[P.force_dofs]) : int(p[P.force_dofs]) + n_f]
    n_scr = slot(G.end, (n_a,))  # the setup's inverse scratch
    prev = scratch[n_scr : n_scr + n_t]
    acc = scratch[n_scr + n_t : n_scr + 2 * n_t]
    # step 1: the measured strokes → the trial estimates
    for i in range(n_a):
        strokes[i] = measured[int(p[meas + i])]
    setup_inverse(ps, strokes, pose, scratch)
    kind = int(ps[C.kind])
    for j in range(n_t):
        prev[j] = d_est[j]
    if kind == IDENTITY:  # the strokes are the trial DOFs
        for j in range(n_t):
            d_est[j] = strokes[j]
    else:
        col = 0
        for dof in range(3):
            if ps[C.free + dof] > 0.0:
                d_est[col] = pose[dof]
                col += 1
    # step 2: the interface force from backward differences (0 at k = 0)
    for j in range(n_t):
        new_rate = (d_est[j] - prev[j]) / dt if k > 0 else 0.0
        acc[j] = (new_rate - rate[j]) / dt if k > 0 else 0.0
        rate[j] = new_rate
    for i in range(n_f):
        total = 0.0
        for j in range(n_t):
            row = i * n_t + j
            total += fm[row] * d_est[j]
            total += fm[n_f * n_t + row] * rate[j]
            total += fm[2 * n_f * n_t + row] * acc[j]
        force[i] = total
    # step 3: Newmark to t_k with F_k; the reference without it; the energies
    if k > 0:
        if energy:
            es[3 + n_f : 3 + n_f + 2 * n] = ns[: 2 * n]
        _newmark(nm, n, n_f, ns, force, ag[k])
        if energy:
            _energy_step(em, n, fdof, ns, es, force, ag[k - 1], ag[k])
        zero = scratch[n_scr + 2 * n_t : n_scr + 2 * n_t]
        _newmark(rm, n, 0, rs, zero, ag[k])
    if energy:
        es[3 : 3 + n_f] = force
    # step 4: the targets
    target = scratch[:n_a]
    trial = scratch[4 * n_a : 4 * n_a + 3]
    trial[0], trial[1], trial[2] = 0.0, 0.0, 0.0
    kind = int(ps[C.kind])
    col = 0
    for dof in range(3):
        if kind != IDENTITY and ps[C.free + dof] > 0.0:
            trial[dof] = p[tmap + col] * ns[int(p[tdof + col])]
            col += 1
    if kind == IDENTITY:
        for j in range(n_t):
            target[j] = p[tmap + j] * ns[int(p[tdof + j])]
    else:
        setup_forward(ps, trial, target)
    # step 5: the commands
    c_size = int(p[P.compensator_size])
    pc = p[int(p[P.compensators]) :]
    c0 = int(p[P.compensator_state])
    width = int(p[P.compensator_width])
    out_t = 1
    out_e = out_t + n_t
    out_r = out_e + n_t
    out_rr = out_r + n_t
    out_ref = out_rr + n_r
    out_st = out_ref + n_r
    out_cmd = out_st + n_a
    out_f = out_cmd + n_a
    for i in range(n_a):
        if c_size >= 0:
            pc_i = pc[i * width :]
            sc = s[c0 + i * c_size : c0 + (i + 1) * c_size]
            last[i] = compensator_step(pc_i, sc, target[i], 0.0, 0.0, strokes[i])
        else:
            last[i] = target[i]
        command[i] = last[i]
        out[out_st + i] = target[i]
        out[out_cmd + i] = command[i]
    out[0] = ag[k]
    for j in range(n_t):
        dof = int(p[tdof + j])
        out[out_t + j] = p[tmap + j] * ns[dof]
        out[out_e + j] = d_est[j]
        out[out_r + j] = p[tmap + j] * rs[dof]
    rdof = int(p[P.response_dofs])
    for j in range(n_r):
        out[out_rr + j] = ns[int(p[rdof + j])]
        out[out_ref + j] = rs[int(p[rdof + j])]
    for i in range(n_f):
        out[out_f + i] = force[i]
    if energy:
        _energies(em, n, ns, es, out[out_f + n_f : out_f + n_f + 6])


PHYSICAL = ("bay", "ideal")
"""``[partition] physical``: the bay's own model, or exactly what the partition subtracts
(``KP``, ``CP`` and the 902.527 kg at x27; fed back through an identity setup of three
actuators, the partition-consistency check)."""


@part("structure", "marths", {"folder": Field("str", "")})
def _marths_structure(v: dict[str, Any], ctx: Context) -> Frame:
    folder = v["folder"]
    if folder:
        path = Path(folder)
        folder_path = path if path.is_absolute() else (ctx.base_dir / path).resolve()
        return reference_frame(folder_path)
    return reference_frame()


def marths_parts(
    frame: Frame, physical: str
) -> tuple[NewmarkSubstructure, NewmarkSubstructure, list, list, InterfaceForce, list[str]]:
    """The benchmark's substructures, trial DOFs and force model for ``physical``.

    Returns
    -------
    tuple
        ``(numerical, reference, trial_dofs, trial_signs, force, trial_units)``.
    """
    ground = frame.mass @ frame.influence
    if physical == "bay":
        force_dofs = (X_DOF, THETA_DOF, THETA_FREE_DOF)  # Fx, M21, M29
        trial, signs, units = [X_DOF, THETA_DOF], [1.0, -1.0], ["m", "rad"]
        force = InterfaceForce(*bay_model().interface_matrices())
    elif physical == "ideal":
        force_dofs = Frame.IDEAL_DOFS
        trial, signs, units = list(Frame.IDEAL_DOFS), [1.0, 1.0, 1.0], ["m", "rad", "rad"]
        removed = np.zeros((3, 3))  # M_N loses the bay's mass at x27 only
        removed[0, 0] = frame.ideal_mass[0, 0]
        force = InterfaceForce(frame.ideal_stiffness, frame.ideal_damping, removed)
    else:
        raise ConfigError("partition.physical", physical, "one of " + ", ".join(PHYSICAL))
    numerical = NewmarkSubstructure(
        frame.numerical_mass,
        frame.numerical_damping,
        frame.numerical_stiffness,
        ground,
        tuple(force_dofs),
    )
    reference = NewmarkSubstructure(frame.mass, frame.damping, frame.stiffness, ground, ())
    return numerical, reference, trial, signs, force, units


@method(
    "multi_axial_rths",
    ("structure", "excitation", "partition", "setup", "lab", "compensator", "limits"),
)
def _from_toml(ctx: Context) -> MultiAxialRTHS:
    """``[run] method = "multi_axial_rths"``: one batch member (module docstring)."""
    frame = ctx.build("structure", default={"type": "marths"})
    if not isinstance(frame, Frame):
        raise ConfigError("structure.type", "(not marths)", "'marths' (the benchmark frame)")
    ag = excitation_samples(ctx, ctx.build("excitation"))
    split = ctx.values("partition", {"physical": Field("str", "bay", choices=PHYSICAL)})
    numerical, reference, trial, signs, force, units = marths_parts(frame, split["physical"])
    setup = ctx.build("setup", default={"type": "two_actuator_coupler"})
    lab = ctx.build("lab", default={"type": "marths"})
    compensator = ctx.build("compensator", default={"type": "none"})
    n_a = setup.n_actuators
    if compensator is None:
        compensators = None
    elif isinstance(compensator, tuple):
        compensators = list(compensator)
    else:
        compensators = [compensator] * n_a
    limits = read_limits(ctx, lab.plant.limit_kinds, lab.plant.limit_presets)
    ramp_time = limits.pop("ramp_time")
    test = MultiAxialRTHS(
        numerical,
        reference,
        trial,
        signs,
        list(STORY_DOFS),
        force,
        setup,
        lab,
        compensators,
        ag,
        ctx.dt,
        limits=lab.limits(limits),
        ramp_time=ramp_time,
        trial_units=units,
        energy=ctx.resolved["run"]["energy"],
    )
    test.attributes.update(ctx.attributes)
    return test
