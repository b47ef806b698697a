"""The ``[sweep]`` table of a test file: a grid or a Monte Carlo over its parameters.

::

    [sweep]
    grid = { "specimen.f0_b" = ["1.0 kN", "1.1 kN"], "lab.delay" = ["0 ms", "10 ms"] }
    keep = ["damper_force"]      # full time histories of these signals (default: none)
    criteria = "table-5.4"       # the indices of each member (default: the method's set)

    [sweep.montecarlo]
    draws = 200
    seed = 1
    "structure.frequency" = { normal = ["1 Hz", "0.05 Hz"] }

A key is the dotted path of one value of the test (``table.key`` or
``table.sub_table.key``), written with its unit as everywhere. A grid is every combination
of its lists, the first key varying slowest; a Monte Carlo draws ``draws`` members from
named distributions with numpy's ``default_rng(seed)``, in the order the keys are written:

- ``normal = [mean, standard deviation]``
- ``uniform = [low, high]``
- ``lognormal = [median, σ]``: ``median · exp(σ z)``, ``z`` standard normal, σ a plain number

Given both, every grid point gets the same draws (member ``m = g · draws + d``). Values
of one key share one unit, the column unit of the sweep's table; a draw is given to the
test as ``"<value> <unit>"`` with the value's exact decimal representation, so a member
equals the run of a file that says the same.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
DISTRIBUTIONS = ("normal", "uniform", "lognormal")
"""Names of the Monte Carlo distributions."""
_TABLE_KEYS = ("grid", "montecarlo", "keep", "criteria")


def split_quantity(value: object) -> tuple[float, str] | None:
    """``(number, unit)`` of a value as written (``"1.1 kN"`` → ``(1.1, "kN")``, ``2`` →
    ``(2.0, "")``); ``None`` for anything else (a name, a boolean, a list)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value), ""
    if isinstance(value, str):
        match = _QUANTITY.match(value)
        if match:
            return float(match.group(1)), match.group(2)
    return None


def _toml_value(number: float, unit: str) -> float | str:
    """A number in ``unit`` as a test file would say it (exact: ``repr`` round-trips)."""
    return f"{number!r} {unit}" if unit else number


@dataclass(frozen=True)
class Parameter:
    """One swept key: its column values and the values the test is given.

    Attributes
    ----------
    key:
        Dotted key of the test (``"specimen.f0_b"``).
    unit:
        Unit of the numbers of :attr:`column` ('' for plain numbers and names).
    column:
        Per member of the axis (grid) or per draw (Monte Carlo): the number in ``unit``,
        or the name for a key that takes names.
    toml:
        The values given to the test, one per entry of :attr:`column`.
    """

    key: str
    unit: str
    column: np.ndarray
    toml: list[Any]


def _check_key(key: str, where: str) -> None:
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ConfigError(where, key, "a dotted key of the test such as 'specimen.f0_b'")
    if parts[0] in ("run", "sweep"):
        raise ConfigError(where, key, f"a key outside [{parts[0]}] (one value for the sweep)")
    if parts[-1] == "type":
        raise ConfigError(where, key, "a parameter of a part, not its type (one per test)")


def _grid_axis(key: str, values: object) -> Parameter:
    where = f"sweep.grid.{key!r}"
    if not isinstance(values, list) or not values:
        raise ConfigError(where, values, "a non-empty list of values")
    split = [split_quantity(v) for v in values]
    numbers = [n for n in split if n is not None]
    if len(numbers) == len(split):
        units = {unit for _, unit in numbers}
        if len(units) > 1:
            raise ConfigError(where, values, "values in one unit")
        column = np.array([n for n, _ in numbers], dtype=np.float64)
        return Parameter(key, units.pop(), column, list(values))
    if all(isinstance(v, str | bool) for v in values):
        return Parameter(key, "", np.array([str(v) for v in values], dtype=object), list(values))
    raise ConfigError(where, values, "a list of numbers with their unit, or of names")


def _draws(key: str, spec: object, rng: np.random.Generator, draws: int) -> Parameter:
    where = f"sweep.montecarlo.{key!r}"
    expected = "one of " + ", ".join(f"{{ {d} = [a, b] }}" for d in DISTRIBUTIONS)
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise ConfigError(where, spec, expected)
    name, args = next(iter(spec.items()))
    split = [split_quantity(a) for a in args] if isinstance(args, list) else []
    pair = [q for q in split if q is not None]
    if len(split) != 2 or len(pair) != 2:
        raise ConfigError(where, args, f"two numbers with their unit for {name}")
    (a, unit), (b, unit_b) = pair
    if name == "lognormal":
        if unit_b or not b >= 0 or not a > 0:
            raise ConfigError(where, args, "lognormal = [median > 0, σ ≥ 0 (a plain number)]")
        values = a * np.exp(b * rng.standard_normal(draws))
    elif unit_b != unit:
        raise ConfigError(where, args, f"both values of {name} in one unit")
    elif name == "normal":
        if not b >= 0:
            raise ConfigError(where, args, "normal = [mean, standard deviation ≥ 0]")
        values = rng.normal(a, b, draws)
    else:
        if not b > a:
            raise ConfigError(where, args, "uniform = [low, high] with high > low")
        values = rng.uniform(a, b, draws)
    if not np.all(np.isfinite(values)):
        raise ConfigError(where, args, "finite values")
    return Parameter(key, unit, values, [_toml_value(float(v), unit) for v in values])


