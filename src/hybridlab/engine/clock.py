"""One clock: the run's time step ``dt`` and the parts that hold it.

The executor owns ``dt`` (:mod:`hybridlab.contracts`, "Time and the clock"). A test file
gives it once, as ``[run] dt``; :func:`hybridlab.config.prepare` puts it on the building
context (``Context.dt``) *before* any part is built, and every builder that discretises
anything — an integrator's one-step map, a shaker's or a plant's zero-order-hold model, a
compensator's Tustin or extrapolation coefficients, a current driver's lag, a sampled
excitation — builds its part from that value, so a part is built at the run's ``dt`` or not
at all. A part built in Python receives ``dt`` in its constructor the same way.

A part that discretises holds the step it was built at as its attribute ``dt`` (s). When
a run is assembled — :func:`hybridlab.config.prepare` against ``run.dt``, and again
:func:`hybridlab.engine.loop.prepare_run` against the method's ``dt`` for every run the
executor steps, whoever built it — :func:`check_clock` visits every part reachable from
the method (attributes, lists, tuples and dicts of the project's objects, and of parts
declared outside the package) and refuses one whose ``dt`` differs from the run's by more
than :data:`RELATIVE_TOLERANCE`, naming the part by its path from the method, its class,
its ``dt`` and the run's. Nothing else compares time steps: what a part packs for its
kernel (``p[DT]``, its discrete matrices) is made from its own ``dt`` when the run is
packed, after this check.
"""

from __future__ import annotations

import functools
import site
import sys
import sysconfig
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from numbers import Real
from pathlib import Path
from types import FunctionType, ModuleType
from typing import Any

import numpy as np

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.parts import PartError

RELATIVE_TOLERANCE = 1e-12
"""Largest ``|dt_part − dt_run| / dt_run`` taken as the same clock (float rounding of a
step written in other units)."""

_PACKAGE = "hybridlab"
_LEAVES = frozenset(
    (str, bytes, bool, int, float, complex, type(None), np.ndarray, Channel, Event, Limit)
)
"""Types that hold no part: plain values, arrays, and the contracts' channels, limits and
events (thousands of them in a large batch)."""
_NOT_PARTS = (ModuleType, type, FunctionType, np.generic)


@dataclass(frozen=True)
class ClockedPart:
    """A part that holds a time step: where it is, what it is, and its ``dt`` (s)."""

    path: str
    kind: str
    dt: float


@functools.cache
def _library_folders() -> tuple[Path, ...]:
    """Folders of the standard library and of installed third-party packages."""
    paths = sysconfig.get_paths()
    folders = {paths[key] for key in ("stdlib", "platstdlib", "purelib", "platlib")}
    folders.update(site.getsitepackages())
    return tuple(Path(f).resolve() for f in folders)


_PART_CLASSES: dict[type, bool] = {}
""":func:`_is_part_class` of every class met so far."""


def _is_part_class(cls: type) -> bool:
    """Whether instances of ``cls`` may be parts: the package's classes and classes of
    modules outside the standard library and installed packages (parts declared in
    ``HYBRIDLAB_PARTS``); never numpy, numba or a socket."""
    known = _PART_CLASSES.get(cls)
    if known is None:
        known = _PART_CLASSES[cls] = _is_project_class(cls)
    return known


def _is_project_class(cls: type) -> bool:
    module_name = cls.__module__ or ""
    root = module_name.partition(".")[0]
    if root == _PACKAGE:
        return True
    if root == "builtins" or root in sys.stdlib_module_names:
        return False
    module = sys.modules.get(module_name)
    file = getattr(module, "__file__", None)
    if not file:
        return False
    where = Path(file).resolve()
    return not any(where.is_relative_to(folder) for folder in _library_folders())


_SLOTS: dict[type, list[str]] = {}
"""The ``__slots__`` names of every class met so far, with its bases'."""


def _slots(cls: type) -> list[str]:
    """The names of the ``__slots__`` of ``cls`` and its bases."""
    names = _SLOTS.get(cls)
    if names is None:
        names = []
        for base in cls.__mro__:
            slots = base.__dict__.get("__slots__", ())
            names += [slots] if isinstance(slots, str) else list(slots)
        names = _SLOTS[cls] = [n for n in names if n not in ("__dict__", "__weakref__")]
    return names


def _attributes(obj: object) -> Iterator[tuple[str, Any]]:
    """An object's instance attributes, from its ``__dict__`` and its ``__slots__``."""
    yield from getattr(obj, "__dict__", {}).items()
    for name in _slots(type(obj)):
        if hasattr(obj, name):
            yield name, getattr(obj, name)


def clocked_parts(root: object, name: str = "method") -> list[ClockedPart]:
    """Every part reachable from ``root`` that holds a time step ``dt``, nearest first.

    Parameters
    ----------
    root
        A test method (or any part: a physical side, a compensator).
    name
        What ``root`` is called in the paths (``"method"``: ``method.side.plant``).

    Returns
    -------
    list of ClockedPart
        In breadth-first order from ``root`` (each part once, by its shortest path).
    """
    found: list[ClockedPart] = []
    seen: set[int] = set()
    queue: deque[tuple[str, object]] = deque([(name, root)])
    while queue:
        path, obj = queue.popleft()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, list | tuple):
            queue.extend((f"{path}[{i}]", v) for i, v in enumerate(obj) if _may_hold(v))
        elif isinstance(obj, dict):
            queue.extend((f"{path}[{k!r}]", v) for k, v in obj.items() if _may_hold(v))
        elif _is_part_class(type(obj)):
            for attribute, value in _attributes(obj):
                if attribute == "dt" and isinstance(value, Real) and not isinstance(value, bool):
                    found.append(ClockedPart(path, type(obj).__name__, float(value)))
                elif _may_hold(value):
                    queue.append((f"{path}.{attribute}", value))
    return found


def _may_hold(value: object) -> bool:
    """Whether ``value`` may hold parts: a container, or an object of a part class."""
    cls = type(value)
    return cls in (list, tuple, dict) or (
        cls not in _LEAVES and not isinstance(value, _NOT_PARTS) and _is_part_class(cls)
    )


def check_clock(root: object, dt: float, clock: str = "run.dt", name: str = "method") -> None:
    """Refuse a run where a part holds another time step than the run's.

    Parameters
    ----------
    root
        The assembled test method (or a physical side).
    dt
        The run's time step (s).
    clock
        What the run's time step is called in the message (``"run.dt"``).
    name
        What ``root`` is called in the paths.

    Raises
    ------
    PartError
        Naming every part whose ``dt`` differs, its class and both values, e.g.
        ``method.side.plant (ShakeTable) holds dt = 0.002 s, but run.dt = 0.001 s``.
    """
    wrong = [
        part
        for part in clocked_parts(root, name)
        if not abs(part.dt - dt) <= RELATIVE_TOLERANCE * abs(dt)
    ]
    if wrong:
        listed = "; ".join(f"{p.path} ({p.kind}) holds dt = {p.dt:.12g} s" for p in wrong)
        raise PartError(
            f"{listed}, but {clock} = {dt:.12g} s: every part that discretises is built at "
            "the run's time step (its builder's ctx.dt, or the dt given to its constructor)"
        )
