"""A grillage model: nodes, elements, sections, point masses and clamped supports.

The global matrices are assembled from the element matrices of
:mod:`hybridlab.structures.fe.elements` (3 DOF per node, ``(w, θx, θy)``); point masses act
on the translations only (the joints of 002 §2.2, "concentrated mass … treated as
rigid"); a clamped node loses all three DOFs (002 §2.1: nodes 15 and 16). The free DOFs
keep the node order, ``w, θx, θy`` within each node.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hybridlab.errors import ConfigError
from hybridlab.structures.fe.elements import (
    DOF_NAMES,
    DOFS_PER_NODE,
    Section,
    element_matrices,
)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GrillageModel:
    """A planar grillage (module docstring); node numbers are 1-based as in 002 Fig. 1.

    Parameters
    ----------
    nodes
        (n, 2) node coordinates x, y (m); node ``i + 1`` is row ``i``.
    elements
        ``(a, b, section)`` per element: the 1-based end nodes and a key of ``sections``.
    sections
        Section name → :class:`Section`.
    point_masses
        (n,) mass on each node's translation (kg); default none.
    clamped
        1-based numbers of the clamped nodes.
    lumped
        Lumped element masses (half on each end translation, rotations massless) instead
        of the consistent ones.
    """

    nodes: FloatArray
    elements: tuple[tuple[int, int, str], ...]
    sections: Mapping[str, Section]
    point_masses: FloatArray = None  # type: ignore[assignment]
    clamped: tuple[int, ...] = ()
    lumped: bool = False
    _free: NDArray[np.int64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        nodes = np.array(self.nodes, dtype=np.float64)
        if nodes.ndim != 2 or nodes.shape[1] != 2 or nodes.shape[0] < 2:
            raise ConfigError("nodes", f"shape {nodes.shape}", "(n, 2) coordinates, n >= 2")
        if not np.all(np.isfinite(nodes)):
            raise ConfigError("nodes", "non-finite coordinates", "finite x, y (m)")
        n = nodes.shape[0]
        elements = []
        for i, element in enumerate(self.elements):
            if len(element) != 3:
                raise ConfigError(f"elements[{i}]", element, "(node a, node b, section)")
            a, b, name = element
            for node in (a, b):
                if isinstance(node, bool) or not isinstance(node, int | np.integer):
                    raise ConfigError(f"elements[{i}]", element, f"node numbers 1 to {n}")
                if not 1 <= node <= n:
                    raise ConfigError(f"elements[{i}]", element, f"node numbers 1 to {n}")
            if a == b:
                raise ConfigError(f"elements[{i}]", element, "two different nodes")
            if name not in self.sections:
                raise ConfigError(
                    f"elements[{i}]", element, "a section among " + ", ".join(self.sections)
                )
            elements.append((int(a), int(b), str(name)))
        if not elements:
            raise ConfigError("elements", [], "at least one element")
        masses = np.zeros(n) if self.point_masses is None else np.array(self.point_masses, float)
        if masses.shape != (n,) or not np.all(np.isfinite(masses)) or np.any(masses < 0):
            raise ConfigError("point_masses", f"shape {masses.shape}", f"{n} masses >= 0 (kg)")
        clamped = tuple(sorted({int(c) for c in self.clamped}))
        if any(not 1 <= c <= n for c in clamped):
            raise ConfigError("clamped", list(self.clamped), f"node numbers 1 to {n}")
        fixed = {DOFS_PER_NODE * (c - 1) + j for c in clamped for j in range(DOFS_PER_NODE)}
        free = np.array([d for d in range(DOFS_PER_NODE * n) if d not in fixed], dtype=np.int64)
        set_ = object.__setattr__
        set_(self, "nodes", nodes)
        set_(self, "elements", tuple(elements))
        set_(self, "point_masses", masses)
        set_(self, "clamped", clamped)
        set_(self, "_free", free)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.nodes.shape[0])

    @property
    def free_dofs(self) -> NDArray[np.int64]:
        """Global indices (``3·(node − 1) + j``) of the free DOFs, ascending."""
        return self._free

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Names of the free DOFs, ``w1``, ``theta_x1``, ``theta_y1``, ``w2``, …"""
        return tuple(f"{DOF_NAMES[d % DOFS_PER_NODE]}{d // DOFS_PER_NODE + 1}" for d in self._free)

    def dof(self, node: int, kind: str = "w") -> int:
        """Index among the free DOFs of ``kind`` (``w``, ``theta_x``, ``theta_y``) at a node.

        Raises
        ------
        ConfigError
            When the node does not exist or is clamped.
        """
        if kind not in DOF_NAMES:
            raise ConfigError("dof", kind, "one of " + ", ".join(DOF_NAMES))
        if isinstance(node, bool) or not isinstance(node, int | np.integer):
            raise ConfigError("node", node, f"a node number from 1 to {self.n_nodes}")
        if not 1 <= node <= self.n_nodes:
            raise ConfigError("node", node, f"a node number from 1 to {self.n_nodes}")
        where = np.searchsorted(self._free, DOFS_PER_NODE * (node - 1) + DOF_NAMES.index(kind))
        if where >= self._free.size or self._free[where] != DOFS_PER_NODE * (node - 1) + (
            DOF_NAMES.index(kind)
        ):
            raise ConfigError("node", node, "a node that is not clamped")
        return int(where)

    @property
    def translation_dofs(self) -> NDArray[np.int64]:
        """Free-DOF indices of the translations ``w`` of the free nodes, in node order."""
        return np.flatnonzero(self._free % DOFS_PER_NODE == 0)

    @property
    def free_nodes(self) -> tuple[int, ...]:
        """1-based numbers of the nodes that are not clamped."""
        return tuple(int(d // DOFS_PER_NODE + 1) for d in self._free[self.translation_dofs])

    def element_lengths(self) -> FloatArray:
        """(n_el,) element lengths (m)."""
        a = np.array([e[0] - 1 for e in self.elements])
        b = np.array([e[1] - 1 for e in self.elements])
        return np.hypot(*(self.nodes[b] - self.nodes[a]).T)

    @property
    def total_mass(self) -> float:
        """Elements ``Σ ρA L`` plus point masses, clamped nodes included (kg)."""
        per_length = np.array([self.sections[e[2]].mass_per_length for e in self.elements])
        return float(per_length @ self.element_lengths() + self.point_masses.sum())

    def assemble(self) -> tuple[FloatArray, FloatArray]:
        """Global stiffness and mass of all ``3n`` DOFs, supports not yet applied.

        Returns
        -------
        stiffness, mass
            (3n, 3n) matrices (N/m, kg and their rotational counterparts).
        """
        size = DOFS_PER_NODE * self.n_nodes
        k = np.zeros((size, size))
        m = np.zeros((size, size))
        for a, b, name in self.elements:
            ke, me = element_matrices(
                self.nodes[a - 1], self.nodes[b - 1], self.sections[name], self.lumped
            )
            index = np.r_[
                DOFS_PER_NODE * (a - 1) + np.arange(3), DOFS_PER_NODE * (b - 1) + np.arange(3)
            ]
            k[np.ix_(index, index)] += ke
            m[np.ix_(index, index)] += me
        translations = np.arange(0, size, DOFS_PER_NODE)
        m[translations, translations] += self.point_masses
        return 0.5 * (k + k.T), 0.5 * (m + m.T)

    def matrices(self) -> tuple[FloatArray, FloatArray]:
        """Stiffness and mass of the free DOFs (:attr:`dof_names` order)."""
        k, m = self.assemble()
        index = np.ix_(self._free, self._free)
        return k[index], m[index]
