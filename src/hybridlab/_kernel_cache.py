"""Where the compiled kernels are kept between runs, and when they are stale.

numba caches a compiled function on disk and, by default, treats it as fresh while its own
source file is unchanged. A kernel that calls a kernel of another module (every method
kernel calls part kernels; every generated run loop calls a method and a side) would then
run stale machine code after an edit of the callee. So the freshness stamp of a function
here is the *code* of its module and of every module of the package that module imports,
directly or through others:

- the code of a module is its syntax tree without docstrings (``ast.dump``, which leaves
  out comments, blank lines and line numbers), so a docstring or comment edit recompiles
  nothing;
- an edit of a kernel module recompiles the kernels of that module and of the modules that
  import it, and nothing else.

The cache lives in ``$HYBRIDLAB_CACHE`` (default ``~/.cache/hybridlab``)
``/kernels/numba-<numba version>-py<major><minor>/``; the run loops that the executor
generates sit beside it in ``loops/<checkout>/`` (:func:`loops_dir`: one folder per
installed copy of the package, so that two checkouts on one machine do not overwrite each
other's compiled loops). The module digests are memoised in
``digests.json`` there, keyed by each file's size and modification time, so a process
parses only the files that changed. This must be set before the first compiled part is
imported, hence here, at package import.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numba
from numba.core.caching import NullCache, UserProvidedCacheLocator
from numba.core.dispatcher import Dispatcher

PACKAGE = Path(__file__).resolve().parent
"""The package's folder: only its modules count towards a stamp."""


def cache_root() -> Path:
    """``$HYBRIDLAB_CACHE`` or ``~/.cache/hybridlab``."""
    given = os.environ.get("HYBRIDLAB_CACHE")
    return Path(given) if given else Path.home() / ".cache" / "hybridlab"


def kernel_dir() -> Path:
    """The folder of the compiled kernels and generated run loops of this numba and Python."""
    version = f"numba-{numba.__version__}-py{sys.version_info[0]}{sys.version_info[1]}"
    return cache_root() / "kernels" / version


def loops_dir() -> Path:
    """The folder of the generated run loops of this copy of the package: their source is
    the same in every checkout, but their compiled code follows the checkout's modules."""
    checkout = hashlib.sha256(str(PACKAGE).encode()).hexdigest()[:12]
    return kernel_dir() / "loops" / checkout


