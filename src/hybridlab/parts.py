"""Parts that declare themselves, and the dispatch generated from their declarations.

A part family (the specimens, :mod:`hybridlab.devices.specimen_kind`) is a set of
*kernel slots* — compiled functions of one signature each, such as a specimen's
``force(p, s, x, v, current) -> f`` and ``commit(p, s, x, v, current, dt)`` — and the
kinds declared in it. A kind is one Python class that declares, in one place:

- its TOML ``type`` name (its builder registers in the family's ``config_types.py``);
- its parameter fields, named and with their units, in the order of the kernel's ``p``
  (the per-member row is read from the model's attributes of those names, from its
  ``values`` function, or as whole ``(B, P)`` rows from its ``rows`` function); a kernel
  reads them by name through :func:`offsets`. A field may hold several values (its
  ``size``); the last field's length may be set by the model (a script, a set of
  matrices: its ``size`` is a string saying what it depends on);
- the size of its internal state ``s`` (a number, or a function of the model where the
  model sets it: a transfer system's delay line, a compensator's history length);
- its kernels, one per slot (a slot it leaves out has the slot's default: a force of 0,
  no state to commit).

The family then *generates* its dispatch functions — one ``if kind == code`` branch per
declared kind, calling that kind's own kernel — as a small module kept with the compiled
kernels (:func:`hybridlab._kernel_cache.loops_dir`) and compiled and cached by numba like
every other kernel, the way the executor generates its run loop. The kind codes are the
declared names in sorted order (0, 1, …; ``NONE = -1`` is "no part": the slot's default),
so the same declarations give the same module in every process. There is no table of
codes or sizes to keep: a kind is in the dispatch because it is declared, its code and
sizes come from its declaration, and packing a model whose class is not declared fails
when the run is assembled, naming the class.

Named fields
------------
A kernel reads its row through the index of each field, generated from the declaration
(:func:`offsets`): ``P = offsets(FIELDS)`` at module level gives ``p[P.dt]``, a
compile-time constant in the compiled kernel, where the row has a field ``("dt", "s")``.
The fields are written once, in the declaration, and the kernel follows their order; a
block whose length the model sets (a script, a set of matrices) is the last field, and
``P.script`` is where it starts. A state is declared and read the same way
(``S = offsets(STATE)``, ``s[S.x]``, ``s[S.v : S.v + n]``).

A vector whose blocks are as long as counts the kernel reads (the floors, the devices)
is a :func:`layout`: each field's start is a linear form in the counts, which the
compiled :func:`slot` turns into an index (``out[slot(OUT.target, (n, n_dev)) + j]``), and
:func:`starts` and :func:`channels` give, in Python, the same indices and the vector's
channels — a method's outputs are declared once, for its channels and its kernel.

Parts outside the package
-------------------------
``HYBRIDLAB_PARTS`` lists modules (dotted names, or paths of ``.py`` files), separated by
``os.pathsep``, that declare parts of their own; a family imports those that import its
family module (the module of its decorator, as ``hybridlab.plants.transfer_kind``) just
before it generates its dispatch (:func:`load_plugins`). So a transfer system outside the
package may import the specimen dispatch (generated before the transfer family's), and a
compensator's module, which imports ``hybridlab.control``, is imported only once the
control package can be. A declaration after the dispatch exists is refused, naming the
kind: the compiled code that calls the dispatch could not reach it.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.util
import os
import sys
from collections import namedtuple
from collections.abc import Callable, Collection, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from itertools import takewhile
from pathlib import Path
from types import FunctionType, ModuleType
from typing import Any

import numba
import numpy as np
from numba.core.caching import NullCache
from numba.core.dispatcher import Dispatcher

from hybridlab._kernel_cache import (
    PACKAGE,
    VARIANT,
    global_names,
    loops_dir,
    register_generated,
)
from hybridlab.contracts import Channel
from hybridlab.errors import HybridlabError

NONE = -1
"""The kind code of "no part" (a transfer system with nothing mounted): the slot's default."""

