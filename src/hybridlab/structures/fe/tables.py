"""The TOML form of a grillage model, ``[structure] type = "fe"``.

.. code-block:: toml

    [structure]
    type = "fe"
    clamped = [15, 16]                # node numbers
    joint_mass = "0.255502 kg"        # on every node's translation (optional)
    mass_matrix = "consistent"        # or "lumped"
    reduce_to = "translations"        # Guyan onto the free translations, or "none"
    damping_ratio = "1 %"             # every mode, 002 Eq. (1)

    [structure.sections.tube]         # a round tube
    outer_diameter = "25 mm"
    inner_diameter = "23 mm"
    youngs_modulus = "70 GPa"
    poisson_ratio = 0.33
    density = "2700 kg/m^3"

    [structure.nodes]                 # node number = [x, y]
    1 = ["3.5 m", "0.5 m"]

    [structure.elements]              # element number = [node a, node b, section]
    1 = [1, 2, "tube"]

    [structure.point_masses]          # node number = extra mass (optional)
    8 = "0.1 kg"

Nodes and elements are numbered 1, 2, … without gaps.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field
from hybridlab.structures.damping import modal_damping
from hybridlab.structures.fe.elements import Section
from hybridlab.structures.fe.model import GrillageModel
from hybridlab.structures.linear import LinearStructure
from hybridlab.structures.reduction import guyan
from hybridlab.units import parse_quantity

GRILLAGE_FIELDS: dict[str, Field] = {
    "nodes": Field("table"),
    "elements": Field("table"),
    "sections": Field("table"),
    "clamped": Field("int", [], many=True),
    "joint_mass": Field("mass", 0.0),
    "point_masses": Field("table", {}),
    "mass_matrix": Field("str", "consistent", choices=("consistent", "lumped")),
    "reduce_to": Field("str", "none", choices=("none", "translations")),
    "damping_ratio": Field("ratio", 0.0),
}
"""Keys of ``[structure] type = "fe"`` (module docstring)."""

TUBE_FIELDS: dict[str, Field] = {
    "outer_diameter": Field("length"),
    "inner_diameter": Field("length"),
    "youngs_modulus": Field("pressure"),
    "poisson_ratio": Field("dimensionless"),
    "density": Field("density"),
}


def _numbered(table: Mapping[str, Any], key: str) -> list[Any]:
    """Values of a table keyed 1, 2, …, n, in that order."""
    if not table:
        raise ConfigError(key, table, "a table numbered 1, 2, … (at least one entry)")
    numbers = []
    for name in table:
        if not str(name).isdigit():
            raise ConfigError(f"{key}.{name}", table[name], "entries keyed 1, 2, … n")
        numbers.append(int(name))
    if sorted(numbers) != list(range(1, len(numbers) + 1)):
        raise ConfigError(key, sorted(numbers), f"entries numbered 1 to {len(numbers)}, no gap")
    return [table[str(i)] for i in range(1, len(numbers) + 1)]


def read_grillage(
    values: Mapping[str, Any], ctx: Context, key: str = "structure"
) -> GrillageModel:
    """Build the :class:`GrillageModel` of a parsed ``[structure] type = "fe"`` table.

    Parameters
    ----------
    values
        The table read with :data:`GRILLAGE_FIELDS`.
    ctx
        The configuration context (reads the section sub-tables with their units).
    key
        Dotted name of the table, for messages.
    """
    sections = {}
    for name, table in values["sections"].items():
        v = ctx.read(table, f"{key}.sections.{name}", TUBE_FIELDS)
        try:
            sections[name] = Section.tube(
                v["outer_diameter"],
                v["inner_diameter"],
                v["youngs_modulus"],
                v["poisson_ratio"],
                v["density"],
            )
        except ConfigError as err:
            raise ConfigError(
                f"{key}.sections.{name}.{err.key}", err.value, err.expected
            ) from None
    nodes = []
    for i, xy in enumerate(_numbered(values["nodes"], f"{key}.nodes")):
        where = f"{key}.nodes.{i + 1}"
        if not isinstance(xy, list) or len(xy) != 2:
            raise ConfigError(where, xy, "[x, y] with units, such as ['3.5 m', '0.5 m']")
        nodes.append([parse_quantity(c, "length", where) for c in xy])
    elements = []
    for i, element in enumerate(_numbered(values["elements"], f"{key}.elements")):
        if not isinstance(element, list) or len(element) != 3:
            raise ConfigError(f"{key}.elements.{i + 1}", element, "[node a, node b, section name]")
        elements.append(tuple(element))
    n = len(nodes)
    masses = np.full(n, values["joint_mass"])
    for name, mass in values["point_masses"].items():
        where = f"{key}.point_masses.{name}"
        if not str(name).isdigit() or not 1 <= int(name) <= n:
            raise ConfigError(where, mass, f"a node number from 1 to {n} as the key")
        masses[int(name) - 1] += parse_quantity(mass, "mass", where)
    try:
        return GrillageModel(
            np.array(nodes),
            tuple(elements),
            sections,
            masses,
            tuple(values["clamped"]),
            values["mass_matrix"] == "lumped",
        )
    except ConfigError as err:
        raise ConfigError(f"{key}.{err.key}", err.value, err.expected) from None


def linear_structure(
    model: GrillageModel, reduce_to: str, damping_ratio: float, device_node: int = 0
) -> LinearStructure:
    """The model as a :class:`LinearStructure` with modal damping (002 §2.3 Eq. (1)).

    Parameters
    ----------
    model
        The grillage.
    reduce_to
        ``"translations"``: Guyan reduction onto the free translations (002 §2.3, the
        14-DOF model); ``"none"``: all free DOFs.
    damping_ratio
        ζ of every mode (fraction of critical).
    device_node
        Node whose translation carries the one device (0: no device).
    """
    k, m = model.matrices()
    names = model.dof_names
    if reduce_to == "translations":
        kept = model.translation_dofs
        reduced = guyan(k, m, kept)
        k, m = reduced.stiffness, reduced.mass
        names = tuple(names[i] for i in kept)
    devices = np.zeros((len(names), 0))  # no device: LinearStructure's own default
    if device_node:
        where = f"w{device_node}"
        if where not in names:
            raise ConfigError("device_node", device_node, "a free node of the model")
        devices = np.zeros((len(names), 1))
        devices[names.index(where), 0] = 1.0
    c = modal_damping(m, k, damping_ratio)
    # a support motion along z moves every translation rigidly and turns no node
    influence = np.array([1.0 if name.startswith("w") else 0.0 for name in names])
    return LinearStructure(m, c, k, influence, devices, names)
