"""``hybridlab sweep`` and ``hybridlab sweep-plot``: a test's ``[sweep]`` run to a table,
and its maps, scatter plots and histograms."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hybridlab.errors import HybridlabError
from hybridlab.outputs import check_figure_output, check_sweep_folder, run_inputs
from hybridlab.sweep.plan import DEFAULT_MEMORY_MIB

_MIB = 1 << 20


def _engine(args: argparse.Namespace) -> Any:
    from hybridlab.sweep.engines import DaskCluster, InProcess, Processes, local_cores

    if args.scheduler:
        if args.workers is not None:
            raise HybridlabError("--workers: only for the local engine, not with --scheduler")
        return DaskCluster(args.scheduler)
    workers = local_cores() if args.workers is None else args.workers
    if workers < 1:
        raise HybridlabError(f"--workers {workers}: expected at least 1")
    return InProcess() if workers == 1 else Processes(workers)


def _size(n_bytes: float) -> str:
    return f"{n_bytes / _MIB:,.1f} MiB" if n_bytes < 1 << 30 else f"{n_bytes / 2**30:.2f} GiB"


class ChunkProgress:
    """Progress over chunks with an ETA: a rich bar on a terminal, else one line per
    tenth of the chunks on stderr."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.bar: Any = None
        self.task: Any = None
        self.shown = -1

    def __call__(self, done: int, total: int, seconds: float) -> None:
        if self.quiet or total == 0:
            return
        if sys.stderr.isatty():
            if self.bar is None:
                from rich.console import Console
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeRemainingColumn,
                )

                self.bar = Progress(
                    TextColumn("chunks"),
                    BarColumn(),
                    MofNCompleteColumn(),
                    TextColumn("ETA"),
                    TimeRemainingColumn(),
                    console=Console(file=sys.stderr),
                    transient=True,
                )
                self.task = self.bar.add_task("sweep", total=total)
                self.bar.start()
            self.bar.update(self.task, completed=done)
            return
        tenth = done * 10 // total
        if done and tenth > self.shown:
            self.shown = tenth
            eta = seconds / done * (total - done)
            print(
                f"  {done}/{total} chunks, {seconds:.1f} s, ETA {eta:.0f} s",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def cmd_sweep(args: argparse.Namespace) -> int:
    if args.memory <= 0:
        raise HybridlabError(f"--memory {args.memory}: expected a positive size in MiB")
    out = Path(args.output) if args.output else Path("out") / Path(args.file).stem
    check_sweep_folder(out, inputs=run_inputs(args.file))
    from hybridlab.sweep.runner import load_sweep, prepare_plan, run_sweep
    from hybridlab.sweep.store import SweepStore

    store = SweepStore(out)
    sweep = load_sweep(args.file)
    for warning in sweep.test.warnings:
        print(f"hybridlab: warning: {warning}", file=sys.stderr)
    spec, m = sweep.spec, sweep.test.method
    engine = _engine(args)
    try:
        plan = prepare_plan(
            sweep,
            store,
            engine,
            memory=args.memory * _MIB,
            chunk=args.chunk,
            restart=args.restart,
        )
        shape = " × ".join(str(n) for n in spec.shape)
        print(
            f"{args.file}: {spec.kind} {shape} = {plan.members:,} members of the {m.title} "
            f"({sweep.test.n_steps:,} ticks of {m.dt * 1e3:g} ms each)"
        )
        at_once = min(engine.workers, plan.chunks) * plan.chunk_bytes
        print(
            f"  each member records {plan.signals} signals × {plan.samples:,} samples; "
            f"{plan.chunks} chunk{'s' if plan.chunks > 1 else ''} of {plan.size} "
            f"member{'s' if plan.size > 1 else ''}, about {_size(plan.chunk_bytes)} "
            f"each; {engine.name}: about {_size(at_once)} at once",
            flush=True,
        )
        progress = ChunkProgress(args.quiet)
        try:
            run = run_sweep(sweep, store, engine, plan, progress)
        finally:
            progress.close()
    finally:
        engine.close()
    frame = run.table.frame
    counts = frame["status"].value_counts()
    status = ", ".join(f"{n:,} {name}" for name, n in counts.items())
    before = plan.chunks - run.ran
    rate = run.member_ticks / run.seconds if run.seconds > 0 else 0.0
    print(
        f"  ran {run.ran} chunks in {run.seconds:.2f} s ({rate:,.0f} member-ticks/s)"
        + (f"; {before} finished before" if before else "")
    )
    print(f"  members: {status}")
    written = ["table.parquet", "table.csv"] + (["histories.h5"] if spec.keep else [])
    print(f"  wrote {', '.join(str(out / name) for name in written)}")
    _catalogue_sweep(args, sweep, out / "table.parquet", plan.members, counts)
    return 0


def _catalogue_sweep(
    args: argparse.Namespace, sweep: Any, table: Path, members: int, counts: Any
) -> None:
    """Register the sweep in the run catalogue (its member table is its result)."""
    from hybridlab.catalogue import catalogue_entry
    from hybridlab.catalogue.entry import Entry

    failed = {str(k): int(n) for k, n in counts.items() if str(k) != "completed"}
    stop = "completed" if not failed else ", ".join(f"{n} {k}" for k, n in failed.items())
    m = sweep.test.method
    line = catalogue_entry(
        lambda: Entry.of_sweep(
            table,
            Path(args.file),
            m.name,
            sweep.test.config_text,
            members,
            sweep.test.n_steps * m.dt,
            stop[:64],
        )
    )
    if line:
        print(line, file=sys.stderr if line.startswith("hybridlab:") else sys.stdout)


def _figure_path(args: argparse.Namespace) -> Path:
    """The PNG file of ``sweep-plot``: ``-o``, or a name in FOLDER/figures by the kind."""
    if args.output:
        return Path(args.output)
    figures = Path(args.folder) / "figures"
    if args.hist:
        return figures / f"hist_{args.hist}.png"
    if args.x is None or args.y is None:
        raise HybridlabError("expected --x and --y (with --z or --scatter), or --hist COLUMN")
    if args.scatter:
        return figures / f"scatter_{args.y}_{args.x}.png"
    if args.z is None:
        raise HybridlabError("--z: expected the column of the map (or --scatter)")
    return figures / f"map_{args.z}.png"


def cmd_sweep_plot(args: argparse.Namespace) -> int:
    path = _figure_path(args)
    check_figure_output(path, force=args.force)
    from hybridlab.sweep import maps
    from hybridlab.sweep.table import load_table

    table = load_table(args.folder)
    if args.hist:
        fig, stats = maps.histogram_figure(table, args.hist, bins=args.bins)
        unit = table.units.get(args.hist, "")
        print(
            f"{args.hist}: mean {stats.mean:.6g} {unit}, standard deviation {stats.std:.6g} "
            f"{unit} over {stats.count:,} of {stats.members:,} members"
        )
    elif args.scatter:
        fig = maps.scatter_figure(table, args.x, args.y, args.z)
    else:
        fig = maps.map_figure(table, args.x, args.y, args.z)
    print(f"wrote {maps.save(fig, path)}")
    return 0


def register(sub: Any) -> None:
    """Add ``sweep`` and ``sweep-plot`` to the ``hybridlab`` command."""
    p = sub.add_parser(
        "sweep", help="run the grid or Monte Carlo of a test's [sweep] table to a table"
    )
    p.add_argument("file", help="test file (TOML) with a [sweep] table")
    p.add_argument(
        "-o",
        "--output",
        help="folder of the sweep: chunks, table.parquet, table.csv "
        "(default: out/<name of FILE>); rerunning continues a sweep stopped before its end",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chunks on the workers of this Dask scheduler, e.g. tcp://127.0.0.1:8786",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local processes, one chunk and one core each (default: the cores available; "
        "1 runs here with the batch's members over the cores)",
    )
    p.add_argument(
        "--memory",
        type=float,
        default=float(DEFAULT_MEMORY_MIB),
        metavar="MIB",
        help="memory one worker's chunk may use (MiB); sets the chunk size",
    )
    p.add_argument(
        "--chunk",
        type=int,
        metavar="B",
        help="members per chunk instead of the size that fits --memory",
    )
    p.add_argument(
        "--restart",
        action="store_true",
        help="discard the results in the folder (needed when the test file changed)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress report")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser(
        "sweep-plot", help="map, scatter plot or histogram of a sweep's table (PNG)"
    )
    p.add_argument("folder", help="folder of a finished sweep")
    p.add_argument("--x", metavar="COLUMN", help="column along x (a swept key or an index)")
    p.add_argument("--y", metavar="COLUMN", help="column along y")
    p.add_argument(
        "--z", metavar="COLUMN", help="column of the map's colour (with --scatter: optional)"
    )
    p.add_argument(
        "--scatter", action="store_true", help="scatter plot of --y against --x, not a map"
    )
    p.add_argument("--hist", metavar="COLUMN", help="histogram of a column with its mean and std")
    p.add_argument("--bins", type=int, default=40, help="bins of the histogram")
    p.add_argument(
        "-o",
        "--output",
        help="PNG file (default: FOLDER/figures/map_<z>.png, scatter_<y>_<x>.png or "
        "hist_<column>.png)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing figure (never a file that is not a PNG image)",
    )
    p.set_defaults(func=cmd_sweep_plot)