PLUGINS_VARIABLE = "HYBRIDLAB_PARTS"
"""Environment variable listing the modules outside the package that declare parts."""


class PartError(HybridlabError):
    """A part is declared wrongly, too late, or a model is not a declared part."""


@dataclass(frozen=True)
class Parameter:
    """One named field of a kind's parameter row ``p``, with its unit (``"1"``: none) and
    its length (an ``int``, or a ``str`` saying what a length set by the model depends on,
    as ``"n_f + 1"``)."""

    name: str
    unit: str
    size: int | str = 1


FieldSpec = tuple[str, str] | tuple[str, str, int | str]
"""A field as declared: ``(name, unit)`` or ``(name, unit, size)``."""


def offsets(fields: Sequence[FieldSpec], start: int = 0) -> Any:
    """The index of every field of ``fields`` in a row that holds them from ``start`` on,
    as a named tuple a compiled kernel reads as constants (``p[F.stiffness]``).

    A field after one whose length the model sets has no fixed index and is left out;
    the kernel finds it from the lengths it reads.
    """
    names: list[str] = []
    where: list[int] = []
    at = start
    for spec in fields:
        field = Parameter(*spec)
        names.append(field.name)
        where.append(at)
        if isinstance(field.size, str):
            break
        at += field.size
    # a named tuple (not a dict) because numba reads its fields as compile-time constants;
    # its fields are known only at run time, and mypy types such a tuple as having none
    return namedtuple("Offsets", names)(*where)  # type: ignore[arg-type]


def width(fields: Sequence[FieldSpec]) -> int:
    """The number of values of ``fields``, each of a fixed length."""
    sizes = [Parameter(*spec).size for spec in fields]
    if not all(isinstance(size, int) for size in sizes):
        raise PartError("a field's length is set by its model: no fixed width")
    return sum(int(size) for size in sizes)


def _linear(size: int | str, counts: tuple[str, ...], where: str) -> tuple[int, ...]:
    """``size`` — a number, or a sum of numbers, counts and ``number * count`` as
    ``"5 * floors + 2"`` — as ``(constant, coefficient of each count)``."""
    form = [0] * (len(counts) + 1)
    if isinstance(size, int):
        form[0] = size
        return tuple(form)

    def whole(node: ast.expr) -> bool:
        return isinstance(node, ast.Constant) and type(node.value) is int

    def count(node: ast.expr) -> bool:
        return isinstance(node, ast.Name) and node.id in counts

    try:
        tree: ast.expr = ast.parse(size, mode="eval").body
    except SyntaxError:
        tree = ast.Constant(None)
    terms: list[ast.expr] = []
    while isinstance(tree, ast.BinOp) and isinstance(tree.op, ast.Add):
        terms.append(tree.right)
        tree = tree.left
    for term in [tree, *terms]:
        if whole(term):
            form[0] += term.value  # type: ignore[attr-defined]
        elif count(term):
            form[1 + counts.index(term.id)] += 1  # type: ignore[attr-defined]
        elif isinstance(term, ast.BinOp) and isinstance(term.op, ast.Mult):
            number, name = (term.left, term.right) if whole(term.left) else (term.right, term.left)
            if not (whole(number) and count(name)):
                break
            form[1 + counts.index(name.id)] += number.value  # type: ignore[attr-defined]
        else:
            break
    else:
        return tuple(form)
    raise PartError(
        f"{where}: length {size!r} is not a sum of whole numbers and of the counts "
        f"{', '.join(counts)} (each times a whole number)"
    )


