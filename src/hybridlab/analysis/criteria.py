"""Named sets of evaluation criteria, chosen with ``hybridlab indices --criteria NAME``.

Each set maps a result to ``{key: (B,) array}`` in the units it declares. The modules that
define sets are listed in :data:`PROVIDERS` and imported on first use, so that the command
line stays light.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hybridlab.engine.result import Result
from hybridlab.errors import HybridlabError

PROVIDERS: tuple[str, ...] = (
    "hybridlab.analysis.indices",
    "hybridlab.analysis.rths",
    "hybridlab.analysis.viv",
)
"""Modules that register criteria sets when imported."""


@dataclass(frozen=True)
class CriteriaSet:
    """One named set of criteria.

    Attributes
    ----------
    name:
        The name given to ``--criteria`` (``"table-5.4"``).
    title:
        Heading of the printed table, naming the source (``"000 Table 5.4"``).
    compute:
        ``compute(result) -> {key: (B,) array}``.
    units, descriptions:
        Per key: the unit string and a one-line description.
    methods:
        Result methods (:attr:`Result.method`) for which this set is the default.
    note:
        One sentence for reports: how the values are defined (peaks, norms, units).
    """

    name: str
    title: str
    compute: Callable[[Result], dict[str, np.ndarray]]
    units: dict[str, str]
    descriptions: dict[str, str]
    methods: tuple[str, ...] = ()
    note: str = ""


_SETS: dict[str, CriteriaSet] = {}


def register(criteria: CriteriaSet) -> CriteriaSet:
    """Add a criteria set; its name must be new."""
    if criteria.name in _SETS:
        raise ValueError(f"criteria set {criteria.name!r} is registered twice")
    _SETS[criteria.name] = criteria
    return criteria


def _load() -> dict[str, CriteriaSet]:
    for module in PROVIDERS:
        importlib.import_module(module)
    return _SETS


def names() -> list[str]:
    """The registered set names."""
    return sorted(_load())


def get(name: str | None, result: Result) -> CriteriaSet:
    """The set ``name``; with ``None`` the default for the result's method (else
    ``table-5.4``).

    Raises
    ------
    HybridlabError
        For an unknown name.
    """
    sets = _load()
    if name is None:
        method = result.method
        for criteria in sets.values():
            if method in criteria.methods:
                return criteria
        return sets["table-5.4"]
    if name not in sets:
        raise HybridlabError(
            f"--criteria {name}: unknown criteria set; expected one of {', '.join(sorted(sets))}"
        )
    return sets[name]
