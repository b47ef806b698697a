"""``hybridlab run FILE``: run a test described by a TOML file.

Checks the result file for writing, builds the test (:func:`hybridlab.config.load_test`),
estimates the demand on the transfer system's limits, then runs it on the virtual clock
(:func:`hybridlab.engine.executor.run_virtual`, with a progress bar on a terminal) or paced
by the wall clock (:func:`hybridlab.engine.realtime.run_realtime`, ``--realtime``; against
an emulated controller with ``--emulate``); saves the result, registers it in the run
catalogue and prints a summary. The exit statuses are those of :mod:`hybridlab.cli`.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.engine.executor import (
    EXIT_FAULT,
    exit_status,
    run_virtual,
    stop_cause,
)
from hybridlab.engine.result import Result
from hybridlab.engine.timing_verdict import (
    EXIT_OVERRUNS,
    TimingCriterion,
    TimingVerdict,
    judge_timing,
)
from hybridlab.errors import HybridlabError, io_reason
from hybridlab.outputs import check_result_output, run_inputs


def register(sub: Any) -> None:
    """Add ``hybridlab run``."""
    p = sub.add_parser("run", help="run a test described by a TOML file")
    p.add_argument("file", help="test file (TOML)")
    p.add_argument(
        "-o",
        "--output",
        help="result file (HDF5), checked for writing before the run starts "
        "(default: out/<name of FILE>.h5)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing result file (never an input of the run, nor a file that "
        "is not a hybridlab result)",
    )
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bar (one is shown on stderr only when it is a terminal and the run "
        "is estimated to take over 3 s)",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="pace the loop by the wall clock at the test's own rate 1/dt",
    )
    p.add_argument(
        "--emulate",
        action="store_true",
        help="a udp_frames test against an emulator of its controller around its virtual rig "
        "(hybridlab lab emulate), on the virtual clock unless --realtime",
    )
    p.add_argument(
        "--dt", metavar="TIME", help="sample time with its unit, e.g. '0.25 ms' (replaces run.dt)"
    )
    p.add_argument(
        "--duration",
        metavar="TIME",
        help="length of the run with its unit, e.g. '2 s' (replaces run.duration: the "
        "excitation is cut, or padded with zeros)",
    )
    p.add_argument(
        "--overrun",
        choices=("log", "abort"),
        default="log",
        help="real time: count ticks that end after the next deadline, or ramp down and stop",
    )
    p.add_argument(
        "--max-overruns",
        type=int,
        default=10,
        metavar="N",
        help="real time, --overrun abort: consecutive overruns that stop the test",
    )
    p.add_argument(
        "--max-overrun-fraction",
        metavar="FRACTION",
        help="real time: the largest share of ticks that may overrun for the run to keep "
        "real time, e.g. '0.1 %%' or 0.001 (default: 0.1 %%)",
    )
    p.add_argument(
        "--max-overrun-length",
        metavar="LENGTH",
        help="real time: the longest overrun (how far a tick ends after the next deadline) "
        "for the run to keep real time, in periods ('1 period') or as a time ('0.5 ms') "
        "(default: 1 period)",
    )
    p.add_argument(
        "--allow-overruns",
        action="store_true",
        help="real time: exit 0 although the run did not keep real time (the verdict is "
        "printed and stored either way; without this flag such a run exits with status 5)",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse the run (exit 2) when the pre-run capacity check estimates a demand over "
        "a limit of the transfer system; without it that is a warning",
    )
    p.add_argument(
        "--monitor",
        nargs="?",
        const="0",
        metavar="[HOST:]PORT",
        help="real time: serve the live monitor page on loopback (any free port unless "
        "PORT is given; HOST:PORT serves another interface); its stop button needs the "
        "token printed here (docs/monitor.md)",
    )
    p.add_argument("--cpu", type=int, metavar="N", help="real time: pin the loop to CPU N")
    p.add_argument(
        "--rt-priority",
        type=int,
        metavar="P",
        help="real time: ask for SCHED_FIFO at priority P (1-99) when the OS permits",
    )
    p.set_defaults(func=cmd_run)


def _megabytes(n_bytes: float) -> str:
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n_bytes >= size:
            return f"{n_bytes / size:.1f} {unit}"
    return f"{n_bytes:.0f} B"


def recording_bytes(method: Any, n_steps: int, record_every: int = 1) -> tuple[int, int, int]:
    """``(signals, samples, bytes)`` of the recording of a run: signals × B × samples × 8 B.

    The signals are the method's outputs, the side's truth channels and its sensed channels
    (what :func:`hybridlab.engine.loop.prepare_run` allocates); the samples are
    ``ceil(n_steps / record_every)``.
    """
    side = method.side
    signals = len(method.output_channels) + len(side.truth_channels) + len(side.sensed)
    samples = -(-n_steps // record_every)
    return signals, samples, signals * method.batch * samples * 8


class RunProgress:
    """Progress callback of :func:`~hybridlab.engine.executor.run_virtual`: a rich bar.

    After the first chunk of ticks the run's duration is estimated from the time since
    :meth:`start`; a bar (ticks/s, time left) is shown only when that estimate exceeds
    ``min_seconds`` and the console is a terminal. :meth:`close` removes it.
    """

    def __init__(
        self,
        console: Any = None,
        *,
        min_seconds: float = 3.0,
        batch: int = 1,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.console = console
        self.min_seconds = min_seconds
        self.batch = batch
        self.clock = clock
        self.started = clock()
        self.estimate: float | None = None
        self.bar: Any = None
        self.task: Any = None

    def start(self) -> None:
        """Mark the start of the run (the first chunk is timed from here)."""
        self.started = self.clock()

    def __call__(self, k: int, n: int) -> None:
        if self.estimate is None:
            elapsed = self.clock() - self.started
            self.estimate = elapsed * n / max(k, 1)
            if self.estimate > self.min_seconds and k < n and self._terminal():
                self._open(k, n)
            return
        if self.bar is not None:
            self.bar.update(self.task, completed=k)
            speed = self.bar.tasks[0].speed
            rate = f"{speed * self.batch:,.0f} ticks/s" if speed else ""
            self.bar.update(self.task, rate=rate, refresh=True)

    def _terminal(self) -> bool:
        return self.console is not None and bool(self.console.is_terminal)

    def _open(self, k: int, n: int) -> None:
        from rich.progress import (
            BarColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeRemainingColumn,
        )

        members = f" {self.batch} members" if self.batch > 1 else ""
        self.bar = Progress(
            TextColumn(f"running{members}"),
            BarColumn(),
            TaskProgressColumn(),
            TextColumn("{task.fields[rate]}"),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=self.console,
            transient=True,
            get_time=self.clock,
        )
        self.task = self.bar.add_task("run", total=n, completed=k, rate="")
        self.bar.start()

    def close(self) -> None:
        """Stop and remove the bar, if one was shown."""
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


def _peaks(result: Result, summary: Sequence[tuple[str, float, str]]) -> list[np.ndarray]:
    """Per summary signal, the peak ``|value|`` of each member in display units (NaN: none)."""
    peaks = []
    for name, scale, _unit in summary:
        values = np.abs(np.asarray(result[name])) if name in result.signals else None
        if values is None or not values.size or np.all(np.isnan(values)):
            peaks.append(np.full(result.batch, np.nan))
            continue
        with np.errstate(invalid="ignore"):
            member = np.array([np.nanmax(v) if np.any(np.isfinite(v)) else np.nan for v in values])
        peaks.append(member * scale)
    return peaks


_MEMBER_LINES = 10
"""Members of a batch listed one per line in the run summary (then "…")."""


def _print_run_summary(args: argparse.Namespace, test: Any, result: Result, out: Path) -> None:
    m = test.method
    wall = result.timing["wall_time"]
    every = int(result.timing.get("record_every", 1))
    duration = (result.n_steps - 1) * result.dt if result.n_steps else 0.0
    sampling = f"at dt = {result.dt * 1e3:g} ms"
    if every > 1:
        sampling = f"every {result.dt * 1e3:g} ms"
    ticks_of = f"; run.dt = {m.dt * 1e3:g} ms" if every > 1 else ""
    print(
        f"{args.file}: {m.title}, {result.n_steps} samples {sampling} "
        f"({duration:.2f} s{ticks_of}), batch {result.batch}"
    )
    ticks = result.timing["member_ticks"]
    rate = f"{ticks / max(wall, 1e-9):,.0f} ticks/s"
    if result.batch > 1:
        rate += f" over the {result.batch} members"
    print(f"  ran in {wall:.2f} s ({rate})")
    peaks = _peaks(result, m.summary)
    shown = [i for i, p in enumerate(peaks) if np.any(np.isfinite(p))]

    def text(values: Sequence[float]) -> str:
        return ", ".join(
            f"{m.summary[i][0].replace('_', ' ')} {values[i]:.3f} {m.summary[i][2]}" for i in shown
        )

    if result.batch == 1:
        print("  peaks: " + text([float(p[0]) for p in peaks]))
    else:
        with np.errstate(invalid="ignore"):
            largest = [float(np.nanmax(p)) if np.any(np.isfinite(p)) else np.nan for p in peaks]
        print(f"  peaks (largest over the {result.batch} members): " + text(largest))
        for b in range(min(result.batch, _MEMBER_LINES)):
            print(f"    member {b}: " + text([float(p[b]) for p in peaks]))
        if result.batch > _MEMBER_LINES:
            print(f"    … ({result.batch - _MEMBER_LINES} more members)")
    _print_limit_use(result)
    for e in result.events:
        print(f"  event at {e.time:.3f} s: {e.kind}: {e.message}")
    print(f"  wrote {out}")


def _print_limit_use(result: Result) -> None:
    """The peaks of the limited channels as a share of their limits (largest member)."""
    use = result.attributes.get("limit_use") or {}
    parts = []
    for name, u in use.items():  # type: ignore[union-attr]
        share = [p / lim for p, lim in zip(u["peak"], u["limit"], strict=True) if p is not None]
        if not share:
            continue
        b = int(np.argmax(share))
        scale, unit = u["display_scale"], u["display_unit"]
        parts.append(
            f"{name.replace('_', ' ')} {u['peak'][b] * scale:.3g} {unit} = "
            f"{100 * share[b]:.0f} % of {u['limit'][b] * scale:g} {unit}"
        )
    if parts:
        print("  peaks against limits: " + ", ".join(parts))
    fit = result.attributes.get("capacity")
    if fit:
        print(f"  capacity (estimated before the run): {fit['text']}")  # type: ignore[index]


def _check_capacity(args: argparse.Namespace, test: Any) -> dict[str, object]:
    """Estimate the demand on the transfer system's limits before the run: one warning line
    per limit exceeded (with ``--strict`` an error, exit 2); returns what the summary shows
    and the result keeps (``{}`` without a capacity model)."""
    from hybridlab.analysis.capacity import capacity_check

    demands = capacity_check(test.method)
    if not demands:
        return {}
    d = min(demands, key=lambda d: d.level_at_limit)
    fits = (
        f"fits up to {d.level_at_limit * 100:.2f} gal ({d.limit.replace('_', ' ')} "
        f"binding), a margin of {100 * d.margin:.0f} %"
        if np.isfinite(d.level_at_limit)
        else "fits with every demand below its limit up to twice the level"
    )
    kept: dict[str, object] = {
        "level": d.level,
        "level_that_fits": d.level_at_limit if np.isfinite(d.level_at_limit) else None,
        "binding": d.limit,
        "peak": {x.limit: x.peak for x in demands},
        "text": f"the input level {d.level * 100:.2f} gal {fits}",
    }
    over = [d for d in demands if d.exceeded]
    if not over:
        return kept
    kept["text"] = (
        f"the input level {d.level * 100:.2f} gal is above the {d.level_at_limit * 100:.2f} "
        f"gal that fits ({d.limit.replace('_', ' ')} binding)"
    )
    fit = min(d.level_at_limit for d in demands)
    for d in over:
        message = (
            f"{args.file}: the estimated {d.limit.replace('_', ' ')} demand "
            f"{d.peak * d.display_scale:.3g} {d.display_unit} exceeds its limit "
            f"{d.value * d.display_scale:g} {d.display_unit} at the input level "
            f"{d.level * 100:.2f} gal; the level that fits is {fit * 100:.2f} gal"
        )
        if args.strict:
            raise HybridlabError(message + " (--strict)")
        print(f"hybridlab: warning: {message}", file=sys.stderr)
    return kept


def cmd_run(args: argparse.Namespace) -> int:
    if not args.emulate:
        return _cmd_run(args, {})
    from hybridlab.net.controller_emulator import Emulated

    with Emulated(args.file) as lab:
        return _cmd_run(args, {"lab": lab})


def _cmd_run(args: argparse.Namespace, overrides: dict[str, dict[str, Any]]) -> int:
    out = Path(args.output) if args.output else Path("out") / (Path(args.file).stem + ".h5")
    check_result_output(out, inputs=run_inputs(args.file), force=args.force)
    args.timing_criterion = TimingCriterion.parse(
        args.max_overrun_fraction, args.max_overrun_length
    )
    if args.monitor is not None and not args.realtime:
        raise HybridlabError("--monitor: the live monitor watches a --realtime run")
    if args.realtime or args.emulate:
        from hybridlab.engine.realtime import check_realtime_options

        check_realtime_options(args.overrun, args.max_overruns, args.cpu, args.rt_priority)
    run = {k: v for k, v in (("dt", args.dt), ("duration", args.duration)) if v is not None}
    from hybridlab.config import load_test

    test = load_test(args.file, overrides | ({"run": run} if run else {}))
    for warning in test.warnings:
        print(f"hybridlab: warning: {warning}", file=sys.stderr)
    capacity = _check_capacity(args, test)
    n = test.n_steps
    m = test.method
    signals, samples, size = recording_bytes(m, n, test.record_every)
    print(
        f"{args.file}: recording {signals} signals × {m.batch} member"
        f"{'s' if m.batch > 1 else ''} × {samples:,} samples × 8 B = {_megabytes(size)}",
        flush=True,
    )
    if args.realtime or args.emulate:
        args.stream_to = out
        result = _run_realtime(args, test)
    else:
        progress = None
        if not args.quiet and sys.stderr.isatty():
            from rich.console import Console

            progress = RunProgress(Console(file=sys.stderr), batch=m.batch)
        try:
            if progress is not None:
                progress.start()
            result = run_virtual(
                m,
                n,
                config=test.config_text,
                progress=progress,
                record_every=test.record_every,
                ready=lambda: print(
                    f"  virtual clock: {n:,} ticks of {m.dt * 1e3:g} ms, as fast as the CPU goes",
                    flush=True,
                ),
            )
        finally:
            if progress is not None:
                progress.close()
    from hybridlab.analysis.capacity import limit_use
    from hybridlab.engine.loop import member_limits

    result.attributes["limit_use"] = limit_use(result, member_limits(m))
    if capacity:
        result.attributes["capacity"] = capacity
    if not _save_result(result, out):
        return EXIT_FAULT
    _print_run_summary(args, test, result, out)
    _catalogue_line(out, result, Path(args.file))
    verdict = TimingVerdict.from_timing(result.timing)
    if verdict is not None:
        print("  " + verdict.line())
    status = exit_status(result)
    if status:
        print(
            f"hybridlab: run stopped by {stop_cause(result)} after {result.n_steps} "
            f"samples; every sample up to it is in {out}",
            file=sys.stderr,
        )
        return status
    if verdict is not None and not verdict.kept and not args.allow_overruns:
        print(
            f"hybridlab: the run did not keep real time; every sample is in {out} "
            "(--allow-overruns accepts such a run)",
            file=sys.stderr,
        )
        return EXIT_OVERRUNS
    return 0


def _save_result(result: Result, out: Path) -> bool:
    """Write ``result`` to ``out``; when the disk refuses, one line saying what is left
    (the streamed recording of a real-time run, which opens with a ``cut_short`` note)."""
    try:
        result.save(out)
    except OSError as err:
        left = (
            f"the samples streamed during the run remain in {out}"
            if out.is_file()
            else "no result file was written"
        )
        stop = stop_cause(result)
        print(
            f"hybridlab: error: cannot write {out} ({io_reason(err)})"
            + (f" after a run stopped by {stop}" if stop else "")
            + f"; {left}",
            file=sys.stderr,
        )
        return False
    return True


def _catalogue_line(out: Path, result: Result, test_file: Path) -> None:
    """Register the saved run in the run catalogue and say so (a warning on failure)."""
    from hybridlab.catalogue import catalogue_run

    line = catalogue_run(out, result, test_file)
    if line:
        print(line, file=sys.stderr if line.startswith("hybridlab:") else sys.stdout)


def _run_realtime(args: argparse.Namespace, test: Any) -> Any:
    """The test paced at its own rate; a live status line on a terminal; the timing."""
    from hybridlab.engine.realtime import run_realtime

    m = test.method
    live = not args.quiet and sys.stderr.isatty()

    def monitor(
        k: int, n: int, lateness: float, overruns: int, margin: tuple[str, float] | None
    ) -> None:
        closest = f"   {margin[0]} at {100 * margin[1]:5.1f} % of its limit" if margin else ""
        print(
            f"\r  {k * m.dt:8.2f} s of {n * m.dt:.2f} s   lateness {lateness * 1e6:7.1f} µs   "
            f"overruns {overruns}{closest}",
            end="",
            file=sys.stderr,
            flush=True,
        )

    browser = None
    if args.monitor is not None:
        from hybridlab.monitor.process import LiveMonitor, parse_address

        browser = LiveMonitor(*parse_address(args.monitor), title=Path(args.file).name)

    def ready() -> None:  # compiled, connected, recording: the clock starts now
        if browser is not None:
            print(f"  monitor: {browser.url}  stop token: {browser.token}", flush=True)
        clock = "real time" if args.realtime else "the virtual clock (an emulated controller)"
        print(f"  {clock} at {1 / m.dt:g} Hz (dt = {m.dt * 1e3:g} ms)", flush=True)

    result = run_realtime(
        m,
        test.n_steps,
        config=test.config_text,
        record_every=test.record_every,
        overrun=args.overrun,
        max_overruns=args.max_overruns,
        affinity=args.cpu,
        realtime_priority=args.rt_priority,
        monitor=monitor if live else None,
        ready=ready,
        stream_to=args.stream_to,
        live=browser,
        paced=args.realtime,
    )
    if live:
        print(file=sys.stderr)
    t = result.timing
    if "lateness_p50" in t:
        print(
            "  timing: lateness p50 {:.1f} µs, p99 {:.1f} µs, p99.9 {:.1f} µs, max {:.1f} µs; "
            "compute p50 {:.1f} µs, p99 {:.1f} µs; {:.0f} overruns".format(
                *(t[k] * 1e6 for k in ("lateness_p50", "lateness_p99", "lateness_p999")),
                t["lateness_max"] * 1e6,
                t["compute_p50"] * 1e6,
                t["compute_p99"] * 1e6,
                t["overruns"],
            )
        )
    if "exchange_p50" in t:
        print(
            f"  exchange with the physical side: p50 {t['exchange_p50'] * 1e6:.1f} µs, "
            f"p99 {t['exchange_p99'] * 1e6:.1f} µs"
        )
    if "round_trip_p50" in t:
        print(
            f"  network: round trip p50 {t['round_trip_p50'] * 1e6:.1f} µs, "
            f"p99 {t['round_trip_p99'] * 1e6:.1f} µs, max {t['round_trip_max'] * 1e6:.1f} µs; "
            f"{t['frames_lost']:.0f} frames lost, {t['frames_dropped']:.0f} dropped"
        )
    for key, label in (("affinity_granted", "CPU affinity"), ("realtime_granted", "SCHED_FIFO")):
        if key in t:
            print(f"  {label}: {'granted' if t[key] else 'not granted by the OS'}")
    timing_check = getattr(m, "timing_check", None)  # a method whose design assumes dt
    if timing_check is not None and "lateness" in result.tick_timing:
        print("  " + timing_check(result.tick_timing["lateness"], result.tick_timing["compute"]))
    if not args.realtime:  # the virtual clock of --emulate: no deadlines to judge
        return result
    lateness, compute = result.tick_timing["lateness"], result.tick_timing["compute"]
    result.timing |= judge_timing(lateness, compute, m.dt, args.timing_criterion).timing()
    return result