def _strip_docstrings(tree: ast.Module) -> ast.Module:
    """``tree`` without the docstring of the module, of any class and of any function."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (
                body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _module_file(name: str) -> Path | None:
    """The source file of the package module ``name`` (a dotted name), if it is one."""
    if name != "hybridlab" and not name.startswith("hybridlab."):
        return None
    parts = name.split(".")[1:]
    base = PACKAGE.joinpath(*parts)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _package_name(path: Path) -> str:
    """The dotted module name of a file of the package ("" for a file outside it)."""
    if not path.resolve().is_relative_to(PACKAGE):
        return ""
    parts = list(path.resolve().relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(["hybridlab", *parts])


def digest_module(path: Path) -> tuple[str, list[str]]:
    """The code digest of one module and the package modules it imports.

    Parameters
    ----------
    path
        A ``.py`` file of the package.

    Returns
    -------
    digest, imports
        SHA-256 (hex) of the docstring-free syntax tree, and the files (as strings) of the
        package modules named by its ``import`` and ``from … import`` statements (a name
        imported from a package counts when it is a submodule).
    """
    tree = _strip_docstrings(ast.parse(path.read_bytes(), filename=str(path)))
    here = _package_name(path)
    is_package = path.name == "__init__.py"
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = here.split(".")
                drop = node.level - 1 if is_package else node.level
                anchor = anchor[: len(anchor) - drop]
                base = ".".join([*anchor, node.module] if node.module else anchor)
            else:
                base = node.module or ""
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    files = sorted({str(f) for f in map(_module_file, names) if f is not None} - {str(path)})
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest(), files


class _Digests:
    """Module digests of this process, memoised on disk by file size and mtime."""

    def __init__(self, store: Path) -> None:
        self.store = store
        self.known: dict[str, list] = {}
        self.changed = False
        try:
            self.known = json.loads(store.read_text())
        except (OSError, ValueError):
            self.known = {}

    def of(self, path: Path) -> tuple[str, list[str]]:
        """The digest and imports of ``path`` (parsed only when the file changed)."""
        key = str(path)
        st = path.stat()
        seen = self.known.get(key)
        if seen is not None and seen[0] == st.st_mtime_ns and seen[1] == st.st_size:
            return seen[2], seen[3]
        digest, imports = digest_module(path)
        self.known[key] = [st.st_mtime_ns, st.st_size, digest, imports]
        self.changed = True
        return digest, imports

    def save(self) -> None:
        """Write the memo back (atomically) when a digest was computed."""
        if not self.changed:
            return
        try:
            self.store.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.store.with_name(f"{self.store.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps(self.known))
            tmp.replace(self.store)
            self.changed = False
        except OSError:
            pass  # a read-only cache: the digests are computed again next time


@functools.cache
def _digests() -> _Digests:
    return _Digests(kernel_dir() / "digests.json")


GENERATED: dict[str, str] = {}
"""Package file → digest of the generated module it exposes (a family's dispatch)."""


def register_generated(module_file: str, digest: str) -> None:
    """Count ``digest`` (of a generated module's source) as part of the code of the
    package module ``module_file`` that exposes it.

    A kernel that imports that module, directly or through others, is then stale when the
    generated source changes (a part declared or removed), and its cache entries are kept
    apart per generated source (:meth:`ImportClosureLocator.get_disambiguator`), so that
    runs with and without a part of ``HYBRIDLAB_PARTS`` do not overwrite each other's.
    """
    GENERATED[str(Path(module_file).resolve())] = digest
    code_stamp.cache_clear()
    _closure.cache_clear()


@functools.cache
def _closure(path: str) -> dict[str, str]:
    """File → code digest of ``path``'s package imports, directly or through others, and of
    ``path`` itself when it is a package module (a generated module counts its whole text
    in :func:`code_stamp`)."""
    memo = _digests()
    start = Path(path).resolve()
    if start.is_relative_to(PACKAGE):
        pending = [start]
    else:  # a generated module: what it imports from the package
        pending = []
        tree = ast.parse(start.read_bytes())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                found = _module_file(node.module)
                if found is not None:
                    pending.append(found)
    seen: dict[str, str] = {}
    while pending:
        file = pending.pop()
        if str(file) in seen:
            continue
        digest, imports = memo.of(file)
        seen[str(file)] = digest + GENERATED.get(str(file), "")
        pending.extend(Path(f) for f in imports if f not in seen)
    memo.save()
    return seen


def generated_tag(path: str) -> str:
    """A short digest of the generated modules in the import closure of ``path`` (""
    for none)."""
    found = sorted(GENERATED[f] for f in _closure(path) if f in GENERATED)
    return hashlib.sha256("".join(found).encode()).hexdigest()[:8] if found else ""


@functools.cache
def code_stamp(path: str) -> str:
    """The freshness stamp of a module: the digests of it and of its package imports.

    Parameters
    ----------
    path
        A source file. Outside the package (a generated module), its whole text counts
        and its package imports are followed as for a package module.

    Returns
    -------
    str
        SHA-256 (hex) over the sorted ``(file, digest)`` pairs of the import closure (a
        file that exposes a generated module with that module's digest appended).
    """
    start = Path(path).resolve()
    seen = _closure(path)
    hasher = hashlib.sha256()
    if not start.is_relative_to(PACKAGE):
        hasher.update(start.read_bytes())
    for file in sorted(seen):
        hasher.update(str(Path(file).relative_to(PACKAGE)).encode())
        hasher.update(seen[file].encode())
    return hasher.hexdigest()


VARIANT = "_hybridlab_variant"
"""Attribute of a run's copy of a compiled function (:func:`hybridlab.parts.specialise`):
the digest of the dispatch it calls, which keeps its cache entries apart."""


class ImportClosureLocator(UserProvidedCacheLocator):
    """numba's cache locator for the package: fresh while the import closure's code is.

    The cache folder is numba's ``CACHE_DIR`` (set by :func:`configure_kernel_cache`); the
    stamp is :func:`code_stamp` of the function's file; the file name of a cached function
    carries no line number, so an edit that only moves a kernel keeps its entry. A run's
    copy of a function (:data:`VARIANT`) has its variant in its stamp and file name.
    """

    variant = ""

    def get_source_stamp(self) -> str:
        return code_stamp(self._py_file) + self.variant

    def get_disambiguator(self) -> str:
        return "k" + generated_tag(self._py_file) + (f"-v{self.variant}" if self.variant else "")

    @classmethod
    def from_function(cls, py_func: object, py_file: str) -> ImportClosureLocator | None:
        path = Path(py_file).resolve()
        if not (path.is_relative_to(PACKAGE) or path.is_relative_to(kernel_dir().resolve())):
            return None
        locator = super().from_function(py_func, py_file)
        if locator is not None:
            locator.variant = getattr(py_func, VARIANT, "")
        return locator


def configure_kernel_cache() -> None:
    """Point numba's cache at :func:`kernel_dir` with :class:`ImportClosureLocator`.

    Nothing changes when ``NUMBA_CACHE_DIR`` is set (numba's own rules then apply), or when
    the cache folder cannot be written (numba then compiles in memory every run).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = kernel_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    numba.config.CACHE_DIR = str(folder / "numba")
    if not numba.config.CACHE_LOCATOR_CLASSES:
        numba.config.CACHE_LOCATOR_CLASSES = (
            "hybridlab._kernel_cache.ImportClosureLocator,UserProvidedCacheLocator"
        )


def global_names(code: Any) -> set[str]:
    """The global names ``code`` and the code nested in it refer to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if hasattr(const, "co_names"):
            names |= global_names(const)
    return names


def reachable(functions: Iterable[Any]) -> list[Any]:
    """The compiled functions ``functions`` call, directly or through others, and they."""
    found: dict[int, Any] = {}
    pending = [f for f in functions if isinstance(f, Dispatcher)]
    while pending:
        function = pending.pop()
        if id(function) in found:
            continue
        found[id(function)] = function
        scope = function.py_func.__globals__
        for name in global_names(function.py_func.__code__):
            value = scope.get(name)
            if isinstance(value, Dispatcher) and id(value) not in found:
                pending.append(value)
    return list(found.values())


def uncached(functions: Iterable[Any]) -> int:
    """How many of the package's compiled functions that ``functions`` reach have no
    fresh entry in the kernel cache: the kernels a first call will compile (a function
    inlined into its callers, ``inline="always"``, is never compiled on its own)."""
    count = 0
    for function in reachable(functions):
        cache = function._cache
        inlined = function.targetoptions.get("inline", "never") != "never"
        if isinstance(cache, NullCache) or function.overloads or inlined:
            continue
        if not cache._cache_file._load_index():  # absent, or stale
            count += 1
    return count


COMPILING: list[Callable[[int], None]] = []
"""Called with :func:`uncached` of a run's loop before its first call (the command
line's compile notice, :mod:`hybridlab.commands.compile_notice`)."""


def announce(functions: Iterable[Any]) -> None:
    """Tell :data:`COMPILING` how many kernels the first call of ``functions`` compiles."""
    if COMPILING:
        count = uncached(functions)
        for listener in COMPILING:
            listener(count)