def layout(fields: Sequence[FieldSpec], counts: Sequence[str]) -> Any:
    """Where every field of ``fields`` starts in a vector whose blocks have lengths set
    by ``counts`` (the floors, the devices), as a named tuple of linear forms a compiled
    kernel turns into an index with :func:`slot` once the counts are known.

    A field's length is a number or a sum of counts, each times a whole number, and of
    numbers (``"floors"``, ``"5 * floors + 2"``); the start of field ``f`` is the sum of
    the lengths before it, the form ``(c₀, c₁, …)`` of ``c₀ + c₁ n₁ + …`` for the counts
    ``n₁, …`` in the order of ``counts``. The vector's whole length is the form of the
    pseudo-field ``end``, appended. With the counts, :func:`starts` gives the same indices
    in Python, and :func:`channels` the vector's named channels.
    """
    counts = tuple(counts)
    names: list[str] = []
    where: list[tuple[int, ...]] = []
    at = (0,) * (len(counts) + 1)
    for spec in fields:
        field = Parameter(*spec)
        names.append(field.name)
        where.append(at)
        size = _linear(field.size, counts, f"field {field.name!r}")
        at = tuple(a + b for a, b in zip(at, size, strict=True))
    return namedtuple("Layout", [*names, "end"])(*where, at)  # type: ignore[call-arg]


def _slot(form: tuple[int, ...], counts: tuple[int, ...]) -> int:
    """The index ``c₀ + c₁ n₁ + …`` of the linear form ``form`` of a :func:`layout` for
    the counts ``counts = (n₁, …)``, whole numbers of one type."""
    at = form[0]
    for i in range(len(counts)):
        at += form[i + 1] * counts[i]
    return at


slot: Callable[[tuple[int, ...], tuple[int, ...]], int] = numba.njit(cache=True, inline="always")(
    _slot
)
""":func:`_slot` compiled and inlined into the kernel that calls it
(``out[slot(OUT.target, (n, n_dev)) + j]``): ``form`` is a constant there, and the index
costs the products and sums of the form."""


def starts(fields: Sequence[FieldSpec], **counts: int) -> Any:
    """The start of every field of ``fields`` (:func:`layout`, and ``end``) for the
    counts ``counts`` (``floors=3``), as a named tuple of indices."""
    forms = layout(fields, tuple(counts))
    n = tuple(counts.values())
    return type(forms)(*(c[0] + sum(a * b for a, b in zip(c[1:], n, strict=True)) for c in forms))


def channels(fields: Sequence[FieldSpec], **counts: int) -> tuple[Channel, ...]:
    """The channels of a vector laid out by ``fields`` (:func:`layout`) for ``counts``: a
    field of length 1 is one channel of its name and unit, a longer one is numbered
    ``name_1, name_2, …``."""
    from hybridlab.contracts import Channel

    at = starts(fields, **counts)
    out: list[Channel] = []
    for spec, begin, end in zip(fields, at, at[1:], strict=False):
        field = Parameter(*spec)
        if field.size == 1:
            out.append(Channel(field.name, field.unit))
        else:
            out += [Channel(f"{field.name}_{i + 1}", field.unit) for i in range(end - begin)]
    return tuple(out)


@dataclass(frozen=True)
class Slot:
    """A kernel slot of a family: the compiled signature every kind's kernel has.

    ``arguments`` are the kernel's arguments after the kind (``"p, s, x, v, current"``);
    ``default`` is the value returned for :data:`NONE` and for a kind without a kernel in
    this slot (``None``: the slot returns nothing).
    """

    name: str
    arguments: str
    default: str | None


@dataclass(frozen=True)
class Kind:
    """A declared kind of a family (see the module docstring)."""

    family: str
    name: str
    model: type
    parameters: tuple[Parameter, ...]
    state_size: int | Callable[[Any], int]
    kernels: dict[str, Any]
    values: Callable[[Any], Sequence[Any]]
    rows: Callable[[Any, int], np.ndarray] | None = None

    @property
    def parameter_size(self) -> int:
        """The number of fields of the parameter row ``p``."""
        return len(self.parameters)

    def state_of(self, model: object) -> int:
        """The internal state length of ``model``, a model of this kind."""
        return self.state_size(model) if callable(self.state_size) else self.state_size


