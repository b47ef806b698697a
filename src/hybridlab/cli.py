"""The ``hybridlab`` command.

Sub-commands: ``run``, ``indices``, ``plot``, ``report``, ``frf``, ``feasibility``,
``stability``, ``tune`` (``hybridlab COMMAND --help`` for each).
A user mistake prints one line ``hybridlab: error: …`` and exits with status 2; a run stopped
by a safety-limit trip or a lost link keeps its result file and exits with status 3, one
stopped by a numerical instability with status 4, a real-time run that did not keep real
time with status 5 (:mod:`hybridlab.engine.timing_verdict`; ``--allow-overruns`` accepts
it), one stopped by a failure of the run itself (an exception in the real-time loop, the
recording) with status 6, by Ctrl-C with 130. No command writes over an input, over a file
that is not its own kind of output, or, without ``--force``, over an earlier output
(:mod:`hybridlab.outputs`). When the reader of the output goes away
(``hybridlab indices OUT.h5 | head -1``) the command stops quietly with status 141, the
status of a program ended by SIGPIPE (128 + 13), as ``cat`` or ``grep`` would.

Only light modules are imported here; the test builder and the compiled parts are imported
by the commands that need them, so that a mistake on the command line (an unwritable
``-o``) is reported at once.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hybridlab import __version__
from hybridlab.analysis.indices import relative_errors
from hybridlab.commands import EXTENSIONS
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
from hybridlab.outputs import check_folder_output, check_result_output, run_inputs

if TYPE_CHECKING:
    from hybridlab.control.pid import PIDGains

EXIT_USAGE = 2
EXIT_BROKEN_PIPE = 141
"""Exit status when stdout is closed by its reader (128 + SIGPIPE, as a shell reports it)."""


def load_test(path: str | Path, overrides: dict | None = None) -> Any:
    """:func:`hybridlab.config.load_test`, imported on first use (it imports every part)."""
    from hybridlab.config import load_test as load

    return load(path, overrides)


def _megabytes(n_bytes: float) -> str:
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n_bytes >= size:
            return f"{n_bytes / size:.1f} {unit}"
    return f"{n_bytes:.0f} B"


def recording_bytes(method: Any, n_steps: int, record_every: int = 1) -> tuple[int, int, int]:
    """``(signals, samples, bytes)`` of the recording of a run: signals × B × samples × 8 B.

    The signals are the method's outputs, the side's truth channels and its sensed channels
    (what :func:`hybridlab.engine.executor.prepare_run` allocates); the samples are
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
    run = {k: v for k, v in (("dt", args.dt), ("duration", args.duration)) if v is not None}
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
                m, n, config=test.config_text, progress=progress, record_every=test.record_every
            )
        finally:
            if progress is not None:
                progress.close()
    from hybridlab.analysis.capacity import limit_use
    from hybridlab.engine.executor import member_limits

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


def _scalar_or_list(values: np.ndarray) -> float | list[float | None] | None:
    """JSON value(s) of an index; a non-finite value (not defined) is ``null``."""
    arr = np.asarray(values, dtype=float)
    out = [float(v) if np.isfinite(v) else None for v in arr.reshape(-1)]
    return out[0] if arr.size == 1 else out


def _list_criteria(sets: Sequence[tuple[str, str, tuple[str, ...]]]) -> int:
    """Print every criteria set with the test methods it is the default of."""
    width = max(len(name) for name, _, _ in sets)
    print(f"{'set':<{width}}  {'default for':<28}  title")
    for name, title, families in sets:
        print(f"{name:<{width}}  {', '.join(families) or '—':<28}  {title}")
    return 0


