"""An OpenSees model as the numerical substructure: ``[structure] type = "opensees"``.

The model is an openseespy script. hybridlab runs it in this process with two names set,

- ``dt`` — the test's time step (s);
- ``ground_acceleration`` — the ground acceleration at ``t_k = k·dt`` (m/s², a numpy
  array of the whole run),

and the script builds the model, its ground-motion pattern (e.g. a ``Path`` time series
of ``ground_acceleration`` in a ``UniformExcitation`` pattern, or nodal loads
``−m_i ẍ_g`` in a ``Plain`` one) and its transient analysis (constraints, numberer,
system, algorithm, integrator, ``analysis('Transient')``) — the script chooses them. It
names the DOFs hybridlab exchanges:

- ``experimental_dofs = [(node, dof), …]`` — one per device, in device order. A pair is
  *force-imposed*: the measured restoring force is imposed there and the target
  displacement read. A triple ``(node, dof, "displacement")`` is *displacement-imposed*:
  hybridlab drives that DOF of the model and reads its reaction (below);
  ``(node, dof, "force")`` is the pair's mode spelt out;
- ``response_dofs = [(node, dof), …]`` (optional, default the experimental ones) — the
  DOFs recorded as ``floor_displacement_i`` and ``floor_velocity_i``.

Each tick :meth:`OpenSeesSubstructure.advance` imposes the nodal loads ``−f_j`` (the
specimen's restoring force acts on the structure against its deformation,
``M ẍ + C ẋ + K x = −M ι ẍ_g − Γ f``) and runs ``analyze(1, dt)``; the displacement,
velocity and acceleration of each experimental DOF are then read back. This is the
reverse of ``hybridlab site serve``, where OpenSees calls hybridlab.

The force is held over the step, as the native substructure holds it
(:mod:`hybridlab.integrators.base`): a zero-order hold jumps at ``t_k`` by ``Δf``, so the
acceleration at the start of the step jumps by ``δa = −M⁻¹ Γ Δf``. OpenSees' integrators
carry the acceleration of the last step's end (equilibrium with the *last* force), so the
jump is set on the node (``setNodeAccel`` with ``-commit``, then ``domainChange`` so that
the integrator starts its step from the node's state). With lumped nodal masses ``m_j`` at
the experimental DOFs, ``δa_j = −Δf_j / m_j``; an experimental DOF without a nodal mass
is refused. With Newmark's average acceleration on both sides the two substructures then
advance by the same map (``tests/methods/test_rths_opensees.py``, within 1e-9).

**Displacement-imposed DOFs** are the displacement-command, force-feedback coupling of a
node partition (Belytschko & Mullen 1978, "Stability of explicit–implicit mesh partitions
in time integration", IJNME 12:1575–1586; the experimental node integrated explicitly as
in Nakashima et al. 1992's real-time pseudo-dynamic test). The DOF's equation of motion,
with its nodal mass ``m_j`` (read from the model) and relative acceleration ``a_j``,

    m_j a_j = −R_j − f_j,

is integrated by hybridlab with explicit Newmark (γ = ½, β = 0): ``R_j`` is the reaction
the model needs to hold the DOF where it is imposed (its elements' forces with damping,
Rayleigh and element inertia, less the script's loads at the DOF — the ground motion's
``−m_j ẍ_g`` included, whichever pattern applies it), ``f_j`` the specimen's measured
force. Each step ``t_k → t_{k+1}``:

1. the target ``d_{k+1} = d_k + dt v_k + dt²/2 a_k`` (explicit prediction), commanded at
   tick ``k``, so that the force measured at ``t_{k+1}`` is the specimen's at ``d_{k+1}``;
2. the model steps with the DOF at ``d_{k+1}`` — a unit ``sp`` constraint in a ``Plain``
   pattern whose ``Constant`` series' factor is an OpenSees parameter set each tick,
   imposed exactly by ``constraints('Transformation')`` — and at the velocity
   ``ṽ_{k+1} = v_k + dt a_k`` and acceleration ``a_k`` (set on the node: OpenSees leaves
   a constrained DOF's rate where it is);
3. ``R_{k+1}`` from ``reactions('-dynamic')`` less the node's own inertia ``m_j a_k``
   (hybridlab integrates that mass), then ``a_{k+1} = −(R_{k+1} + f_{k+1}) / m_j`` and
   ``v_{k+1} = v_k + dt/2 (a_k + a_{k+1})``.

The scheme is second-order accurate (the velocity predictor's ``O(dt²)`` error enters
``a`` through the damping and ``v`` one step later); it is stable while ``dt < 2/ω_j``,
``ω_j² = k_j/m_j`` with ``k_j`` the stiffness at the DOF, the specimen's included, with
the model's other DOFs held (Belytschko & Mullen's explicit-partition limit). A
penalty spring instead of the constraint would be inexact by the ratio of the model's
stiffness to the penalty; the transformation imposes the value itself. Another constraint
handler is refused (:meth:`OpenSeesSubstructure.check_imposed`).

openseespy's Linux wheel links ``libblas.so.3`` and ``liblapack.so.3`` and ships them in
``openseespylinux/lib``; :func:`openseespy` loads them first (by their full path, so that
the loader finds them by name), which lets the import succeed without ``LD_LIBRARY_PATH``.
One OpenSees domain lives in a process: one model, one batch member.
"""