def _kernel_path(kernel: Any, where: str) -> tuple[str, str]:
    """``(module, name)`` of a module-level compiled function, or a :class:`PartError`."""
    py_func = getattr(kernel, "py_func", None)
    if py_func is None and numba.config.DISABLE_JIT and callable(kernel):
        py_func = kernel  # NUMBA_DISABLE_JIT=1: the same function, run as Python
    if py_func is None:
        raise PartError(f"{where}: {kernel!r} is not a compiled (@njit) function")
    module, name = py_func.__module__, py_func.__name__
    if getattr(sys.modules.get(module), name, None) is not kernel:
        raise PartError(f"{where}: {module}.{name} is not a module-level function")
    return module, name


def _attributes(names: tuple[str, ...]) -> Callable[[Any], list[Any]]:
    """The parameter row read from a model's attributes ``names``."""

    def values(model: Any) -> list[Any]:
        return [getattr(model, name) for name in names]

    return values


class Family:
    """The declared kinds of one family of parts and their generated dispatch.

    Parameters
    ----------
    name
        The family (``"specimen"``), as the TOML table and the messages name it.
    slots
        Its kernel slots; the first is the one every kind must declare.
    module
        The module that defines the family and its decorator (``__name__`` there): the
        parts outside the package that import it are imported by this family
        (:func:`load_plugins`).
    """

    def __init__(self, name: str, slots: tuple[Slot, ...], module: str) -> None:
        self.name = name
        self.slots = slots
        self.module = module
        self.kinds: dict[str, Kind] = {}
        self._by_model: dict[type, Kind] = {}
        self._module: ModuleType | None = None

    def declare(
        self,
        name: str,
        parameters: Sequence[FieldSpec],
        *,
        state_size: int | Callable[[Any], int] = 0,
        values: Callable[[Any], Sequence[Any]] | None = None,
        rows: Callable[[Any, int], np.ndarray] | None = None,
        **kernels: Any,
    ) -> Callable[[type], type]:
        """Declare the decorated class as kind ``name`` of this family.

        Parameters
        ----------
        name
            The kind's TOML ``type``.
        parameters
            ``(field, unit)`` or ``(field, unit, size)`` of every field of the parameter
            row, in the kernel's order.
        state_size
            Length of the kind's internal state ``s``, or the function of a model that
            gives it.
        values
            The parameter row of a model (floats or ``(B,)`` arrays); by default its
            attributes named as the fields.
        rows
            Instead of ``values``: the ``(B, P)`` rows of a model for a batch of ``B``.
        **kernels
            One compiled function per slot, by slot name.
        """
        where = f"{self.name} {name!r}"
        unknown = sorted(set(kernels) - {s.name for s in self.slots})
        if unknown:
            slots = ", ".join(s.name for s in self.slots)
            raise PartError(f"{where}: no kernel slot {unknown[0]!r}; the slots are {slots}")
        if self.slots[0].name not in kernels:
            raise PartError(f"{where}: declares no {self.slots[0].name!r} kernel")
        for kernel_name, kernel in kernels.items():
            _kernel_path(kernel, f"{where} {kernel_name}")
        fields = tuple(Parameter(*spec) for spec in parameters)
        read = values or _attributes(tuple(p.name for p in fields))

        def register(model: type) -> type:
            if self._module is not None:
                raise PartError(
                    f"{where} ({model.__name__}) is declared after the {self.name} dispatch "
                    f"was generated; declare it in a module the family imports, or list its "
                    f"module in {PLUGINS_VARIABLE}"
                )
            if name in self.kinds:
                raise PartError(f"{where} is declared twice ({self.kinds[name].model.__name__})")
            if model in self._by_model:
                raise PartError(f"{model.__name__} is already {self._by_model[model].name!r}")
            kind = Kind(self.name, name, model, fields, state_size, dict(kernels), read, rows)
            self.kinds[name] = kind
            self._by_model[model] = kind
            return model

        return register

    @property
    def codes(self) -> dict[str, int]:
        """Kind name → kind code: the names in sorted order."""
        return {name: code for code, name in enumerate(sorted(self.kinds))}

    def code(self, name: str) -> int:
        """The kind code of the declared kind ``name``."""
        if name not in self.kinds:
            raise PartError(f"no {self.name} kind {name!r}; the kinds are {self._names()}")
        return self.codes[name]

    def _names(self) -> str:
        return ", ".join(sorted(self.kinds))

    def of(self, model: object) -> Kind:
        """The declared kind of ``model`` (by its exact class), or a :class:`PartError`."""
        kind = self._by_model.get(type(model))
        if kind is None:
            raise PartError(
                f"{type(model).__name__} is not a declared {self.name} part (declare it with "
                f"its family's declare(); the declared kinds are {self._names()})"
            )
        for used in _PACKING:
            used.setdefault(self, set()).add(kind.name)
        return kind

    def pack(self, model: object, batch: int) -> tuple[int, np.ndarray]:
        """Kind code and per-member parameter rows ``(B, P)`` of ``model``."""
        kind = self.of(model)
        if kind.rows is not None:
            rows = np.ascontiguousarray(kind.rows(model, batch), dtype=float)
            width = rows.shape[1]
        else:
            row = list(kind.values(model))
            width = len(row)
            columns = [np.broadcast_to(np.asarray(v, dtype=float), (batch,)) for v in row]
            rows = np.ascontiguousarray(np.stack(columns, axis=1))
        sizes = [field.size for field in kind.parameters]
        fixed = sum(int(s) for s in takewhile(lambda s: isinstance(s, int), sizes))
        closed = all(isinstance(s, int) for s in sizes)  # no field of the model's length
        if width < fixed or (closed and width > fixed):
            raise PartError(
                f"{self.name} {kind.name!r}: {width} parameter values for the "
                f"{'' if closed else 'at least '}{fixed} values of the fields "
                f"{', '.join(p.name for p in kind.parameters)}"
            )
        return self.codes[kind.name], rows

    def state_size(self, code: int) -> int:
        """The internal state length of kind ``code`` (0 for :data:`NONE`) of a kind whose
        size is a number (else :meth:`Kind.state_of` of the model)."""
        if code == NONE:
            return 0
        kind = self.kinds[sorted(self.kinds)[code]]
        if callable(kind.state_size):
            raise PartError(f"{self.name} {kind.name!r}: its state size is set by its model")
        return kind.state_size

    def source(self, kinds: Collection[str] | None = None) -> str:
        """The Python source of the dispatch module over the declared kinds, or over only
        ``kinds`` (a run's own dispatch, :func:`specialise`: the codes stay those of every
        declared kind, any other kind but :data:`NONE` raises, and its functions are
        inlined into their callers)."""
        names = sorted(self.kinds)
        only = set(names) if kinds is None else set(kinds)
        lines = [
            f'"""Dispatch over the {self.name} kinds; generated by hybridlab.parts."""',
            "",
        ]
        outside: set[str] = set()
        imports: list[str] = []
        for code, name in enumerate(names):
            if name not in only:
                continue
            kind = self.kinds[name]
            for slot, kernel in sorted(kind.kernels.items()):
                module, function = _kernel_path(kernel, f"{self.name} {name!r} {slot}")
                imports.append(f"from {module} import {function} as {slot}_{code}")
                file = getattr(sys.modules[module], "__file__", None)
                if file and not Path(file).resolve().is_relative_to(PACKAGE):
                    outside.add(file)
        for file in sorted(outside):  # their code is part of this module's stamp
            digest = hashlib.sha256(Path(file).read_bytes()).hexdigest()
            lines.append(f"# {file} sha256 {digest}")
        lines += ["from numba import njit", "", *imports]
        decorator = "@njit(cache=True)" if kinds is None else '@njit(cache=True, inline="always")'
        for declared in self.slots:
            lines += ["", "", decorator]
            lines.append(f"def {self.name}_{declared.name}(kind, {declared.arguments}):")
            without = []  # this run's kinds that leave the slot to its default
            for code, name in enumerate(names):
                if name not in only:
                    continue
                if declared.name not in self.kinds[name].kernels:
                    without.append(f"kind != {code}")
                    continue
                call = f"{declared.name}_{code}({declared.arguments})"
                lines.append(f"    if kind == {code}:  # {name}")
                lines.append(f"        return {call}" if declared.default else f"        {call}")
                if declared.default is None:
                    lines.append("        return")
            if kinds is not None:
                lines.append(f"    if {' and '.join([f'kind != {NONE}', *without])}:")
                lines.append(
                    f'        raise ValueError("a {self.name} kind this run did not pack")'
                )
            lines.append(f"    return {declared.default}" if declared.default else "    return")
        return "\n".join(lines) + "\n"

    def generate(self, family_module: str) -> ModuleType:
        """Import the parts of :data:`PLUGINS_VARIABLE`, then write, import and return the
        dispatch module; ``family_module`` (the file that exposes the dispatch) carries its
        digest in the kernel cache's stamps (:func:`register_generated`)."""
        if self._module is not None:
            return self._module
        load_plugins(self.module)
        source = self.source()
        self._module = _generated_module(f"hybridlab_{self.name}_dispatch", source)
        register_generated(family_module, hashlib.sha256(source.encode()).hexdigest())
        return self._module

    def dispatch(self, kinds: Collection[str]) -> tuple[str, dict[Any, Any]]:
        """The module name of the dispatch over only ``kinds`` (generated and imported on
        first use), and each of the family's dispatch functions → its counterpart there
        (empty when ``kinds`` are all the declared kinds)."""
        if self._module is None:
            raise PartError(f"the {self.name} dispatch is not generated yet")
        if set(kinds) >= set(self.kinds):
            return "", {}
        module = _generated_module(f"hybridlab_{self.name}_dispatch", self.source(kinds))
        functions = [f"{self.name}_{slot.name}" for slot in self.slots]
        return module.__name__, {getattr(self._module, f): getattr(module, f) for f in functions}


