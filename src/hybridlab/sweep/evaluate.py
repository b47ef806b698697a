"""One chunk of a sweep: its members built as one batch, run compiled, summarised.

This is what a worker runs, in a local process or on a Dask worker: a
:class:`ChunkTask` in (the test without its ``[sweep]`` table and the chunk's values),
a :class:`ChunkOutput` out (plain arrays, small enough to send back). Per member it keeps
what the sweep asks for — the indices of the criteria set, the peak ``max|·|`` and the RMS
``√(mean(·²))`` of every recorded signal over the samples the member ran, its stop status
and events — and the full time histories only of the signals named in ``keep``.

A member whose values the test refuses is recorded with ``status = "config_error"`` and
the message; a member stopped by a limit trip or a non-finite state keeps its status and
event; the other members of the chunk run as usual.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.errors import HybridlabError
from hybridlab.sweep.spec import with_values

STOP_KINDS = ("numerical_instability", "limit_trip")
"""Events that stop a member, in order of precedence for its ``status``."""
_MEMBER = re.compile(r" \(batch member (\d+)\)")


@dataclass(frozen=True)
class ChunkTask:
    """The work of one chunk.

    Attributes
    ----------
    config:
        The parsed test file without its ``[sweep]`` table.
    base_dir:
        Folder of the test file (relative paths in it start there).
    values:
        Dotted key → the value of each member of the chunk, as the test file would say it.
    keep:
        Signals whose full time histories are returned.
    criteria:
        Criteria set of the indices (``None``: the set of the test's method).
    threads:
        numba threads for the batch (0: leave numba's setting alone).
    """

    config: dict[str, Any]
    base_dir: str
    values: dict[str, list[Any]]
    keep: tuple[str, ...] = ()
    criteria: str | None = None
    threads: int = 1

    @property
    def size(self) -> int:
        """Members in the chunk."""
        return len(next(iter(self.values.values())))


@dataclass
class ChunkOutput:
    """The summary of a chunk's members: columns of one value per member, with units."""

    columns: dict[str, np.ndarray]
    units: dict[str, str]
    histories: dict[str, np.ndarray] = field(default_factory=dict)
    """Kept signal → ``(members, samples)`` (SI; NaN where a member did not run)."""
    dt: float = 0.0
    """Sample time of the histories (s)."""
    member_ticks: float = 0.0
    """Ticks run, summed over the members."""
    seconds: float = 0.0
    """Wall time of the chunk: building, running and summarising its members (s)."""


def _subset(values: dict[str, list[Any]], members: Sequence[int]) -> dict[str, list[Any]]:
    return {key: [v[b] for b in members] for key, v in values.items()}


def _build(task: ChunkTask, members: Sequence[int]) -> Any:
    from hybridlab.config import prepare

    config = with_values(task.config, _subset(task.values, members))
    return prepare(config, Path(task.base_dir))


def member_events(result: Any) -> list[list[Any]]:
    """The events of each member of a result (a batch names them ``(batch member b)``)."""
    out: list[list[Any]] = [[] for _ in range(result.batch)]
    for event in result.events:
        match = _MEMBER.search(event.message)
        if match is None and result.batch == 1:
            out[0].append(event)
        elif match is not None:
            message = _MEMBER.sub("", event.message)
            out[int(match.group(1))].append(type(event)(event.time, event.kind, message))
    return out


def _padded(values: np.ndarray, samples: int) -> np.ndarray:
    """``(B, n)`` samples as ``(B, samples)``, NaN after the end (a run of one member that
    stopped early is shorter than a batch's)."""
    out = np.full((values.shape[0], samples), np.nan)
    out[:, : values.shape[1]] = values
    return out


def peak_and_rms(signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per member of a ``(B, N)`` signal, ``max|x|`` and ``√(mean x²)`` over the samples
    that are not NaN (the samples a member ran); NaN for a member without any."""
    ran = ~np.isnan(signal)
    work = np.abs(signal)
    peak = np.fmax.reduce(work, axis=1)  # fmax skips NaN
    np.square(signal, out=work)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(np.sum(work, axis=1, where=ran) / ran.sum(axis=1))
    return peak, rms


def _summary(task: ChunkTask, result: Any, samples: int) -> ChunkOutput:
    """Indices, peaks, RMS, status and events of every member of ``result``.

    A member stopped before its end (limit trip, non-finite state) has NaN indices, as a
    batch's NaN-padded recording gives, whatever the size of its chunk; its peaks and
    RMS are those of the samples it ran.
    """
    from hybridlab.analysis import criteria as criteria_sets

    if any(e.kind == "interrupted" for e in result.events):
        raise KeyboardInterrupt  # Ctrl-C in the run: the chunk is not finished
    criteria = criteria_sets.get(task.criteria, result)
    columns: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for key, values in criteria.compute(result).items():
        columns[key] = np.array(values, dtype=float)
        units[key] = criteria.units.get(key, "")
    indices = list(columns)
    for name, signal in result.signals.items():
        columns[f"peak_{name}"], columns[f"rms_{name}"] = peak_and_rms(signal)
        units[f"peak_{name}"] = units[f"rms_{name}"] = result.units.get(name, "")
    status, event, event_time = [], [], []
    for member, events in enumerate(member_events(result)):
        stops = [e for kind in STOP_KINDS for e in events if e.kind == kind]
        if stops:
            for key in indices:
                columns[key][member] = np.nan
        finite = all(np.isfinite(columns[key][member]) for key in indices)
        status.append(stops[0].kind if stops else ("completed" if finite else "non_finite"))
        event_time.append(stops[0].time if stops else np.nan)
        event.append("; ".join(f"{e.time:.6g} s: {e.kind}: {e.message}" for e in events))
    columns["status"] = np.array(status, dtype=str)
    columns["event_time"] = np.array(event_time, dtype=float)
    columns["event"] = np.array(event, dtype=str)
    units["event_time"] = "s"
    histories = {}
    for name in task.keep:
        histories[name] = _padded(result[name], samples)
        units[name] = result.units.get(name, "")
    return ChunkOutput(columns, units, histories, result.dt, result.timing["member_ticks"])


def _placed(out: ChunkOutput, members: Sequence[int], refused: dict[int, str]) -> ChunkOutput:
    """The summary of the members that ran placed among all rows of the chunk; the
    refused members' rows are empty but for their status and message."""
    size = len(members) + len(refused)
    columns = {}
    for key, values in out.columns.items():
        column = np.full(size, np.nan, dtype=object if values.dtype.kind == "U" else float)
        column[list(members)] = values
        columns[key] = column
    for b, message in refused.items():
        columns["status"][b] = "config_error"
        columns["event"][b] = message
    for key in ("status", "event"):
        columns[key] = columns[key].astype(str)
    histories = {}
    for key, values in out.histories.items():
        histories[key] = np.full((size, values.shape[1]), np.nan)
        histories[key][list(members)] = values
    return ChunkOutput(columns, out.units, histories, out.dt, out.member_ticks)


def compile_kernels(task: ChunkTask) -> None:
    """Compile, or load, the run loop of the chunk's first member in this process, so that
    the processes started after it find its kernels in the kernel cache (a member the test
    refuses, or a run stepped in Python, compiles nothing here: its worker says why)."""
    from hybridlab.engine.loop import prepare_run, stepped_in_python

    try:
        test = _build(task, [0])
    except HybridlabError:
        return
    method = test.method
    if stepped_in_python(method) or getattr(method.side, "remote", False):
        return
    run = prepare_run(method, test.record_every)
    run.loop.run_member(0, 0, 0, test.record_every, *run.arrays)


def evaluate(task: ChunkTask) -> ChunkOutput:
    """Build the chunk's members as one batch, run it, and summarise every member.

    Members the test refuses are found one by one (only when the whole chunk is refused)
    and recorded with ``status = "config_error"``; the rest run as one batch.
    """
    from hybridlab.engine.executor import run_virtual

    started = time.perf_counter()
    if task.threads:
        import numba

        numba.set_num_threads(min(task.threads, numba.config.NUMBA_NUM_THREADS))
    size = task.size
    members = list(range(size))
    refused: dict[int, str] = {}
    try:
        test = _build(task, members)
    except HybridlabError:
        for b in members:
            try:
                _build(task, [b])
            except HybridlabError as err:
                refused[b] = str(err)
        members = [b for b in members if b not in refused]
        test = None
        if members:
            try:
                test = _build(task, members)
            except HybridlabError as err:  # refused only together (e.g. durations differ)
                refused.update(dict.fromkeys(members, str(err)))
                members = []
    if test is None:
        out = ChunkOutput(
            {
                "status": np.full(size, "config_error"),
                "event_time": np.full(size, np.nan),
                "event": np.array([refused[b] for b in range(size)], dtype=str),
            },
            {"event_time": "s"},
        )
    else:
        result = run_virtual(test.method, test.n_steps, record_every=test.record_every)
        out = _summary(task, result, -(-test.n_steps // test.record_every))
        if refused:
            out = _placed(out, members, refused)
    out.seconds = time.perf_counter() - started
    return out
