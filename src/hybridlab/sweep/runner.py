"""A sweep from its test file to its table: read, check, split, run, keep, join.

:func:`load_sweep` reads a test file with a ``[sweep]`` table and checks every swept key
by building the test with it (a key that does not exist or cannot vary is refused with a
message naming the sweep key); :func:`run_sweep` runs the chunks that are not finished yet
on an engine, writes each one as it completes, and joins them into the table.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.sweep.engines import Engine
from hybridlab.sweep.evaluate import ChunkTask
from hybridlab.sweep.plan import DEFAULT_MEMORY_MIB, ChunkPlan, plan_chunks, recorded_names
from hybridlab.sweep.spec import SweepSpec, parse_sweep, with_values
from hybridlab.sweep.store import SweepStore, content_hash
from hybridlab.sweep.table import SweepTable, assemble


@dataclass
class SweepFile:
    """A test file with its sweep, checked.

    Attributes
    ----------
    path, text:
        The file and its text.
    config:
        The parsed test without its ``[sweep]`` table.
    spec:
        The parsed ``[sweep]`` table.
    digest:
        :func:`~hybridlab.sweep.store.content_hash` of the whole file.
    test:
        The test built once with the first (grid) or central (Monte Carlo) values.
    """

    path: Path
    text: str
    config: dict[str, Any]
    spec: SweepSpec
    digest: str
    test: Any

    def task(self, start: int, stop: int, threads: int) -> ChunkTask:
        """The work of members ``start … stop − 1``."""
        spec = self.spec
        values = spec.values(start, stop)
        return ChunkTask(
            self.config, str(self.path.parent), values, spec.keep, spec.criteria, threads
        )


def _where(spec: SweepSpec, key: str) -> str:
    return (
        f"sweep.grid {key!r}" if key in {p.key for p in spec.grid} else f"sweep.montecarlo {key!r}"
    )


def _refers_to(err: ConfigError, key: str) -> bool:
    """Whether an error is about ``key``, a value inside it, or the table holding it."""
    return (
        err.key == key
        or err.key.startswith((key + ".", key + "["))
        or key.startswith(err.key + ".")
    )


def _named(spec: SweepSpec, err: ConfigError, key: str = "") -> HybridlabError | ConfigError:
    """The error with the sweep key it is about (``key``, or a swept key it names)."""
    keys = [key] if key else [p.key for p in spec.parameters if _refers_to(err, p.key)]
    return HybridlabError(f"{_where(spec, keys[0])}: {err}") if keys else err


_TRIES = 8
"""Members tried for a test that builds when the first (or central) values do not."""


def _check_keys(config: dict[str, Any], base_dir: Path, spec: SweepSpec) -> Any:
    """Build the test once with a value of every swept key, then once per key as a batch
    of two of its values; return the test built once.

    The first values that build are the central ones (:meth:`SweepSpec.centre`) or those
    of one of a few members spread over the sweep (a grid may start with a value the
    test refuses; that member is then recorded as refused, the sweep goes on). A key that
    does not exist, or whose values cannot differ between the members of one batch (a
    duration, a time step), is refused naming the sweep key.
    """
    from hybridlab.config import prepare

    def build(values: dict[str, Any]) -> Any:
        return prepare(with_values(config, values), base_dir)

    n, tries = spec.n_members, min(spec.n_members, _TRIES)
    members = sorted({round(i * (n - 1) / max(1, tries - 1)) for i in range(tries)})
    candidates = [spec.centre()] + [
        {k: v[0] for k, v in spec.values(m, m + 1).items()} for m in members
    ]
    first: ConfigError | None = None
    for working in candidates:
        try:
            test = build(working)
            break
        except ConfigError as err:
            first = first or err
    else:
        assert first is not None
        raise _named(spec, first) from None
    for p in spec.parameters:
        pair = [working[p.key]] * 2
        for other in [v for v in p.toml[:_TRIES] if v != working[p.key]]:
            try:
                build({**working, p.key: other})
            except ConfigError:
                continue
            pair[1] = other
            break
        try:
            build({**working, p.key: pair})
        except ConfigError as err:
            raise _named(spec, err, p.key) from None
    return test


def load_sweep(path: str | Path) -> SweepFile:
    """Read and check a test file with a ``[sweep]`` table.

    Each swept key is tried (:func:`_check_keys`), so that a key that does not exist,
    does not take such values or cannot differ between members is refused before
    anything runs.

    Raises
    ------
    DataFileError
        When the file is missing or not TOML.
    HybridlabError
        Naming the sweep key and what was expected.
    """
    from hybridlab.config import read_test_file

    path = Path(path)
    document, text, _ = read_test_file(path)
    if "sweep" not in document:
        raise ConfigError("sweep", "(missing)", "a [sweep] table with a grid or a montecarlo")
    config = {k: v for k, v in document.items() if k != "sweep"}
    spec = parse_sweep(document["sweep"])
    test = _check_keys(config, path.parent, spec)
    if test.method.batch > 1:
        raise ConfigError(
            "batch",
            test.method.batch,
            "one value per key in a sweep's test (list the values in [sweep])",
        )
    known = recorded_names(test.method)
    for name in spec.keep:
        if name not in known:
            raise ConfigError(
                "sweep.keep", name, "one of the recorded signals " + ", ".join(known)
            )
    if spec.criteria is not None:
        from hybridlab.analysis import criteria as criteria_sets

        if spec.criteria not in criteria_sets.names():
            raise ConfigError(
                "sweep.criteria", spec.criteria, "one of " + ", ".join(criteria_sets.names())
            )
    return SweepFile(path, text, config, spec, content_hash(document), test)


def resolved_text(sweep: SweepFile) -> str:
    """The test's resolved configuration (SI, first values) followed by its [sweep] table."""
    return sweep.test.config_text + "\n" + tomli_w.dumps({"sweep": sweep.spec.table})