def _generated_module(prefix: str, source: str) -> ModuleType:
    """The module of generated ``source``, written beside the compiled kernels as
    ``<prefix>_<digest>.py`` (:func:`~hybridlab._kernel_cache.loops_dir`) and imported."""
    name = f"{prefix}_{hashlib.sha256(source.encode()).hexdigest()[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    folder = loops_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        tmp.replace(path)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


_PACKING: list[dict[Family, set[str]]] = []
"""The open :func:`packing` records."""


@contextmanager
def packing() -> Iterator[dict[Family, set[str]]]:
    """Record, while open, every kind a family finds a model to be (:meth:`Family.of`,
    which :meth:`Family.pack` calls): family → the names of the kinds a run packs."""
    used: dict[Family, set[str]] = {}
    _PACKING.append(used)
    try:
        yield used
    finally:
        _PACKING.remove(used)


_SPECIALISED: dict[tuple[Any, str], Any] = {}
"""(compiled function, variant) → its copy calling the variant's dispatch."""


def specialise(functions: dict[str, Any], used: dict[Family, set[str]]) -> dict[str, Any]:
    """``functions`` (name → compiled function) calling only the kinds a run uses.

    Every compiled function that calls a family's dispatch, directly or through others,
    carries every declared kind of that family into its machine code: LLVM compiles and
    optimises them all at each level of the calls. Here each family of ``used`` gets its
    dispatch over only the kinds the run packed (:meth:`Family.dispatch`), and each
    function on a path from ``functions`` to a family's dispatch is copied — the same
    code with the dispatch replaced in its globals — and compiled as a *variant*: its
    entries in the kernel cache are kept apart by the digest of the dispatch modules it
    uses (:data:`hybridlab._kernel_cache.VARIANT`). A function that reaches no dispatch
    is returned as it is. A kind the run did not pack raises in the variant's dispatch.

    Parameters
    ----------
    functions
        The run's entry points (the generated run loop's functions).
    used
        Family → kind names, from :func:`packing`.

    Returns
    -------
    dict
        The same names → the variants (or the functions themselves).
    """
    if numba.config.DISABLE_JIT:
        return dict(functions)
    modules: list[str] = []
    replaced: dict[Any, Any] = {}
    for family in sorted(used, key=lambda f: f.name):
        name, swaps = family.dispatch(used[family])
        if swaps:
            modules.append(name)
            replaced.update(swaps)
    if not replaced:
        return dict(functions)
    variant = hashlib.sha256(" ".join(modules).encode()).hexdigest()[:12]
    seen: dict[Any, Any] = {}

    def visit(original: Any) -> Any:
        if original in seen:
            return seen[original]
        # a family's dispatch becomes the run's, whose kernels may call another family's
        # dispatch in turn (a transfer system loads the specimen)
        function = replaced.get(original, original)
        seen[original] = function  # a cycle of calls keeps the function itself
        py_func = function.py_func
        rebound = {}
        for ref in global_names(py_func.__code__):
            value = py_func.__globals__.get(ref)
            if isinstance(value, Dispatcher):
                found = visit(value)
                if found is not value:
                    rebound[ref] = found
        if not rebound:
            return function
        key = (function, variant)
        if key not in _SPECIALISED:
            scope = {**py_func.__globals__, **rebound}
            copy = FunctionType(
                py_func.__code__, scope, py_func.__name__, py_func.__defaults__,
                py_func.__closure__,
            )  # fmt: skip
            # numba names a function's machine code after its module, qualified name and
            # a per-process counter, and the JIT links calls by that name, taking any two
            # codes of one name to be the same: two variants compiled in different
            # processes (and both found in the cache by a later one) must not share it
            copy.__qualname__ = f"{py_func.__qualname__}__v{variant}"
            copy.__kwdefaults__ = py_func.__kwdefaults__
            setattr(copy, VARIANT, variant)
            compiled = numba.jit(**function.targetoptions)(copy)
            if not isinstance(function._cache, NullCache):
                compiled.enable_caching()
            _SPECIALISED[key] = compiled
        seen[original] = _SPECIALISED[key]
        return seen[original]

    return {name: visit(function) for name, function in functions.items()}