def cmd_indices(args: argparse.Namespace) -> int:
    from hybridlab.analysis import criteria as criteria_sets

    if args.criteria == "list":
        return _list_criteria(criteria_sets.listing())
    if args.result is None:
        raise HybridlabError("indices: expected a result file (HDF5), or --criteria list")
    result = Result.load(args.result)
    criteria = criteria_sets.get(args.criteria, result)
    units, descriptions = criteria.units, criteria.descriptions
    values = criteria_sets.evaluate(criteria, result)
    errors = {}
    if args.reference:
        twin = Result.load(args.reference)
        reference = criteria_sets.evaluate(criteria, twin)
        errors = relative_errors(values, reference)
        values.update(criteria_sets.evaluate_twin(criteria, result, twin))
    if args.json:

        def quantity(v: np.ndarray, unit: str) -> dict[str, object]:
            return {"value": _scalar_or_list(v), "unit": unit}

        out: dict[str, object] = {k: quantity(v, units[k]) for k, v in values.items()}
        if args.reference:
            out.update({f"reference_{k}": quantity(v, units[k]) for k, v in reference.items()})
            out.update({f"error_{k}": quantity(v, "%") for k, v in errors.items()})
        print(json.dumps(out, indent=2))
        return 0
    b = args.member
    if not 0 <= b < result.batch:
        raise HybridlabError(f"--member {b}: the result has batch members 0 to {result.batch - 1}")
    title = f"{criteria.title} of {args.result}"
    print(title + (f", batch member {b} of {result.batch}" if result.batch > 1 else ""))
    width = max(7, *(len(k) for k in values))
    header = f"{'index':<{width}} {'value':>11} {'unit':<7}"
    if args.reference:
        header += f" {'reference':>11} {'error %':>8}"
    print(header + "  description")
    for key, v in values.items():
        line = f"{key:<{width}} {float(v[b]):>11.4f} {units[key]:<7}"
        if args.reference:
            ref = reference.get(key)
            line += (
                f" {float(ref[min(b, ref.size - 1)]):>11.4f} {float(errors[key][b]):>8.2f}"
                if ref is not None
                else f" {'—':>11} {'—':>8}"
            )
        print(line + f"  {descriptions[key]}")
    if args.reference:
        mean = float(np.mean([errors[k][b] for k in errors]))
        print(f"mean error {mean:.2f} %")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    check_folder_output(out, writes="figures", force=args.force)
    from hybridlab.report.figures import write_figures

    result = Result.load(args.result)
    reference = Result.load(args.reference) if args.reference else None
    figures = write_figures(result, out, args.member, reference)
    for path in figures:
        print(f"wrote {path}")
    for note in figures.notes:
        print(f"note: {note}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    check_folder_output(out, writes="report", force=args.force)
    from hybridlab.report.html import write_report

    result = Result.load(args.result)
    reference = Result.load(args.reference) if args.reference else None
    page = write_report(
        result,
        out,
        source=Path(args.result),
        reference=reference,
        reference_path=Path(args.reference) if args.reference else None,
        member=args.member,
    )
    print(f"wrote {page}")
    return 0


def _frequencies(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise HybridlabError(
            f"--frequencies {text!r}: expected comma-separated numbers in Hz, e.g. 0.5,1,2,5"
        ) from None
    if values.size == 0 or np.any(values <= 0):
        raise HybridlabError(f"--frequencies {text!r}: expected positive frequencies in Hz")
    return values


def _fit_orders(text: str) -> tuple[int, int]:
    try:
        num, den = (int(v) for v in text.split("/"))
    except ValueError:
        raise HybridlabError(f"--fit {text!r}: expected NUM/DEN orders, e.g. 4/4") from None
    if num < 0 or den < 1:
        raise HybridlabError(f"--fit {text!r}: expected orders NUM >= 0 and DEN >= 1")
    return num, den


def cmd_frf(args: argparse.Namespace) -> int:
    from hybridlab.identify import estimate_frf, fit_transfer_function
    from hybridlab.report.figures import (
        analytic_overlay,
        excited_band,
        parse_band,
        ratio_unit,
    )

    result = Result.load(args.result)
    x, y = result[args.input][args.member], result[args.output][args.member]
    freqs = _frequencies(args.frequencies)
    if not 0.0 <= args.min_coherence <= 1.0:
        raise HybridlabError(f"--min-coherence {args.min_coherence}: expected 0 to 1")
    nperseg = args.nperseg or min(x.size, max(256, round(10.0 / result.dt)))
    frf = estimate_frf(x, y, result.dt, nperseg=nperseg)
    if np.any(freqs < frf.frequency[0]) or np.any(freqs > frf.frequency[-1]):
        raise HybridlabError(
            f"--frequencies: the estimate covers {frf.frequency[0]:.3g} to "
            f"{frf.frequency[-1]:.3g} Hz"
        )
    if args.band:
        band = parse_band(args.band)
        band_source = "set with --band"
        if band[1] < frf.frequency[0] or band[0] > frf.frequency[-1]:
            raise HybridlabError(
                f"--band {args.band}: the estimate covers {frf.frequency[0]:.3g} to "
                f"{frf.frequency[-1]:.3g} Hz"
            )
    else:
        band = excited_band(x, result.dt)
        band_source = "input PSD within 20 dB of its peak"
    unit = ratio_unit(result.units.get(args.output, ""), result.units.get(args.input, ""))
    h = frf.at(freqs)
    mag = 20 * np.log10(np.abs(h))
    phase = np.degrees(frf.phase_at(freqs))
    coh = np.interp(freqs, frf.frequency, np.atleast_2d(frf.coherence)[0])
    analytic = analytic_overlay(result, args.input, args.output, args.member)
    if analytic is not None:
        ha = analytic.response(freqs)
        mag_a = 20 * np.log10(np.abs(ha))
        phase_a = np.degrees(np.angle(ha))
        phase_a += 360.0 * np.round((phase - phase_a) / 360.0)  # the estimate's branch
    fit = None
    if args.fit:
        n_num, n_den = _fit_orders(args.fit)
        fit = fit_transfer_function(frf, n_num, n_den, f_range=(args.fit_min, args.fit_max))
    if args.plot:
        from hybridlab.report.figures import plot_bode

        plot_bode(
            frf,
            Path(args.plot),
            args.input,
            args.output,
            fit=fit,
            input_unit=result.units.get(args.input, ""),
            output_unit=result.units.get(args.output, ""),
            band=band,
            band_source=band_source,
            min_coherence=args.min_coherence,
            analytic=analytic,
        )
    if args.json:
        out: dict[str, object] = {
            "input": args.input,
            "output": args.output,
            "ratio": f"{args.output} / {args.input}",
            "unit": unit,
            "band_hz": list(band),
            "frequency_hz": freqs.tolist(),
            "magnitude_db": mag.tolist(),
            "phase_deg": phase.tolist(),
            "coherence": coh.tolist(),
        }
        if analytic is not None:
            out["analytic"] = {
                "label": analytic.label,
                "magnitude_db": mag_a.tolist(),
                "phase_deg": phase_a.tolist(),
            }
        if fit is not None:
            out["fit"] = {
                "numerator": list(map(float, fit.num)),
                "denominator": list(map(float, fit.den)),
                "poles": [[float(p.real), float(p.imag)] for p in fit.poles],
            }
        print(json.dumps(out, indent=2))
        return 0
    ratio = f"{args.output} / {args.input}" + (f" ({unit})" if unit else "")
    print(f"FRF {ratio} of {args.result} (H1, {nperseg}-sample segments)")
    print(f"  band {band[0]:.3g} to {band[1]:.3g} Hz ({band_source})")
    gain_head = f"gain (dB of {unit})" if unit else "gain (dB)"
    header = f"{'f (Hz)':>8} {gain_head:>{max(10, len(gain_head))}} {'phase (deg)':>12}"
    header += f" {'coherence':>10}"
    if analytic is not None:
        header += f" {'H_io (dB)':>10} {'H_io (deg)':>11}"
    print(header)
    width = max(10, len(gain_head))
    for i, (f, g, p, c) in enumerate(zip(freqs, mag, phase, coh, strict=True)):
        mark = "" if c >= args.min_coherence else "  (low coherence)"
        line = f"{f:>8.3f} {g:>{width}.3f} {p:>12.2f} {c:>10.3f}"
        if analytic is not None:
            line += f" {mag_a[i]:>10.3f} {phase_a[i]:>11.2f}"
        print(line + mark)
    print(
        "gain (dB) = 20 log10 |output/input|"
        + (f", in dB of {unit}" if unit else "")
        + "; phase of the output against the input (negative: it lags)"
    )
    if analytic is not None:
        print(f"H_io: {analytic.label}")
    if fit is not None:
        print(f"fitted {len(fit.num) - 1}/{len(fit.den) - 1} transfer function, poles (rad/s):")
        for p in fit.poles:
            fn = abs(p) / (2 * np.pi)
            print(
                f"  {p.real:+.4g} {p.imag:+.4g}j   ({fn:.3f} Hz, damping {-p.real / abs(p):.3f})"
            )
    if args.plot:
        print(f"wrote {args.plot}")
    return 0


def cmd_feasibility(args: argparse.Namespace) -> int:
    from hybridlab.analysis.feasibility import DISPLAY, feasibility_sweep

    test = load_test(args.file)
    levels = np.linspace(args.min_level, args.max_level, args.levels) * 1e-2  # gal → m/s²
    feas = feasibility_sweep(test.method, levels)
    units = {name: (scale, unit) for name, (scale, unit, _) in DISPLAY.items()}
    if args.json:
        print(
            json.dumps(
                {
                    "max_level_gal": feas.max_level * 100,
                    "binding": feas.binding,
                    "level_at_limit_gal": {k: v * 100 for k, v in feas.level_at_limit.items()},
                    "levels_gal": (feas.levels * 100).tolist(),
                    "peaks_si": {k: v.tolist() for k, v in feas.peaks.items()},
                    "limits_si": {k: float(v) for k, v in feas.limits.items()},
                    "units": {
                        "max_level_gal": "gal",
                        "level_at_limit_gal": "gal",
                        "levels_gal": "gal",
                        "peaks_si": {k: DISPLAY[k][2] for k in feas.peaks},
                        "limits_si": {k: DISPLAY[k][2] for k in feas.limits},
                    },
                },
                indent=2,
            )
        )
        return 0
    print(f"Feasible input level of {args.file} (ideal lab, 000 Table 5.1 limits)")
    header = f"{'level (gal)':>12}" + "".join(
        f" {name.replace('_', ' ') + ' (' + units[name][1] + ')':>22}" for name in feas.peaks
    )
    print(header)
    for i, level in enumerate(feas.levels):
        row = f"{level * 100:>12.2f}"
        for name, values in feas.peaks.items():
            scale = units[name][0]
            mark = "*" if values[i] > feas.limits[name] else " "
            row += f" {values[i] * scale:>21.3f}{mark}"
        print(row)
    print(
        "limits: "
        + ", ".join(
            f"{n.replace('_', ' ')} {feas.limits[n] * units[n][0]:g} {units[n][1]}"
            for n in feas.limits
        )
        + "   (* = exceeded)"
    )
    for name, level in feas.level_at_limit.items():
        text = f"{level * 100:.2f} gal" if np.isfinite(level) else "not reached"
        print(f"  {name.replace('_', ' ')} reaches its limit at {text}")
    print(
        f"maximum input level {feas.max_level * 100:.2f} gal; binding constraint: "
        f"{feas.binding.replace('_', ' ')}"
    )
    return 0


_GAIN_SETS = ("table_5_2", "table_5_3_sdof", "table_5_3_jds")
_GAIN_NAMES = ("kg1", "kg2", "kp", "ki", "kd", "kdi")
GAIN_UNITS = {"kg1": "1", "kg2": "1", "kp": "V/kine", "ki": "V/cm", "kd": "V*s/kine"}
GAIN_UNITS |= {"kdi": "1/s"}
"""Units of the shaker gains (:mod:`hybridlab.control.pid`; ``"1"``: dimensionless)."""
_GAIN_HELP = {
    "kg1": ("the polarity gain K_g1", "dimensionless"),
    "kg2": ("the overall gain K_g2", "dimensionless"),
    "kp": ("the proportional gain K_p", "V/kine"),
    "ki": ("the integral gain K_i", "V/cm"),
    "kd": ("the derivative gain K_d", "V·s/kine"),
    "kdi": ("the stroke feedback gain K_di", "1/s"),
}
LOOP_UNITS = {
    "max_pole_modulus": "1",
    "gain_margin_db": "dB",
    "phase_crossover_hz": "Hz",
    "phase_margin_deg": "deg",
    "critical_kp": "V/kine",
    "h_io_1hz_db": "dB",
    "h_io_1hz_deg": "deg",
    "tracking_1hz_db": "dB",
    "tracking_1hz_deg": "deg",
}
"""Units of the fields of a loop summary (``stable`` is a flag and has none)."""


def _loop_summary(gains: PIDGains, dt: float) -> dict[str, float | bool]:
    from hybridlab.control import closed_loop_response, stability_report, tracking_response

    rep = stability_report(gains, dt)
    h = complex(closed_loop_response(np.array([1.0]), gains, dt)[0])
    tr = complex(tracking_response(np.array([1.0]), gains, dt)[0])
    return {
        "stable": bool(rep.stable),
        "max_pole_modulus": float(rep.max_pole_modulus),
        "gain_margin_db": float(rep.gain_margin_db),
        "phase_crossover_hz": float(rep.phase_crossover_hz),
        "phase_margin_deg": float(rep.phase_margin_deg),
        "critical_kp": float(rep.critical_kp),
        "h_io_1hz_db": 20 * float(np.log10(abs(h))),
        "h_io_1hz_deg": float(np.degrees(np.angle(h))),
        "tracking_1hz_db": 20 * float(np.log10(abs(tr))),
        "tracking_1hz_deg": float(np.degrees(np.angle(tr))),
    }


def _print_loop(name: str, gains: PIDGains, info: dict[str, float | bool]) -> None:
    g = gains
    print(
        f"{name}: Kg1 = {g.kg1:g}, Kg2 = {g.kg2:.4g}, Kp = {g.kp:.4g}, Ki = {g.ki:.4g}, "
        f"Kd = {g.kd:.4g}, Kdi = {g.kdi:.4g}"
    )
    print(
        f"  {'STABLE' if info['stable'] else 'UNSTABLE'}: largest closed-loop pole modulus "
        f"{info['max_pole_modulus']:.5f}; gain margin {info['gain_margin_db']:.2f} dB at "
        f"{info['phase_crossover_hz']:.2f} Hz; phase margin {info['phase_margin_deg']:.1f} deg"
    )
    print(f"  critical Kp (other gains fixed): {info['critical_kp']:.4g}")
    if not info["stable"] and name.startswith("table_5_3"):
        print(
            "  (the gains of 000 Table 5.3 were set on the facility; on the plain Eq. (4.7) "
            "model they are unstable — see docs/decisions.md, 'Table 5.3 gains')"
        )
    print(
        f"  at 1 Hz: command -> velocity {info['h_io_1hz_db']:.2f} dB, "
        f"{info['h_io_1hz_deg']:.1f} deg; pre-filtered command -> velocity "
        f"{info['tracking_1hz_db']:.2f} dB, {info['tracking_1hz_deg']:.1f} deg"
    )


def cmd_stability(args: argparse.Namespace) -> int:
    if args.file is not None:
        from hybridlab.commands.eft import cmd_eft_stability

        return cmd_eft_stability(args)
    from hybridlab.control.pid import PIDGains

    dt = args.dt * 1e-3
    if not dt > 0:
        raise HybridlabError(f"--dt {args.dt}: expected a positive sample time in ms")
    overrides = {n: getattr(args, n) for n in _GAIN_NAMES if getattr(args, n) is not None}
    if overrides and args.gains == "all":
        raise HybridlabError("gain overrides need one --gains set to start from, e.g. table_5_2")
    names = _GAIN_SETS if args.gains == "all" else (args.gains,)
    sets = {}
    for name in names:
        base = getattr(PIDGains, name)()
        values = {n: overrides.get(n, getattr(base, n)) for n in _GAIN_NAMES}
        sets[name + (" (modified)" if overrides else "")] = PIDGains(**values)
    report = {name: _loop_summary(gains, dt) for name, gains in sets.items()}
    if args.json:
        data: dict[str, Any] = {
            name: {**info, "gains": {n: float(getattr(sets[name], n)) for n in _GAIN_NAMES}}
            for name, info in report.items()
        }
        data["units"] = {name: {**LOOP_UNITS, "gains": GAIN_UNITS} for name in report}
        print(json.dumps(data, indent=2))
        return 0
    print(f"Shaker loop of 000 Fig. 4.20 on the Eq. (4.7) model, dt = {args.dt:g} ms")
    for name, gains in sets.items():
        _print_loop(name, gains, report[name])
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    from hybridlab.control.pid import PIDGains
    from hybridlab.control.tuning import tune_shaker_gains, tuning_command

    test = load_test(args.file)
    method = test.method
    if method.batch != 1 or test.record_every != 1:
        raise HybridlabError(
            f"{args.file}: tune needs a B = 1 test recorded at every tick (batch "
            f"{method.batch}, one sample every {test.record_every} ticks)"
        )
    command = tuning_command(run_virtual(method, test.n_steps).signals, args.file)
    tuned = tune_shaker_gains(
        command,
        method.dt,
        min_gain_margin_db=args.min_gain_margin,
        max_evaluations=args.max_evaluations,
        reference=args.reference,
        max_peak_db=args.max_peak,
    )
    start = _loop_summary(PIDGains.table_5_2(), method.dt)
    best = _loop_summary(tuned.gains, method.dt)
    if args.json:
        g = tuned.gains
        print(
            json.dumps(
                {
                    "gains": {
                        n: float(getattr(g, n)) for n in ("kg1", "kg2", "kp", "ki", "kd", "kdi")
                    },
                    "velocity_error_std": tuned.velocity_error_std,
                    "initial_error_std": tuned.initial_error_std,
                    "evaluations": tuned.evaluations,
                    "tuned": best,
                    "table_5_2": start,
                    "units": {
                        "gains": GAIN_UNITS,
                        "velocity_error_std": "m/s",
                        "initial_error_std": "m/s",
                        "tuned": LOOP_UNITS,
                        "table_5_2": LOOP_UNITS,
                    },
                },
                indent=2,
            )
        )
        return 0
    print(
        f"Shaker gains tuned on the velocity command of {args.file} (000 §5.3): "
        f"{tuned.evaluations} loop simulations, reference = {args.reference} command"
    )
    print(
        f"  velocity error std: Table 5.2 {tuned.initial_error_std * 100:.3f} kine -> tuned "
        f"{tuned.velocity_error_std * 100:.3f} kine"
    )
    _print_loop("Table 5.2", PIDGains.table_5_2(), start)
    _print_loop("tuned", tuned.gains, best)
    g = tuned.gains
    print("[controller] for a test file:")
    print('  type = "pid"\n  gains = "custom"')
    for n in _GAIN_NAMES:
        print(f"  {n} = {float(getattr(g, n)):.6g}")
    return 0


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``argparse.ArgumentDefaultsHelpFormatter``: every option's help ends with
    ``(default: …)``, except a flag's (``False``), an option's whose default is worked out
    at run time (``None``; its help says how) and one whose help already names its
    default."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


_SUB_PARSER = functools.partial(argparse.ArgumentParser, formatter_class=HelpFormatter)
"""Every sub-parser shows the defaults (:class:`HelpFormatter`)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hybridlab`` command."""
    parser = argparse.ArgumentParser(
        prog="hybridlab",
        description="Real-time hybrid tests: run, evaluate, plot.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"hybridlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_SUB_PARSER)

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

    p = sub.add_parser("indices", help="evaluation indices or criteria of a result")
    p.add_argument("result", nargs="?", help="result file (HDF5); none with --criteria list")
    p.add_argument(
        "--criteria",
        metavar="NAME",
        help="criteria set (table-5.4, base-isolation, …; 'list' prints every set and "
        "the test methods it is for); default: the sets of the result's test method",
    )
    p.add_argument(
        "--reference",
        help="reference result file (HDF5): adds its indices and the relative errors (%%)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object: each index {"value": …, "unit": …} (a list for a batch)',
    )
    p.add_argument(
        "--member",
        metavar="B",
        type=int,
        default=0,
        help="batch member shown in the table (index from 0)",
    )
    p.set_defaults(func=cmd_indices)

    p = sub.add_parser("plot", help="write PNG figures of a result")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory; default next to the result")
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds figures already (never one that holds other "
        "files than hybridlab's report and figures)",
    )
    p.add_argument("--member", type=int, default=0, help="batch member to plot")
    p.add_argument(
        "--reference",
        metavar="REF",
        help="reference result (HDF5), e.g. the shake-table twin of an EFT test: adds the "
        "figures comparing the two",
    )
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser(
        "report", help="write a self-contained HTML report (indices, figures, config)"
    )
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory of index.html; default next to the result")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the report of a folder (never one that holds other files than "
        "hybridlab's report and figures)",
    )
    p.add_argument("--reference", help="reference result to compute index errors against")
    p.add_argument("--member", type=int, default=0, help="batch member of the figures")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("frf", help="frequency response between two signals of a result")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("--input", required=True, help="input signal name")
    p.add_argument("--output", required=True, help="output signal name")
    p.add_argument("--frequencies", default="0.5,1,2,3,5", help="Hz, comma-separated")
    p.add_argument("--nperseg", type=int, default=0, help="samples a Welch segment")
    p.add_argument("--fit", help="fit a NUM/DEN rational transfer function, e.g. 4/4")
    p.add_argument("--fit-min", type=float, default=0.5, help="fit band start (Hz)")
    p.add_argument("--fit-max", type=float, default=20.0, help="fit band end (Hz)")
    p.add_argument("--plot", help="write a Bode plot (PNG) here")
    p.add_argument(
        "--band", help="Hz, LOW,HIGH: the band the plot shows; default the excited band"
    )
    p.add_argument(
        "--min-coherence",
        type=float,
        default=0.8,
        help="points of lower coherence are greyed out in the plot (default 0.8)",
    )
    p.add_argument("--member", type=int, default=0, help="batch member")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_frf)

    json_help = 'print one JSON object, with a "units" object of the same shape'
    p = sub.add_parser("feasibility", help="largest input level within the Table 5.1 limits")
    p.add_argument("file", help="test file (TOML) with the ideal lab")
    p.add_argument(
        "--min-level",
        metavar="GAL",
        type=float,
        default=5.0,
        help="lowest peak input level (gal = cm/s²)",
    )
    p.add_argument(
        "--max-level",
        metavar="GAL",
        type=float,
        default=100.0,
        help="highest peak input level (gal = cm/s²)",
    )
    p.add_argument(
        "--levels",
        metavar="N",
        type=int,
        default=20,
        help="number of levels, evenly spaced (count)",
    )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_feasibility)

    p = sub.add_parser(
        "stability",
        help="stability of the compensated shaker loop, or of an EFT test's loop",
        description="Without FILE: the IFDL shaker loop of 000 Fig. 4.20 for the gain sets "
        "of Tables 5.2/5.3. With an EFT test file (003): the P-gain range (gain_min, "
        "gain_max) for no compensation, the exact valve inverse and 003's compensation, the "
        "frequency of the pole pair that crosses at the upper limit and the frame mode at the "
        "file's gain.",
    )
    p.add_argument("file", nargs="?", help='EFT test file (TOML, [run] method = "eft"); see above')
    p.add_argument(
        "--gains",
        default="all",
        choices=(*_GAIN_SETS, "all"),
        help="gain set of 000 Table 5.2/5.3 to report; the default, all, reports every set",
    )
    p.add_argument(
        "--dt", metavar="MS", type=float, default=1.0, help="sample time of the loop (ms)"
    )
    for name in _GAIN_NAMES:
        label, unit = _GAIN_HELP[name]
        p.add_argument(
            f"--{name}",
            metavar="X",
            type=float,
            help=f"replace {label} of the --gains set ({unit}; default: the set's value)",
        )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_stability)

    p = sub.add_parser("tune", help="tune the shaker PID gains on a test's velocity command")
    p.add_argument("file", help="test file (TOML) with the ideal lab")
    p.add_argument(
        "--min-gain-margin",
        metavar="DB",
        type=float,
        default=2.5,
        help="smallest gain margin a tuned set may have (dB)",
    )
    p.add_argument(
        "--max-evaluations",
        metavar="N",
        type=int,
        default=120,
        help="loop simulations the search may spend (count)",
    )
    p.add_argument(
        "--reference",
        default="raw",
        choices=("raw", "prefiltered"),
        help="velocity the shaker must track (m/s): raw = the test's velocity command, "
        "prefiltered = the command after the band-pass P of 000 Fig. 4.20 (no DC, no drift)",
    )
    p.add_argument(
        "--max-peak",
        metavar="DB",
        type=float,
        default=6.0,
        help="largest closed-loop gain |H_io| allowed from 0.1 Hz to 0.45/dt (dB)",
    )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_tune)

    for name in EXTENSIONS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if sys.stderr.isatty() and not getattr(args, "quiet", False):
        from hybridlab.commands.compile_notice import install

        install()
    try:
        status = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        _discard_stdout()
        return EXIT_BROKEN_PIPE
    except HybridlabError as err:
        print(f"hybridlab: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hybridlab: interrupted", file=sys.stderr)
        return 130


def _discard_stdout() -> None:
    """Point stdout at the null device, so that Python's final flush of the output still
    buffered for the closed pipe raises nothing (Python docs, "Note on SIGPIPE")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or closed
        pass


if __name__ == "__main__":
    sys.exit(main())
