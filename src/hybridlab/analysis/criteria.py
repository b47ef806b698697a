"""Named sets of evaluation criteria, chosen with ``hybridlab indices --criteria NAME``.

Each set maps a result to ``{key: (B,) array}`` in the units it declares. The modules that
define sets are listed in :data:`PROVIDERS` and imported on first use, so that the command
line stays light.

Every result belongs to one test-method family (:func:`family`): its ``[run] method``,
except a component test driven by the pseudo-negative-stiffness law, which is ``"pns"``
(000 Ch. 6), and an RTHS with a nonlinear numerical substructure, which is
``"nonlinear_rths"``. A set names the families it is the default of; the default of a result is
the union of those sets (:func:`get`). ``hybridlab indices --criteria list`` prints every
set with its families (:func:`listing`).
"""

from __future__ import annotations

import importlib
import tomllib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError

PROVIDERS: tuple[str, ...] = (
    "hybridlab.analysis.indices",
    "hybridlab.analysis.rths",
    "hybridlab.analysis.marths",
    "hybridlab.analysis.tracking",
    "hybridlab.analysis.base_isolation",
    "hybridlab.analysis.pns",
    "hybridlab.analysis.component",
    "hybridlab.analysis.eft",
    "hybridlab.analysis.truss",
    "hybridlab.analysis.viv",
    "hybridlab.analysis.energy",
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
        Test-method families (:func:`family`) for which this set is the default.
    note:
        One sentence for reports: how the values are defined (peaks, norms, units).
    twin:
        ``twin(result, reference) -> {key: (B,) array}``: criteria of the result against
        a twin run given with ``--reference`` (correlations, ratios), or ``None``; their
        units and descriptions are in :attr:`units` and :attr:`descriptions` too.
    needs:
        Signals a result must record for the set to be one of its defaults (a result
        written before a method recorded them keeps the defaults it had).
    """

    name: str
    title: str
    compute: Callable[[Result], dict[str, np.ndarray]]
    units: dict[str, str]
    descriptions: dict[str, str]
    methods: tuple[str, ...] = ()
    note: str = ""
    twin: Callable[[Result, Result], dict[str, np.ndarray]] | None = None
    needs: tuple[str, ...] = ()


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


def family(result: Result) -> str:
    """The test-method family of a result (module docstring)."""
    method = result.method
    if method == "rths" and "energy_hysteretic" in result.signals:
        return "nonlinear_rths"  # only a nonlinear numerical substructure has hysteresis
    if method == "component_test":
        try:
            law = tomllib.loads(result.config).get("control_law", {}).get("type")
        except tomllib.TOMLDecodeError:
            law = None
        if law == "pns":
            return "pns"
    return method


def names() -> list[str]:
    """The registered set names."""
    return sorted(_load())


def listing() -> list[tuple[str, str, tuple[str, ...]]]:
    """``(name, title, families)`` of every set, by name."""
    sets = _load()
    return [(n, sets[n].title, sets[n].methods) for n in sorted(sets)]


def applicable(result: Result) -> list[str]:
    """The names of the sets that are the default of the result's family and whose
    :attr:`~CriteriaSet.needs` the result records: first those that name the family first
    (made for it), then those it shares with other families, each by name."""
    fam = family(result)
    sets = _load()
    names = [
        n
        for n, _, families in listing()
        if fam in families and all(s in result.signals for s in sets[n].needs)
    ]
    return sorted(names, key=lambda n: (sets[n].methods.index(fam) > 0, n))


def _union(parts: list[CriteriaSet]) -> CriteriaSet:
    """One set computing all of ``parts`` (the default of a family with several sets)."""
    if len(parts) == 1:
        return parts[0]

    def compute(result: Result) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for part in parts:
            out.update(part.compute(result))
        return out

    def twin(result: Result, reference: Result) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for part in parts:
            if part.twin is not None:
                out.update(part.twin(result, reference))
        return out

    return CriteriaSet(
        name="+".join(p.name for p in parts),
        title="; ".join(p.title for p in parts),
        compute=compute,
        units={k: v for p in parts for k, v in p.units.items()},
        descriptions={k: v for p in parts for k, v in p.descriptions.items()},
        methods=parts[0].methods,
        note=" ".join(p.note for p in parts),
        twin=twin if any(p.twin is not None for p in parts) else None,
    )


def evaluate(criteria: CriteriaSet, result: Result) -> dict[str, np.ndarray]:
    """``criteria.compute(result)``; a missing signal is reported with the result's
    family and the sets that apply to it, a normalising signal that is zero throughout
    in one line too.

    Raises
    ------
    DataFileError
        When the result lacks what the set needs.
    """
    try:
        return criteria.compute(result)
    except ZeroDivisionError:
        raise DataFileError(
            f"--criteria {criteria.name}: a signal it normalises by is zero throughout "
            "(a run shorter than the start of its excitation?)"
        ) from None
    except DataFileError as err:
        sets = applicable(result)
        hint = ", ".join(sets) if sets else "none (see --criteria list)"
        raise DataFileError(
            f"--criteria {criteria.name} on a {family(result)} result: {err}; "
            f"the sets for {family(result)} results: {hint}"
        ) from None


def evaluate_twin(
    criteria: CriteriaSet, result: Result, reference: Result
) -> dict[str, np.ndarray]:
    """The criteria of ``result`` against its twin ``reference`` (empty if the set has
    none), with the errors of :func:`evaluate`."""
    if criteria.twin is None:
        return {}
    try:
        return criteria.twin(result, reference)
    except DataFileError as err:
        raise DataFileError(f"--criteria {criteria.name} against --reference: {err}") from None


def get(name: str | None, result: Result) -> CriteriaSet:
    """The set ``name``; with ``None`` the default of the result's family (the union of
    its sets).

    Raises
    ------
    HybridlabError
        For an unknown name, or no name and a family without a set.
    """
    sets = _load()
    if name is None:
        parts = [sets[n] for n in applicable(result)]
        if not parts:
            raise HybridlabError(
                f"no criteria set is the default of a {family(result)} result; choose one "
                f"with --criteria ({', '.join(sorted(sets))}; --criteria list says which "
                "method each is for)"
            )
        return _union(parts)
    if name not in sets:
        raise HybridlabError(
            f"--criteria {name}: unknown criteria set; expected list or one of "
            f"{', '.join(sorted(sets))}"
        )
    return sets[name]


def member_quantities(
    result: Result, table: str, key: str, kind: str, default: float | None = None
) -> list[float]:
    """``[table] key`` of the result's resolved configuration for every batch member, in
    SI (a batch list gives one value per member, a scalar the same to all).

    Raises
    ------
    DataFileError
        When the configuration has no such value and there is no ``default``.
    """
    from hybridlab.units import parse_quantity

    try:
        value = tomllib.loads(result.config).get(table, {}).get(key)
    except tomllib.TOMLDecodeError as err:
        raise DataFileError(f"the result's configuration is not valid TOML ({err})") from None
    if value is None:
        if default is None:
            raise DataFileError(f"the result's configuration has no [{table}] {key}")
        return [default] * result.batch
    values = value if isinstance(value, list) else [value] * result.batch
    return [parse_quantity(v, kind, f"{table}.{key}") for v in values]


def finite_length(*signals: np.ndarray) -> int:
    """Number of leading samples where every signal is finite (a stopped run's record
    ends in NaN)."""
    ok = np.logical_and.reduce([np.isfinite(s) for s in signals])
    return int(ok.size if ok.all() else np.argmin(ok))