def _plugin_source(entry: str) -> tuple[str, Path | None]:
    """The module name a plugin entry is imported under, and its file."""
    if entry.endswith(".py"):
        path = Path(entry).resolve()
        if not path.is_file():
            raise PartError(f"{PLUGINS_VARIABLE}: no file {entry!r}")
        return f"hybridlab_part_{path.stem}", path
    try:
        spec = importlib.util.find_spec(entry)
    except ImportError as err:
        raise PartError(f"{PLUGINS_VARIABLE}: cannot import {entry!r} ({err})") from None
    if spec is None:
        raise PartError(f"{PLUGINS_VARIABLE}: cannot import {entry!r} (no such module)")
    origin = spec.origin
    return entry, Path(origin) if origin and origin.endswith(".py") else None


def _imports(path: Path | None) -> set[str]:
    """The modules a file imports (``import a.b``, ``from a.b import c``)."""
    if path is None:
        return set()
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def load_plugins(family_module: str | None = None) -> list[ModuleType]:
    """Import the modules named in :data:`PLUGINS_VARIABLE` (a dotted name, or the path of
    a ``.py`` file, imported under the name ``hybridlab_part_<stem>``) that import
    ``family_module`` (the module whose decorator declares a family's kinds); every one
    with ``None``.

    Each family imports its own parts just before it generates its dispatch, so that a
    part may import the dispatch of a family generated before its own (a transfer system
    loads the specimen through ``specimen_force``).
    """
    loaded = []
    for entry in filter(None, os.environ.get(PLUGINS_VARIABLE, "").split(os.pathsep)):
        name, path = _plugin_source(entry)
        if family_module is not None and family_module not in _imports(path):
            continue
        if name in sys.modules:
            loaded.append(sys.modules[name])
            continue
        if path is not None and entry.endswith(".py"):
            spec = importlib.util.spec_from_file_location(name, path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
        else:
            try:
                module = importlib.import_module(entry)
            except ImportError as err:
                raise PartError(f"{PLUGINS_VARIABLE}: cannot import {entry!r} ({err})") from None
        loaded.append(module)
    return loaded
