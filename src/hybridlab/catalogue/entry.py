"""One catalogue entry: what a run was, where its result is, what it gave."""

from __future__ import annotations

import functools
import getpass
import hashlib
import socket
import subprocess
import tomllib
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab import __version__
from hybridlab.engine.result import Result
from hybridlab.engine.timing_verdict import TimingVerdict
from hybridlab.errors import HybridlabError

STOP_KINDS = (
    "interrupted",
    "overrun_abort",
    "numerical_instability",
    "communication_loss",
    "link_fault",
    "limit_trip",
)
"""Event kinds that end a run early, in the order :func:`stop_reason` prefers them."""


def sha256_of(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@functools.cache
def source_commit() -> str | None:
    """The git commit of the package's own checkout (``+dirty`` with local changes), if any."""
    here = Path(__file__).resolve().parent

    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(
                ["git", "-C", str(here), *args], capture_output=True, text=True, timeout=5
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    if not commit:
        return None
    return commit + ("+dirty" if git("status", "--porcelain", "--untracked-files=no") else "")


def stop_reason(result: Result) -> str:
    """The kind of the event that ended the run early, or ``"completed"``."""
    kinds = {e.kind for e in result.events}
    return next((k for k in STOP_KINDS if k in kinds), "completed")


def timing_verdict(result: Result) -> str | None:
    """The real-time verdict stored in the result (:class:`TimingVerdict`; for a result
    written before verdicts were stored, its overrun count; ``None`` for a virtual run)."""
    verdict = TimingVerdict.from_timing(result.timing)
    if verdict is not None:
        return verdict.line().removeprefix("timing verdict: ")
    if result.timing.get("realtime"):
        overruns = int(result.timing.get("overruns", 0))
        return f"real time, {overruns} overruns"
    return None


def method_indices(result: Result) -> dict[str, tuple[np.ndarray, str]]:
    """The key indices of the result's method (its default criteria set), name → (values
    per member, unit); empty when no set applies to the result."""
    from hybridlab.analysis import criteria as criteria_sets

    try:
        chosen = criteria_sets.get(None, result)
        values = chosen.compute(result)
    except (HybridlabError, KeyError, ValueError):
        return {}
    return {
        name: (np.atleast_1d(np.asarray(v, dtype=float)), chosen.units.get(name, ""))
        for name, v in values.items()
    }


def _side(config: str) -> tuple[str, str | None]:
    """The physical side's type and address from the resolved configuration."""
    try:
        lab = tomllib.loads(config).get("lab", {})
    except tomllib.TOMLDecodeError:
        return "unknown", None
    kind = str(lab.get("type", "virtual"))
    host, port = lab.get("host"), lab.get("port")
    return kind, (f"{host}:{port}" if host is not None else None)


@dataclass
class Entry:
    """A catalogue entry (one row of ``runs`` and its rows of ``indices``)."""

    kind: str
    result_path: str
    result_sha256: str
    stop_reason: str
    method: str
    config: str
    members: int
    duration: float
    test_file: str | None = None
    test_sha256: str | None = None
    side_type: str = "virtual"
    side_address: str | None = None
    timing_verdict: str | None = None
    indices: dict[str, tuple[np.ndarray, str]] = field(default_factory=dict)
    created: str = field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))
    user: str = field(default_factory=getpass.getuser)
    host: str = field(default_factory=socket.gethostname)
    hybridlab_version: str = __version__
    commit: str | None = field(default_factory=source_commit)

    @classmethod
    def of_result(
        cls, result_path: Path, result: Result, test_file: Path | None, kind: str = "run"
    ) -> Entry:
        """The entry of a saved result (its file hashed as written)."""
        side_type, side_address = _side(result.config)
        return cls(
            kind=kind,
            result_path=str(result_path.resolve()),
            result_sha256=sha256_of(result_path),
            stop_reason=stop_reason(result),
            method=result.method,
            config=result.config,
            members=result.batch,
            duration=result.n_ticks * result.dt,
            test_file=str(test_file.resolve()) if test_file else None,
            test_sha256=sha256_of(test_file) if test_file and test_file.is_file() else None,
            side_type=side_type,
            side_address=side_address,
            timing_verdict=timing_verdict(result),
            indices=method_indices(result),
        )

    @classmethod
    def of_sweep(
        cls,
        table: Path,
        test_file: Path,
        method: str,
        config: str,
        members: int,
        duration: float,
        stop_reason: str,
    ) -> Entry:
        """The entry of a sweep: its result is the member table (the indices are in it)."""
        side_type, side_address = _side(config)
        return cls(
            kind="sweep",
            result_path=str(table.resolve()),
            result_sha256=sha256_of(table),
            stop_reason=stop_reason,
            method=method,
            config=config,
            members=members,
            duration=duration,
            test_file=str(test_file.resolve()),
            test_sha256=sha256_of(test_file) if test_file.is_file() else None,
            side_type=side_type,
            side_address=side_address,
        )

    def row(self) -> dict[str, Any]:
        """The ``runs`` row."""
        names = (
            "created kind user host hybridlab_version commit test_file test_sha256 config "
            "method side_type side_address members duration result_path result_sha256 "
            "stop_reason timing_verdict"
        ).split()
        return {name: getattr(self, name) for name in names}

    def index_rows(self) -> list[dict[str, Any]]:
        """The ``indices`` rows: one per index and batch member (NaN stored as NULL)."""
        return [
            {
                "name": name,
                "member": member,
                "position": position,
                "value": float(v) if np.isfinite(v) else None,
                "unit": unit,
            }
            for position, (name, (values, unit)) in enumerate(self.indices.items())
            for member, v in enumerate(values)
        ]
