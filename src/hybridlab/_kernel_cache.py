"""Where the compiled kernels are kept between runs (numba's on-disk cache).

numba invalidates a cached function only when its own source file changes, not when a
function it calls changes in another file. So that an edited part never runs stale
machine code, the cache lives in a folder named after a hash of the package's compiled
sources:
``$HYBRIDLAB_CACHE`` (default ``~/.cache/hybridlab``) ``/kernels/<hash>/``. This must be
set before the first compiled part is imported, hence here, at package import.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def cache_root() -> Path:
    """``$HYBRIDLAB_CACHE`` or ``~/.cache/hybridlab``."""
    given = os.environ.get("HYBRIDLAB_CACHE")
    return Path(given) if given else Path.home() / ".cache" / "hybridlab"


def source_hash() -> str:
    """SHA-256 (16 hex digits) over the package's compiled sources, in path order.

    Only files that define compiled functions count (every function a kernel calls is
    compiled, so it lives in such a file): editing the command line or the reports does
    not recompile the kernels.
    """
    package = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        text = path.read_bytes()
        if b"@njit" in text:
            digest.update(str(path.relative_to(package)).encode())
            digest.update(text)
    return digest.hexdigest()[:16]


def kernel_dir() -> Path:
    """The folder of this source version's compiled kernels and generated run loops."""
    return cache_root() / "kernels" / source_hash()


def configure_kernel_cache() -> None:
    """Point numba's cache at :func:`kernel_dir` unless ``NUMBA_CACHE_DIR`` is set."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    folder = kernel_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # no writable cache: numba compiles in memory every run
    numba.config.CACHE_DIR = str(folder / "numba")
