"""The folder of a sweep: finished chunks kept as they complete, so that a sweep resumes.

::

    OUT/manifest.json            hash of the test file's content, members, chunk size
    OUT/test.toml                the test file as given
    OUT/resolved.toml            its resolved configuration (SI) and the [sweep] table
    OUT/chunks/chunk-000012.npz  one per finished chunk (written under a temporary name
                                 and renamed: a chunk file is complete or absent)
    OUT/sweep.log                one line per start and per chunk run
    OUT/table.parquet            the table, one row per member (pandas + pyarrow), the
                                 units in the schema metadata (key ``hybridlab``)
    OUT/table.csv                the same, each header ``name [unit]``
    OUT/histories.h5             the kept time histories: /time, /signals/<name>
                                 (members, samples) with attribute ``units``

The hash is that of the parsed test file (tables and values, not comments or layout), so
a rerun of the same test skips its finished chunks and a changed one is refused unless
``restart`` discards the old results.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.errors import HybridlabError
from hybridlab.outputs import SWEEP_MANIFEST, check_sweep_folder
from hybridlab.sweep.evaluate import ChunkOutput

FORMAT = 1
MANIFEST = SWEEP_MANIFEST
_OWN = (
    MANIFEST,
    "test.toml",
    "resolved.toml",
    "chunks",
    "sweep.log",
    "table.parquet",
    "table.csv",
    "histories.h5",
)
"""Everything a sweep writes in its folder (``restart`` removes exactly these)."""
_COLUMN, _HISTORY = "column:", "history:"


def content_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 of a parsed test file's tables and values (canonical JSON)."""
    text = json.dumps(config, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def atomic_write(path: Path, write: Any) -> None:
    """``write(file)`` into ``path`` under a temporary name, then renamed into place."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class SweepStore:
    """The output folder of one sweep."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)
        self.chunks = self.folder / "chunks"

    def manifest(self) -> dict[str, Any] | None:
        """The manifest of an earlier start, or ``None``."""
        path = self.folder / MANIFEST
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            raise HybridlabError(f"-o {self.folder}: unreadable {MANIFEST}") from None

    def check(self, digest: str, restart: bool) -> int | None:
        """Refuse a folder that is not this sweep's; return the chunk size of an earlier
        start of the same sweep (``None`` for a new one). ``restart`` discards it.

        Raises
        ------
        HybridlabError
            When the folder is a file, holds other files, or a sweep of another test.
        """
        check_sweep_folder(self.folder)
        manifest = self.manifest()
        if manifest is None:
            return None
        if restart:
            self.clear()
            return None
        if manifest.get("sha256") != digest or manifest.get("format") != FORMAT:
            raise HybridlabError(
                f"-o {self.folder}: holds the results of a different test file (its content "
                "changed since); add --restart to discard them, or choose another folder"
            )
        return int(manifest["chunk_size"])

    def clear(self) -> None:
        """Remove everything a sweep wrote in the folder (nothing else)."""
        for name in _OWN:
            path = self.folder / name
            if path.is_dir():
                shutil.rmtree(path)
            else:
                path.unlink(missing_ok=True)

    def start(self, manifest: dict[str, Any], source: str, resolved: str) -> None:
        """Create the folder and write the manifest and the test's texts (once)."""
        self.chunks.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"format": FORMAT, **manifest}, indent=2)
        atomic_write(self.folder / MANIFEST, lambda f: f.write(text.encode()))
        atomic_write(self.folder / "test.toml", lambda f: f.write(source.encode()))
        atomic_write(self.folder / "resolved.toml", lambda f: f.write(resolved.encode()))

    def log(self, message: str) -> None:
        """Append one time-stamped line to ``sweep.log``."""
        stamp = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        with open(self.folder / "sweep.log", "a") as f:
            f.write(f"{stamp} {message}\n")

    def chunk_path(self, chunk: int) -> Path:
        """File of chunk number ``chunk``."""
        return self.chunks / f"chunk-{chunk:06d}.npz"

    def finished(self) -> set[int]:
        """Numbers of the chunks whose files exist."""
        if not self.chunks.is_dir():
            return set()
        return {int(p.stem.split("-")[1]) for p in self.chunks.glob("chunk-*.npz")}

    def write_chunk(
        self, chunk: int, columns: Mapping[str, np.ndarray], output: ChunkOutput
    ) -> None:
        """Write a finished chunk atomically: its parameter columns and its summary."""
        arrays = {f"{_COLUMN}{k}": _plain(v) for k, v in {**columns, **output.columns}.items()}
        arrays.update({f"{_HISTORY}{k}": v for k, v in output.histories.items()})
        meta = {"units": output.units, "dt": output.dt, "member_ticks": output.member_ticks}
        arrays["meta"] = np.array(json.dumps(meta))
        # savez's own keyword named, so that no array's name can be taken for it
        atomic_write(self.chunk_path(chunk), lambda f: np.savez(f, allow_pickle=True, **arrays))

    def read_chunk(
        self, chunk: int
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, Any]]:
        """Columns, histories and metadata (units, dt) of a finished chunk."""
        with np.load(self.chunk_path(chunk), allow_pickle=False) as data:
            columns = {k[len(_COLUMN) :]: data[k] for k in data.files if k.startswith(_COLUMN)}
            histories = {k[len(_HISTORY) :]: data[k] for k in data.files if k.startswith(_HISTORY)}
            meta = json.loads(str(data["meta"]))
        return columns, histories, meta


def _plain(values: np.ndarray) -> np.ndarray:
    """An array ``np.savez`` stores without pickling (names as unicode)."""
    values = np.asarray(values)
    return values.astype(str) if values.dtype == object else values