@dataclass
class SweepRun:
    """What one call of :func:`run_sweep` did."""

    table: SweepTable
    plan: ChunkPlan
    ran: int
    """Chunks run by this call (the others were finished before)."""
    seconds: float
    """Wall time of the chunks run (s)."""
    member_ticks: float
    """Ticks run by this call, summed over the members."""


Progress = Callable[[int, int, float], None]
"""``progress(chunks_done, chunks_to_run, seconds_since_start)``."""


def prepare_plan(
    sweep: SweepFile,
    store: SweepStore,
    engine: Engine,
    *,
    memory: float = DEFAULT_MEMORY_MIB * 2**20,
    chunk: int | None = None,
    restart: bool = False,
) -> ChunkPlan:
    """Check the folder against the sweep and split the sweep: an earlier start of the
    same sweep keeps its chunk size (a different ``chunk`` needs ``restart``)."""
    earlier = store.check(sweep.digest, restart)
    if earlier is not None and chunk is not None and chunk != earlier:
        raise HybridlabError(
            f"--chunk {chunk}: {store.folder} was started with chunks of {earlier} members; "
            "add --restart to start again with another size"
        )
    test = sweep.test
    return plan_chunks(
        sweep.spec.n_members,
        test.method,
        test.n_steps,
        test.record_every,
        memory=memory,
        workers=engine.workers,
        keep=len(sweep.spec.keep),
        size=earlier or chunk,
    )


def run_sweep(
    sweep: SweepFile,
    store: SweepStore,
    engine: Engine,
    plan: ChunkPlan,
    progress: Progress | None = None,
) -> SweepRun:
    """Run the unfinished chunks of ``plan`` on ``engine``, write each one as it
    finishes, and join all into the table (:func:`~hybridlab.sweep.table.assemble`)."""
    spec = sweep.spec
    store.start(
        {
            "sha256": sweep.digest,
            "source": sweep.path.name,
            "members": plan.members,
            "chunk_size": plan.size,
            "chunks": plan.chunks,
        },
        sweep.text,
        resolved_text(sweep),
    )
    finished = store.finished()
    todo = [c for c in range(plan.chunks) if c not in finished]
    store.log(
        f"start: {plan.members} members in {plan.chunks} chunks of {plan.size}, "
        f"{len(finished)} finished before, {len(todo)} to run on {engine.name}"
    )
    tasks = ((c, sweep.task(*plan.bounds(c), engine.threads)) for c in todo)
    started = time.perf_counter()
    ticks = 0.0
    if progress is not None:
        progress(0, len(todo), 0.0)
    for done, (chunk, output) in enumerate(engine.run(tasks), start=1):
        start, stop = plan.bounds(chunk)
        columns = {"member": np.arange(start, stop), **spec.columns(start, stop)}
        store.write_chunk(chunk, columns, output)
        ticks += output.member_ticks
        store.log(
            f"ran chunk {chunk} (members {start}-{stop - 1}) in {output.seconds:.2f} s, "
            f"{output.member_ticks:.0f} member-ticks"
        )
        if progress is not None:
            progress(done, len(todo), time.perf_counter() - started)
    seconds = time.perf_counter() - started
    units = {p.key: p.unit for p in spec.parameters}
    meta = {"kind": spec.kind, "shape": list(spec.shape), "source": sweep.path.name}
    table = assemble(store, plan.chunks, [p.key for p in spec.parameters], units, meta)
    store.log(f"table: {len(table.frame)} rows")
    return SweepRun(table, plan, len(todo), seconds, ticks)
