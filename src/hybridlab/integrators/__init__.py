"""Fixed-step integrators of linear structures as one-step maps, and the records of them."""

from __future__ import annotations

from typing import Any

from hybridlab.errors import ConfigError
from hybridlab.integrators.base import DiscreteMaps, StructureIntegrator
from hybridlab.integrators.chen_ricles import CentralDifference, ChenRicles
from hybridlab.integrators.exact import GROUND_HOLDS, ExactDiscretization
from hybridlab.integrators.newmark import Newmark
from hybridlab.integrators.rk4 import RK4
from hybridlab.integrators.substructure import simulate
from hybridlab.structures.linear import LinearStructure

INTEGRATORS: dict[str, type[StructureIntegrator]] = {
    "rk4": RK4,
    "newmark": Newmark,
    "exact": ExactDiscretization,
    "cr": ChenRicles,
    "central-difference": CentralDifference,
}
"""Integrator classes by configuration name."""


def make_integrator(
    kind: str, structure: LinearStructure, dt: float, **options: Any
) -> StructureIntegrator:
    """Build an integrator by name.

    Parameters
    ----------
    kind
        ``"rk4"``, ``"newmark"`` (options ``beta``, ``gamma``), ``"exact"`` (option
        ``ground_hold``), ``"cr"`` (Chen & Ricles 2008), ``"central-difference"``, or the
        shorthands ``"exact-zoh"`` / ``"exact-foh"``.
    structure
        The linear structure (SI).
    dt
        Time step (s).
    **options
        Keyword options of the chosen class.

    Returns
    -------
    StructureIntegrator
    """
    key = str(kind).lower().replace("_", "-")
    if key in ("exact-zoh", "exact-foh"):
        return ExactDiscretization(structure, dt, ground_hold=key[-3:], **options)
    if key not in INTEGRATORS:
        raise ConfigError(
            "integrator", kind, f"one of {', '.join([*INTEGRATORS, 'exact-zoh', 'exact-foh'])}"
        )
    try:
        return INTEGRATORS[key](structure, dt, **options)
    except TypeError as err:
        raise ConfigError("integrator options", options, f"options of {key}: {err}") from None


__all__ = [
    "GROUND_HOLDS",
    "INTEGRATORS",
    "RK4",
    "CentralDifference",
    "ChenRicles",
    "DiscreteMaps",
    "ExactDiscretization",
    "Newmark",
    "StructureIntegrator",
    "make_integrator",
    "simulate",
]