from __future__ import annotations

import ctypes
import importlib.util
import runpy
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError, HybridlabError

INSTALL = 'pip install "hybridlab[opensees]" (in a clone: pip install ".[opensees]")'
"""How to add openseespy to an environment that has hybridlab."""

BUNDLED = (
    "libquadmath.so.0",
    "libgfortran.so.4",
    "libgomp.so.1",
    "libblas.so.3",
    "liblapack.so.3",
)
"""The libraries openseespy's Linux wheel ships in ``openseespylinux/lib``, in load order."""

_FORCE_SERIES = 9_000_001
"""Tags of the time series, load pattern and first parameter that impose the forces (far
from a script's own)."""

_IMPOSED = 9_100_001
"""Tags of the first imposed displacement's time series, ``Plain`` pattern and parameter
(one of each per displacement-imposed DOF)."""

MODES = ("force", "displacement")
"""How an experimental DOF is coupled: the measured force imposed, or the displacement."""


def bundled_library_folder() -> Path | None:
    """``openseespylinux/lib`` of this environment (found without importing openseespy),
    or ``None`` off Linux.

    Raises
    ------
    HybridlabError
        If openseespy is not installed in this environment.
    """
    if importlib.util.find_spec("openseespy") is None:
        raise HybridlabError(
            f"openseespy is not installed in {sys.prefix}; expected it there: {INSTALL}"
        )
    linux = importlib.util.find_spec("openseespylinux")
    if linux is None or not linux.submodule_search_locations:
        return None
    return Path(next(iter(linux.submodule_search_locations))) / "lib"


def openseespy() -> ModuleType:
    """``openseespy.opensees``, imported in this process (module docstring)."""
    if "openseespy.opensees" not in sys.modules:
        folder = bundled_library_folder()
        if folder is not None:
            for name in BUNDLED:
                if (folder / name).is_file():
                    ctypes.CDLL(str(folder / name), mode=ctypes.RTLD_GLOBAL)
    import openseespy.opensees as ops

    return ops


@dataclass(frozen=True)
class OpenSeesScript:
    """``[structure] type = "opensees"``: the script, run when the test starts.

    Parameters
    ----------
    script
        Path of the openseespy script (module docstring).
    """

    script: Path

    def start(self, dt: float, ground_acceleration: np.ndarray) -> OpenSeesSubstructure:
        """Run the script at ``dt`` (s) with ``ground_acceleration`` (m/s²); the model."""
        return OpenSeesSubstructure(self.script, dt, ground_acceleration)


def _dofs(namespace: dict[str, Any], name: str, script: Path) -> list[tuple[int, int]]:
    value = namespace.get(name)
    expected = "a list of (node, dof) pairs, e.g. [(1, 1)]"
    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(f"{script.name}: {name}", value, expected)
    out = []
    for pair in value:
        if (
            not isinstance(pair, list | tuple)
            or len(pair) != 2
            or not all(isinstance(i, int) and not isinstance(i, bool) for i in pair)
        ):
            raise ConfigError(f"{script.name}: {name}", value, expected)
        out.append((int(pair[0]), int(pair[1])))
    return out


def _experimental(namespace: dict[str, Any], script: Path) -> list[tuple[int, int, str]]:
    """``experimental_dofs`` as ``(node, dof, mode)``, a pair's mode ``"force"``."""
    value = namespace.get("experimental_dofs")
    where = f"{script.name}: experimental_dofs"
    expected = 'a list of (node, dof) or (node, dof, "force" | "displacement"), e.g. [(1, 1)]'
    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(where, value, expected)
    out: list[tuple[int, int, str]] = []
    for entry in value:
        if not isinstance(entry, list | tuple) or len(entry) not in (2, 3):
            raise ConfigError(where, entry, expected)
        node, dof, *mode = entry
        if not all(isinstance(i, int) and not isinstance(i, bool) for i in (node, dof)):
            raise ConfigError(where, entry, expected)
        if mode and mode[0] not in MODES:
            raise ConfigError(where, entry, f'the mode "force" or "displacement", not {mode[0]!r}')
        if any((node, dof) == (n, d) for n, d, _ in out):
            raise ConfigError(where, entry, "each (node, dof) once, in one mode")
        out.append((int(node), int(dof), mode[0] if mode else "force"))
    return out


