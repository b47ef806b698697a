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

- ``experimental_dofs = [(node, dof), …]`` — one per device, in device order: where the
  measured restoring forces are imposed and the target displacements read;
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
        self.experimental = _dofs(namespace, "experimental_dofs", script)
        response = namespace.get("response_dofs", self.experimental)
        self.response = _dofs({"response_dofs": response}, "response_dofs", script)
        self.mass = np.array([self._mass(node, dof) for node, dof in self.experimental])
        ops.timeSeries("Constant", _FORCE_SERIES)
        ops.pattern("Plain", _FORCE_SERIES, _FORCE_SERIES)
        for j, (node, dof) in enumerate(self.experimental):
            load = [0.0] * len(ops.nodeDisp(node))
            load[dof - 1] = 1.0
            ops.load(node, *load)
            ops.parameter(_FORCE_SERIES + j, "loadPattern", _FORCE_SERIES, "loadAtNode", node, dof)
            ops.updateParameter(_FORCE_SERIES + j, 0.0)
        self.force = np.zeros(len(self.experimental))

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
                where, (node, dof), "DOFs with a nodal mass (the held force's jump needs it)"
            )
        return float(masses[dof - 1])

    @property
    def n_devices(self) -> int:
        """Experimental DOFs (devices)."""
        return len(self.experimental)

    def advance(self, force: np.ndarray) -> None:
        """One step ``t_k → t_{k+1}`` with the device forces ``force`` (N) held over it
        (module docstring): the acceleration's jump, the loads ``−f``, ``analyze(1, dt)``.

        Raises
        ------
        HybridlabError
            When OpenSees' analysis fails.
        """
        ops = self.ops
        jumped = False
        for j, (node, dof) in enumerate(self.experimental):
            jump = force[j] - self.force[j]
            if jump != 0.0:
                accel = ops.nodeAccel(node, dof) - jump / self.mass[j]
                ops.setNodeAccel(node, dof, accel, "-commit")
                ops.updateParameter(_FORCE_SERIES + j, -float(force[j]))
                jumped = True
        if jumped:
            ops.domainChange()
        self.force[:] = force
        if ops.analyze(1, self.dt) != 0:
            raise HybridlabError(
                f"{self.script}: OpenSees' analyze(1, {self.dt:g}) failed at "
                f"t = {ops.getTime():.6g} s"
            )

    def device(self, j: int) -> tuple[float, float, float]:
        """Displacement, velocity and acceleration of experimental DOF ``j`` (m, m/s, m/s²)."""
        node, dof = self.experimental[j]
        ops = self.ops
        return ops.nodeDisp(node, dof), ops.nodeVel(node, dof), ops.nodeAccel(node, dof)

    def response_state(self) -> tuple[list[float], list[float]]:
        """Displacements and velocities of the response DOFs (m, m/s)."""
        ops = self.ops
        return (
            [ops.nodeDisp(node, dof) for node, dof in self.response],
            [ops.nodeVel(node, dof) for node, dof in self.response],
        )