@dataclass(frozen=True)
class SweepSpec:
    """A parsed ``[sweep]`` table: the grid axes, the Monte Carlo draws, what to keep."""

    grid: tuple[Parameter, ...] = ()
    draws: tuple[Parameter, ...] = ()
    n_draws: int = 0
    seed: int = 0
    keep: tuple[str, ...] = ()
    criteria: str | None = None
    table: dict[str, Any] = field(default_factory=dict)
    """The ``[sweep]`` table as written."""

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """Every swept key, grid axes first."""
        return self.grid + self.draws

    @property
    def kind(self) -> str:
        """``"grid"``, ``"montecarlo"`` or ``"grid+montecarlo"``."""
        return "+".join(k for k, on in (("grid", self.grid), ("montecarlo", self.draws)) if on)

    @property
    def shape(self) -> tuple[int, ...]:
        """Points per grid axis, then the number of draws (when there is a Monte Carlo)."""
        return tuple(p.column.size for p in self.grid) + ((self.n_draws,) if self.draws else ())

    @property
    def n_members(self) -> int:
        """Members of the sweep: grid points × draws."""
        return math.prod(self.shape)

    def _indices(self, members: np.ndarray) -> list[np.ndarray]:
        """Per parameter, the entry of its column for each member."""
        grid_index = np.unravel_index(members, self.shape)
        per_axis = list(grid_index[: len(self.grid)])
        return per_axis + [grid_index[-1]] * len(self.draws)

    def columns(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """The swept values of members ``start … stop − 1``, in the users' units."""
        index = self._indices(np.arange(start, stop))
        return {p.key: p.column[i] for p, i in zip(self.parameters, index, strict=True)}

    def values(self, start: int, stop: int) -> dict[str, list[Any]]:
        """The values the test is given for members ``start … stop − 1``, per key."""
        index = self._indices(np.arange(start, stop))
        return {p.key: [p.toml[j] for j in i] for p, i in zip(self.parameters, index, strict=True)}

    def centre(self) -> dict[str, Any]:
        """A value of every key to try the test with: the first grid value, the draws'
        mean (uniform, normal) or median (lognormal) in their unit."""
        out: dict[str, Any] = {p.key: p.toml[0] for p in self.grid}
        for p in self.draws:
            dist, args = next(iter(self.table["montecarlo"][p.key].items()))
            # both numbers with their unit (parse_sweep checked them)
            (number, unit), (second, _) = [q for a in args if (q := split_quantity(a))]
            if dist == "uniform":
                number = 0.5 * (number + second)
            out[p.key] = _toml_value(number, unit)
        return out


def parse_sweep(table: object) -> SweepSpec:
    """Read a ``[sweep]`` table (see the module docstring).

    Raises
    ------
    ConfigError
        Naming the ``sweep.…`` key that is wrong and what was expected.
    """
    if not isinstance(table, Mapping):
        raise ConfigError("sweep", table, "a [sweep] table")
    unknown = sorted(set(table) - set(_TABLE_KEYS))
    if unknown:
        raise ConfigError(
            f"sweep.{unknown[0]}", table[unknown[0]], "one of " + ", ".join(_TABLE_KEYS)
        )
    grid_table = table.get("grid", {})
    mc = table.get("montecarlo", {})
    if not isinstance(grid_table, Mapping):
        raise ConfigError("sweep.grid", grid_table, 'a table such as { "specimen.f0_b" = [...] }')
    if not isinstance(mc, Mapping):
        raise ConfigError("sweep.montecarlo", mc, "a table { draws = N, seed = S, key = {...} }")
    if not grid_table and not mc:
        raise ConfigError("sweep", dict(table), "a grid or a montecarlo table")
    grid = []
    for key, values in grid_table.items():
        _check_key(key, "sweep.grid")
        grid.append(_grid_axis(key, values))
    draws: list[Parameter] = []
    n_draws, seed = 0, 0
    if mc:
        draws_given, seed_given = mc.get("draws"), mc.get("seed", 0)
        if isinstance(draws_given, bool) or not isinstance(draws_given, int) or draws_given < 1:
            raise ConfigError("sweep.montecarlo.draws", draws_given, "a whole number of draws ≥ 1")
        if isinstance(seed_given, bool) or not isinstance(seed_given, int) or seed_given < 0:
            raise ConfigError("sweep.montecarlo.seed", seed_given, "a whole number ≥ 0")
        n_draws, seed = draws_given, seed_given
        rng = np.random.default_rng(seed)
        keys = [k for k in mc if k not in ("draws", "seed")]
        if not keys:
            raise ConfigError("sweep.montecarlo", dict(mc), "at least one key with a distribution")
        for key in keys:
            _check_key(key, "sweep.montecarlo")
            if key in grid_table:
                raise ConfigError("sweep.montecarlo", key, "a key that is not also in the grid")
            draws.append(_draws(key, mc[key], rng, n_draws))
    keep = table.get("keep", [])
    if not isinstance(keep, list) or not all(isinstance(k, str) for k in keep):
        raise ConfigError("sweep.keep", keep, 'a list of signal names such as ["damper_force"]')
    criteria = table.get("criteria")
    if criteria is not None and not isinstance(criteria, str):
        raise ConfigError("sweep.criteria", criteria, "the name of a criteria set")
    return SweepSpec(tuple(grid), tuple(draws), n_draws, seed, tuple(keep), criteria, dict(table))


def with_values(config: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a parsed test with ``values[key]`` put at each dotted ``key`` (a list
    there makes a batch). Tables on the way are copied, never changed in place."""
    out = dict(config)
    for key, value in values.items():
        *path, leaf = key.split(".")
        node = out
        walked = []
        for name in path:
            walked.append(name)
            child = node.get(name, {})
            if not isinstance(child, dict):
                raise ConfigError(".".join(walked), child, f"a table holding {key!r}")
            node[name] = dict(child)
            node = node[name]
        node[leaf] = value
    return out