class OpenSeesSubstructure:
    """The model the script built, stepped one ``analyze(1, dt)`` per tick.

    Parameters
    ----------
    script
        The openseespy script (module docstring).
    dt
        Time step (s).
    ground_acceleration
        Ground acceleration at the samples (m/s²), given to the script.
    """

    def __init__(self, script: Path, dt: float, ground_acceleration: np.ndarray) -> None:
        ops = openseespy()
        self.ops = ops
        self.dt = float(dt)
        self.script = script
        ops.wipe()
        names = {"dt": self.dt, "ground_acceleration": np.array(ground_acceleration, dtype=float)}
        try:
            namespace = runpy.run_path(str(script), init_globals=names, run_name="__opensees__")
        except Exception as err:
            raise HybridlabError(f"{script}: the OpenSees script failed: {err}") from err
        chosen = _experimental(namespace, script)
        self.experimental = [(node, dof) for node, dof, _ in chosen]
        self.imposed = [j for j, (*_, mode) in enumerate(chosen) if mode == "displacement"]
        """Devices whose displacement is imposed (the others' force is)."""
        self.loaded = [j for j, (*_, mode) in enumerate(chosen) if mode == "force"]
        """Devices whose measured force is imposed."""
        response = namespace.get("response_dofs", self.experimental)
        self.response = _dofs({"response_dofs": response}, "response_dofs", script)
        self.mass = np.array([self._mass(node, dof) for node, dof in self.experimental])
        if self.loaded:
            ops.timeSeries("Constant", _FORCE_SERIES)
            ops.pattern("Plain", _FORCE_SERIES, _FORCE_SERIES)
        for j in self.loaded:
            node, dof = self.experimental[j]
            load = [0.0] * len(ops.nodeDisp(node))
            load[dof - 1] = 1.0
            ops.load(node, *load)
            ops.parameter(_FORCE_SERIES + j, "loadPattern", _FORCE_SERIES, "loadAtNode", node, dof)
            ops.updateParameter(_FORCE_SERIES + j, 0.0)
        for j in self.imposed:  # ``sp`` adds to the pattern just made
            tag = _IMPOSED + j
            ops.timeSeries("Constant", tag, "-factor", 0.0)
            ops.pattern("Plain", tag, tag)
            ops.sp(*self.experimental[j], 1.0)
            ops.parameter(tag, "loadPattern", tag, "randomProcessDiscretizer", "factor")
        n_dev = len(self.experimental)
        self.force = np.zeros(n_dev)
        self.state = np.zeros((3, n_dev))
        """``d_k, v_k, a_k`` of the displacement-imposed DOFs (m, m/s, m/s²)."""
        self.reaction = np.zeros(n_dev)
        """``R_k`` of the displacement-imposed DOFs (N)."""

    def _mass(self, node: int, dof: int) -> float:
        where = f"{self.script.name}: experimental_dofs"
        try:
            masses = self.ops.nodeMass(node)
        except Exception:
            raise ConfigError(where, (node, dof), "nodes of the model") from None
        if not 1 <= dof <= len(masses):
            raise ConfigError(where, (node, dof), f"a DOF of node {node}, 1 to {len(masses)}")
        if not masses[dof - 1] > 0.0:
            raise ConfigError(
                where,
                (node, dof),
                "DOFs with a nodal mass (the held force's jump and the imposed DOF's "
                "equation of motion need it)",
            )
        return float(masses[dof - 1])

    @property
    def n_devices(self) -> int:
        """Experimental DOFs (devices)."""
        return len(self.experimental)

    def check_imposed(self) -> None:
        """Refuse a constraint handler that does not impose a displacement exactly or
        does not leave the DOF's velocity as set.

        One step with each displacement-imposed DOF at 1 µm and 1 mm/s; the model is spent
        (build it afresh to run it).

        Raises
        ------
        ConfigError
            When a DOF is not where it was imposed (``constraints('Plain')`` takes every
            ``sp`` as zero, ``'Penalty'`` misses it by the penalty's compliance) or its
            velocity was integrated over (``'Lagrange'``, which keeps the DOF's equation).
        """
        ops = self.ops
        for j in self.imposed:
            ops.updateParameter(_IMPOSED + j, 1e-6)
            ops.setNodeVel(*self.experimental[j], 1e-3)
        self._analyze()
        for j in self.imposed:
            node, dof = self.experimental[j]
            found = ops.nodeDisp(node, dof), ops.nodeVel(node, dof)
            if abs(found[0] - 1e-6) > 1e-15 or found[1] != 1e-3:
                raise ConfigError(
                    f"{self.script.name}: constraints",
                    f"DOF {(node, dof)} at {found[0]:.6g} m and {found[1]:.6g} m/s where "
                    "1e-06 m and 0.001 m/s were imposed",
                    "constraints('Transformation'), which imposes a displacement-imposed "
                    "DOF exactly and leaves its velocity as set",
                )

    def advance(self, force: np.ndarray) -> None:
        """One step ``t_k → t_{k+1}`` (module docstring): with the forces ``force`` (N)
        held at the force-imposed DOFs — the acceleration's jump, the loads ``−f`` — and
        the targets of the displacement-imposed ones; ``analyze(1, dt)``; then those DOFs'
        reactions, accelerations and next targets with their measured forces ``force``.

        Raises
        ------
        HybridlabError
            When OpenSees' analysis fails.
        """
        ops = self.ops
        jumped = False
        for j in self.loaded:
            node, dof = self.experimental[j]
            jump = force[j] - self.force[j]
            if jump != 0.0:
                accel = ops.nodeAccel(node, dof) - jump / self.mass[j]
                ops.setNodeAccel(node, dof, accel, "-commit")
                ops.updateParameter(_FORCE_SERIES + j, -float(force[j]))
                jumped = True
        if jumped:
            ops.domainChange()
        d, v, a = self.state
        h = self.dt
        for j in self.imposed:
            node, dof = self.experimental[j]
            d[j], predicted, _ = self._prediction(j)
            ops.updateParameter(_IMPOSED + j, d[j])
            ops.setNodeVel(node, dof, predicted)
            ops.setNodeAccel(node, dof, float(a[j]))
        self.force[:] = force
        self._analyze()
        if self.imposed:
            ops.reactions("-dynamic")
        for j in self.imposed:
            node, dof = self.experimental[j]
            self.reaction[j] = ops.nodeReaction(node, dof) - self.mass[j] * a[j]
            accel = -(self.reaction[j] + force[j]) / self.mass[j]
            v[j] += 0.5 * h * (a[j] + accel)
            a[j] = accel

    def _analyze(self) -> None:
        if self.ops.analyze(1, self.dt) != 0:
            raise HybridlabError(
                f"{self.script}: OpenSees' analyze(1, {self.dt:g}) failed at "
                f"t = {self.ops.getTime():.6g} s"
            )

    def device(self, j: int) -> tuple[float, float, float]:
        """The target of experimental DOF ``j`` (m, m/s, m/s²): a force-imposed DOF's
        displacement, velocity and acceleration now, at ``t_k``; a displacement-imposed
        DOF's explicit prediction for ``t_{k+1}``, ``d_k + dt v_k + dt²/2 a_k`` with
        ``v_k + dt a_k`` and ``a_k`` (module docstring)."""
        if j in self.imposed:
            return self._prediction(j)
        node, dof = self.experimental[j]
        ops = self.ops
        return ops.nodeDisp(node, dof), ops.nodeVel(node, dof), ops.nodeAccel(node, dof)

    def displacements(self) -> np.ndarray:
        """The model's displacement at each experimental DOF now (m or rad, ``nodeDisp``;
        a displacement-imposed DOF is where it was imposed)."""
        return np.array([self.ops.nodeDisp(node, dof) for node, dof in self.experimental])

    def _prediction(self, j: int) -> tuple[float, float, float]:
        d, v, a = (float(x) for x in self.state[:, j])
        h = self.dt
        return d + h * v + 0.5 * h * h * a, v + h * a, a

    def response_state(self) -> tuple[list[float], list[float]]:
        """Displacements and velocities of the response DOFs (m, m/s); a
        displacement-imposed DOF's velocity is hybridlab's ``v_k``, not the predictor
        the model was given."""
        ops = self.ops
        imposed = {self.experimental[j]: self.state[1, j] for j in self.imposed}
        return (
            [ops.nodeDisp(node, dof) for node, dof in self.response],
            [
                float(imposed[node, dof]) if (node, dof) in imposed else ops.nodeVel(node, dof)
                for node, dof in self.response
            ],
        )
