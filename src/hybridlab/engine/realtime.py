"""The real-time executor: the same compiled tick, paced by the wall clock.

Each tick ``k`` has a deadline ``t₀ + k·dt`` on ``time.perf_counter_ns``. The loop sleeps
until shortly before it (``time.sleep`` wakes late by tens of µs, so it stops
``spin`` early) and then spins to the deadline and runs the tick in the executor's own
three compiled pieces — the method step, the exchange with the physical side (compiled
for a side in this process, a network round trip for a remote one), then recording and
limits — and records

- **lateness**: how far after its deadline the tick started (s);
- **compute**: how long the whole tick took (s);
- **exchange**: how long the exchange with the physical side took (s).

A remote physical side (:mod:`hybridlab.net.remote`) adds the round-trip time of each
frame and which frames were lost (late beyond the side's deadline: the last measurement
is held); ``max_lost`` consecutive losses trip the test like a limit (the communication
watchdog, event ``communication_loss``). A controller's raw frames
(:mod:`hybridlab.net.udp_frames`, ``ramps_on_loss``) stop with the safe stop instead: a
controller has no ramp of its own (event ``link_fault``). With ``paced=False`` the ticks
are not paced (the virtual clock, a dry run against an emulator): each exchange still
happens once per tick.

A tick that ends after the next deadline is an *overrun*. Policy ``"log"`` counts them;
``"abort"`` stops the test after ``max_overruns`` consecutive ones. Every stop that is
not the end of the record — Ctrl-C (SIGINT), an overrun abort, a recording writer that
has ended (:mod:`hybridlab.engine.recording`), an exception anywhere in the loop — is the
safe stop of a limit trip: the physical side ramps its commands to rest over the method's
ramp time (:mod:`hybridlab.contracts`, "The safe stop"), the event names the reason and
every sample is kept. After every stop the method is held and its commands ramp to rest
(:mod:`hybridlab.engine.safe_stop`); after an exception the side and the recording go on
being stepped, on the clock, until the ramp ends. The watchdog of a remote side
(``communication_loss``) stops the run at once: the served lab rests on its own watchdog.
SIGINT and SIGTERM are caught between ticks, never inside one
(:mod:`hybridlab.engine.stop_signals`). Garbage collection is off
during the loop. CPU affinity and a real-time scheduling class are applied when asked for
and when the OS grants them; without a real-time class the loop asks the fair scheduler
for its shortest slice, so that its wake-ups preempt (:mod:`hybridlab.engine.fair_slice`).
The result says what was granted.

The clock contract is the virtual one (DESIGN "Time and the clock"): the measurement a
tick returns is the one sampled for the next deadline, so a real-time run of an
in-process virtual lab equals the virtual run sample for sample.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hybridlab.contracts import Event, channel_index, linked
from hybridlab.engine.fair_slice import ask_short_slice, restore_default_slice
from hybridlab.engine.loop import (
    LIMIT_TRIP,
    ST_DONE,
    ST_LIMIT,
    ST_REASON,
    ST_STOP,
    ST_TRIP_TICK,
    STOP_COMMUNICATION,
    STOP_FAULT,
    STOP_INTERRUPT,
    STOP_LINK,
    STOP_OVERRUNS,
    STOP_RECORDING,
    STOPS,
    CompiledMethod,
    Prepared,
    _result,
    prepare_run,
    stepped_in_python,
)
from hybridlab.engine.recording import SharedBuffers, StreamWriter, check_space
from hybridlab.engine.result import Result
from hybridlab.engine.safe_stop import hold_method, stop_ramp
from hybridlab.engine.stop_signals import StopSignals
from hybridlab.errors import ConfigError


class LiveView(Protocol):
    """What the loop uses of a live view of the run, such as the browser monitor
    :class:`hybridlab.monitor.process.LiveMonitor` (the engine imports no monitor)."""

    process: Any
    """Its process (``None`` before :meth:`start`), kept off the loop's CPU."""

    def start(self, job: dict[str, Any]) -> None:
        """Start on the run's shared recording, status and tick timing (``job``)."""

    def close(self) -> None:
        """End with the run."""


Monitor = Callable[[int, int, float, int, tuple[str, float] | None], None]
"""``monitor(k, n, lateness_s, overruns, margin)``, called about ten times a second;
``margin`` is the value limit closest to tripping at tick ``k``, as ``(name, |x|/limit)``
(``None`` when the test has no value limits)."""


GIVE_WAY = 10
"""Niceness steps the monitor process runs below the loop (:func:`_give_way`)."""


def _grant(affinity: int | None, realtime_priority: int | None) -> dict[str, float]:
    """Apply CPU affinity and SCHED_FIFO when asked for, and without SCHED_FIFO the fair
    scheduler's shortest slice (:mod:`hybridlab.engine.fair_slice`); 1.0 where granted,
    0.0 where not."""
    granted: dict[str, float] = {}
    if affinity is not None:
        try:
            os.sched_setaffinity(0, {affinity})
            granted["affinity_granted"] = 1.0
        except (OSError, AttributeError, ValueError):
            granted["affinity_granted"] = 0.0
    if realtime_priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(realtime_priority))
            granted["realtime_granted"] = 1.0
        except (OSError, AttributeError, PermissionError):
            granted["realtime_granted"] = 0.0
    if not granted.get("realtime_granted"):
        granted["slice_granted"] = 1.0 if ask_short_slice() else 0.0
    return granted


def _threads(pid: int) -> list[int]:
    """The threads of process ``pid`` (``/proc/PID/task``; ``[pid]`` without it): Linux
    sets a thread's affinity and niceness one thread at a time, and a helper process has
    threads from its start (numpy's BLAS pool, a reader of its standard input)."""
    try:
        return [int(t.name) for t in Path(f"/proc/{pid}/task").iterdir()]
    except OSError:  # no /proc (not Linux), or it has ended
        return [pid]


def _keep_off(pid: int, cpu: int) -> None:
    """Move every thread of process ``pid`` (the recording writer, the monitor) off the
    loop's core ``cpu``, when it may run on another one."""
    for tid in _threads(pid):
        try:
            others = os.sched_getaffinity(tid) - {cpu}
            if others:
                os.sched_setaffinity(tid, others)
        except OSError:  # it has ended, or the OS refuses: it only competes for the core
            pass


def _give_way(pid: int) -> None:
    """Lower every thread of process ``pid`` (the monitor) by :data:`GIVE_WAY` niceness
    steps, so that on a core it shares with the loop the loop's wake-ups come first."""
    for tid in _threads(pid):
        try:
            nice = os.getpriority(os.PRIO_PROCESS, tid)
            os.setpriority(os.PRIO_PROCESS, tid, min(19, nice + GIVE_WAY))
        except (OSError, AttributeError):  # it has ended, or no niceness on this OS
            pass


def _restore_scheduler(granted: dict[str, float]) -> None:
    if granted.get("realtime_granted"):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    if granted.get("slice_granted"):
        restore_default_slice()


def timing_summary(lateness: np.ndarray, compute: np.ndarray, dt: float) -> dict[str, float]:
    """p50/p99/p99.9/max lateness and compute time (s), overruns (ticks ending late)."""
    if lateness.size == 0:
        return {}
    overruns = int(np.count_nonzero(lateness + compute > dt))
    return (
        {"overruns": float(overruns)}
        | percentiles("lateness", lateness)
        | percentiles("compute", compute)
    )


def run_realtime(
    method: CompiledMethod,
    n_steps: int | None = None,
    *,
    config: str = "",
    record_every: int = 1,
    overrun: str = "log",
    max_overruns: int = 10,
    spin: float = 200e-6,
    affinity: int | None = None,
    realtime_priority: int | None = None,
    monitor: Monitor | None = None,
    stream_to: Path | None = None,
    ready: Callable[[], None] | None = None,
    live: LiveView | None = None,
    paced: bool = True,
) -> Result:
    """Run ``method`` at its own rate ``1/dt`` against the wall clock.

    Parameters
    ----------
    method
        A ``B = 1`` test method (a lab has one test at a time).
    n_steps
        Ticks to run; default the method's own.
    config
        Resolved configuration text stored with the result.
    record_every
        Record every ``record_every``-th tick.
    overrun
        ``"log"`` (count overruns) or ``"abort"`` (ramp down and stop after
        ``max_overruns`` consecutive ones).
    spin
        How long before a deadline the loop stops sleeping and spins (s).
    affinity
        Pin the process to this CPU (when permitted).
    realtime_priority
        Ask for SCHED_FIFO at this priority (1–99; when permitted). Under SCHED_FIFO the
        kernel's real-time throttling stalls a loop that only spins for ~50 ms each second
        unless ``/proc/sys/kernel/sched_rt_runtime_us`` is raised: sleep between ticks.
    monitor
        Called about ten times a second with progress, lateness and overruns.
    stream_to
        Write the samples to this HDF5 file as the run goes, from another process
        (:mod:`hybridlab.engine.recording`): a crash loses at most the last flush period.
    ready
        Called once everything is compiled, connected and recording, right before the
        clock starts (e.g. to tell the user the run has begun).
    live
        The browser monitor (:mod:`hybridlab.monitor`), with ``stream_to``: it is started
        on the shared recording, status and tick timing before the clock starts and ends
        with the run. It only reads them; its stop button sends this process SIGINT.
    paced
        ``False``: each tick starts as soon as the last has ended (a virtual clock: the
        virtual run of a test with a part stepped in Python, a remote side, or a
        controller's emulator); no timing is recorded.
    """
    if live is not None and stream_to is None:
        raise ValueError("run_realtime: the live monitor reads a streamed run (stream_to)")
    n = method.n_steps if n_steps is None else n_steps
    check_realtime_arguments(method, n, overrun, max_overruns, affinity, realtime_priority)
    shared = None
    stream = Path(stream_to) if stream_to is not None else None
    if stream is not None:
        check_space(stream, recording_size(method, record_every))
        shared = SharedBuffers()
    try:
        run = prepare_run(method, record_every, allocate=shared)
    except BaseException:
        if shared is not None:
            shared.release()
        raise
    (mp, ms, ag, lp, ls, command, measured, truth, out, rec, sensed,
     limit_channel, limit_rate, limit_value, limit_last, stop,
     status) = run.arrays  # fmt: skip
    begin, end = run.loop.begin_tick, run.loop.end_tick
    writer = None
    if shared is not None and stream is not None:  # started first: it overlaps the compilation
        channels = [(c.name, c.unit) for c in run.names]
        writer = StreamWriter(
            stream, shared, channels, method.dt * record_every, record_every,
            config, method.name, dict(method.attributes),
        )  # fmt: skip
    remote = method.side if linked(method.side) else None
    # a streamed run keeps its tick timing in shared memory, monitored or not: the loop
    # writes the same memory whether the monitor reads it or not
    timing_arrays = np.zeros if shared is None else shared
    if not paced and remote is not None and hasattr(remote, "pace"):  # a controller's link:
        remote.pace(False)  # wait up to its watchdog
    ramps_on_loss = remote is not None and remote.ramps_on_loss
    try:
        lateness = timing_arrays((n,))
        compute = timing_arrays((n,))
        _warm_up(run)  # compile or load the three pieces before the clock starts
        if remote is not None:
            remote.open(n, measured[0], truth[0])
        if writer is not None:
            writer.wait_ready()
        if live is not None and shared is not None:
            live.start(_monitor_job(method, run, shared, record_every, n))
            if live.process is not None:
                _give_way(live.process.pid)
    except BaseException:  # a lab that refuses, a writer that cannot write: no result file
        if live is not None:
            live.close()
        if remote is not None:
            remote.close()
        if writer is not None:
            writer.abort()
        if shared is not None:
            shared.release()
        raise

    if remote is not None:

        def exchange(k: int, scale: float) -> bool:
            return remote.exchange(k, command[0], measured[0], truth[0], scale)
    else:

        def exchange(k: int, scale: float) -> bool:
            run.loop.side_tick(k, scale, 0, lp, ls, command, measured, truth)
            return True

    python = method.step if stepped_in_python(method) else None
    dt_ns = round(method.dt * 1e9) if paced else 0  # unpaced: every deadline has passed
    spin_ns = round(spin * 1e9)
    exchanged = np.zeros(n)
    every_monitor = max(1, round(0.1 / method.dt))
    consecutive = 0
    lost_in_a_row = 0
    k = 0
    notes: dict[str, str] = {}  # stop kind → what went wrong, for its event
    gc_was_enabled = gc.isenabled()
    stops = StopSignals()
    granted = _grant(affinity, realtime_priority)
    if affinity is not None and granted.get("affinity_granted"):
        for helper in (writer, live):
            if helper is not None and helper.process is not None:
                _keep_off(helper.process.pid, affinity)
    stops.install()
    if ready is not None:
        ready()
    gc.disable()
    start = time.perf_counter_ns()
    try:
        while k < n and status[0, ST_STOP] < 0:
            if stops.asked:
                _ask_stop(status, k, STOP_INTERRUPT)
            deadline = start + k * dt_ns
            now = wait_until(deadline, spin_ns)
            scale = begin(k, 0, mp, ms, ag, command, measured, out, stop, status)
            if python is not None and scale == 1.0:  # held after a stop (engine.safe_stop)
                python(k, measured[0], command[0], out[0])
            sent = time.perf_counter_ns()
            if exchange(k, scale):
                lost_in_a_row = 0
            else:  # a lost (or refused) frame: the last measurement is held
                lost_in_a_row += 1
                if remote is not None and (
                    lost_in_a_row >= remote.max_lost or remote.refused is not None
                ):
                    if ramps_on_loss:  # a controller: the safe stop, sent on the wire
                        _ask_stop(status, k, STOP_LINK)
                    else:  # a served lab ramps on its own watchdog
                        _stop_now(status, k, STOP_COMMUNICATION)
            got = time.perf_counter_ns()
            end(k, scale, 0, record_every, command, measured, truth, out, rec, sensed,
                limit_channel, limit_rate, limit_value, limit_last, status)  # fmt: skip
            done = time.perf_counter_ns()
            lateness[k] = (now - deadline) * 1e-9
            compute[k] = (done - now) * 1e-9
            exchanged[k] = (got - sent) * 1e-9
            late = paced and done > deadline + dt_ns
            consecutive = consecutive + 1 if late else 0
            if overrun == "abort" and consecutive >= max_overruns:
                _ask_stop(status, k, STOP_OVERRUNS)
            if k % every_monitor == 0:
                if writer is not None and (why := writer.failure()):
                    notes.setdefault("recording_failed", why)
                    _ask_stop(status, k, STOP_RECORDING)
                if monitor is not None:
                    overruns = int(np.count_nonzero(lateness[:k] + compute[:k] > method.dt))
                    monitor(k, n, lateness[k], overruns, _closest_limit(method, truth, command))
            k += 1
    except Exception as err:  # any fault in the loop ends in the safe stop, never mid-ramp
        notes["loop_exception"] = f"{type(err).__name__}: {err}"
        k = _safe_stop(run, n, exchange, start, dt_ns, spin_ns)
    finally:
        wall = (time.perf_counter_ns() - start) * 1e-9
        if gc_was_enabled:
            gc.enable()
        _restore_scheduler(granted)
        stops.restore()
        if remote is not None:
            remote.close()
            if not paced and hasattr(remote, "pace"):
                remote.pace(True)
        if live is not None:
            live.close()
        if writer is not None:
            writer.close()
            if why := writer.failure():
                notes.setdefault("recording_failed", why)
    ticks = k
    extra: dict[str, float] = {}
    series: dict[str, np.ndarray] = {}
    if paced:
        extra = {**timing_summary(lateness[:ticks], compute[:ticks], method.dt), **granted}
        extra |= percentiles("exchange", exchanged[:ticks])
        extra["realtime"] = 1.0
        series = {  # copies: the timing may be views of shared memory
            "lateness": np.array(lateness[:ticks]),
            "compute": np.array(compute[:ticks]),
            "exchange": exchanged[:ticks],
        }
    if remote is not None:
        counts, link = remote.link()
        extra |= counts | percentiles("round_trip", link["round_trip"][:ticks])
        series |= {name: values[:ticks] for name, values in link.items()}
    result = _result(method, run, wall, config, None, timing=extra, tick_timing=series)
    if remote is not None and hasattr(remote, "record"):
        result.attributes |= remote.record()
    _add_notes(result, notes, ticks * method.dt)
    if shared is not None:  # the signals are views of shared memory: keep copies
        result.signals = {name: np.array(v) for name, v in result.signals.items()}
        shared.release()
    return result


def _monitor_job(
    method: CompiledMethod, run: Prepared, shared: SharedBuffers, every: int, n: int
) -> dict[str, object]:
    """What the monitor process attaches to: the shared blocks (the recording first, the
    status, then the lateness and compute time, the last two allocated), the channels,
    the clock and the value limits (:class:`hybridlab.monitor.feeds.LiveFeed`)."""
    names = shared.names()
    recorded = {c.name for c in run.names}
    limits = [
        (lim.name, lim.channel, lim.value, lim.display_unit, lim.display_scale)
        for lim in method.limits
        if not lim.rate and lim.channel in recorded
    ]
    return {
        "recording": names[0],
        "status": names[-3],
        "lateness": names[-2],
        "compute": names[-1],
        "channels": [(c.name, c.unit) for c in run.names],
        "dt": method.dt,
        "every": every,
        "n_steps": n,
        "limits": limits,
        "limit_names": [lim.name for lim in method.limits],  # a trip names its index
    }


def _add_notes(result: Result, notes: dict[str, str], end: float) -> None:
    """Add what went wrong to the event of its stop; an event of its own when the run had
    stopped for another reason first (e.g. a writer that failed during a trip's ramp)."""
    for kind, why in notes.items():
        for i, event in enumerate(result.events):
            if event.kind == kind:
                result.events[i] = Event(event.time, kind, f"{event.message} ({why})")
                break
        else:
            text = dict(STOPS.values())[kind]
            result.events.append(Event(end, kind, f"{text.split(';')[0]} ({why})"))


def check_realtime_arguments(
    method: CompiledMethod,
    n_steps: int,
    overrun: str,
    max_overruns: int,
    affinity: int | None,
    realtime_priority: int | None,
) -> None:
    """Refuse a real-time run whose arguments are out of range, before anything is
    allocated (:class:`ConfigError` naming the argument)."""
    if method.batch != 1:
        raise ConfigError("batch", method.batch, "one member for a real-time run")
    if n_steps < 1:
        raise ConfigError("duration", f"{n_steps} ticks", "a run of one tick or more")
    check_realtime_options(overrun, max_overruns, affinity, realtime_priority)


def check_realtime_options(
    overrun: str, max_overruns: int, affinity: int | None, realtime_priority: int | None
) -> None:
    """Refuse the options of a real-time run that are out of range whatever the test
    (:class:`ConfigError` naming the option): the command line checks them before it
    builds, compiles or estimates anything."""
    if overrun not in ("log", "abort"):
        raise ConfigError("--overrun", overrun, "'log' or 'abort'")
    if max_overruns < 1:  # 0 would abort before the first tick could be late
        raise ConfigError("--max-overruns", max_overruns, "a count of 1 or more")
    cpus = os.cpu_count() or 1
    if affinity is not None and not 0 <= affinity < cpus:
        raise ConfigError("--cpu", affinity, f"a CPU of this machine, 0 to {cpus - 1}")
    if realtime_priority is not None:
        low = os.sched_get_priority_min(os.SCHED_FIFO)
        high = os.sched_get_priority_max(os.SCHED_FIFO)
        if not low <= realtime_priority <= high:
            raise ConfigError(
                "--rt-priority", realtime_priority, f"a SCHED_FIFO priority from {low} to {high}"
            )


def recording_size(method: CompiledMethod, record_every: int) -> int:
    """Bytes of the recording :func:`~hybridlab.engine.loop.prepare_run` allocates."""
    side = method.side
    n_signals = len(method.output_channels) + len(side.truth_channels) + len(side.sensed)
    return 8 * n_signals * method.batch * -(-method.n_steps // record_every)


def _safe_stop(
    run: Prepared, n: int, exchange: Callable[[int, float], bool], start: int, dt: int, spin: int
) -> int:
    """After an exception in the loop: ramp the physical side's commands to rest from the
    first tick not recorded, on the clock, recording each tick; return the ticks done.

    The method is held and its commands ramped, as after every stop
    (:mod:`hybridlab.engine.safe_stop`); when the exchange itself fails again, the run
    ends there (a remote lab then rests on its own watchdog).
    """
    (command, measured, truth, out, rec, sensed, limit_channel, limit_rate, limit_value,
     limit_last, stop, status) = run.arrays[5:]  # fmt: skip
    k = int(max(status[0, ST_DONE], 0.0))
    if status[0, ST_STOP] >= 0:
        return k
    if status[0, ST_TRIP_TICK] < 0:  # no ramp under way: it starts now
        status[0, ST_TRIP_TICK] = max(k - 1, 0)
        status[0, ST_LIMIT] = STOP_FAULT
    while k < n and status[0, ST_STOP] < 0:
        scale = stop_ramp(k, status[0, ST_TRIP_TICK], stop[0])
        if scale < 1.0:
            hold_method(k, status[0, ST_TRIP_TICK], scale, stop[0], command[0], out[0])
        wait_until(start + k * dt, spin)
        try:
            exchange(k, scale)
        except Exception:  # the side cannot be reached: nothing more to send
            _stop_now(status, k - 1, STOP_FAULT)  # tick k was not done
            return k
        run.loop.end_tick(k, scale, 0, run.every, command, measured, truth, out, rec, sensed,
                          limit_channel, limit_rate, limit_value, limit_last, status)  # fmt: skip
        k += 1
    return k


def _warm_up(run: Prepared) -> None:
    """Call the tick's three compiled pieces once on copies of the run's arrays, so that
    they are compiled (or loaded from the cache) before the clock starts."""
    (mp, ms, ag, lp, ls, command, measured, truth, out, rec, sensed,
     limit_channel, limit_rate, limit_value, limit_last, stop,
     status) = run.arrays  # fmt: skip
    ms, ls, command, measured, truth, out = (
        a.copy() for a in (ms, ls, command, measured, truth, out)
    )
    rec, limit_last, status = rec[:, :, :1].copy(), limit_last.copy(), status.copy()
    scale = run.loop.begin_tick(0, 0, mp, ms, ag, command, measured, out, stop, status)
    run.loop.side_tick(0, scale, 0, lp, ls, command, measured, truth)
    run.loop.end_tick(0, scale, 0, 1, command, measured, truth, out, rec, sensed,
                      limit_channel, limit_rate, limit_value, limit_last, status)  # fmt: skip


def _closest_limit(
    method: CompiledMethod, truth: np.ndarray, command: np.ndarray
) -> tuple[str, float] | None:
    """The value limit nearest its bound now, ``(name, |x|/limit)``, for the live line."""
    side = method.side
    monitored = tuple(side.truth_channels) + tuple(side.command_channels)
    values = np.concatenate((truth[0], command[0]))
    margins = [
        (lim.name, abs(float(values[channel_index(monitored, lim.channel)])) / lim.value)
        for lim in method.limits
        if not lim.rate
    ]
    return max(margins, key=lambda m: m[1]) if margins else None


def percentiles(name: str, series: np.ndarray) -> dict[str, float]:
    """``{name}_p50``, ``_p99``, ``_p999`` and ``_max`` of the finite values of ``series``
    (none when it has none)."""
    finite = series[np.isfinite(series)]
    if finite.size == 0:
        return {}
    p50, p99, p999 = np.percentile(finite, [50, 99, 99.9])
    return {
        f"{name}_p50": float(p50),
        f"{name}_p99": float(p99),
        f"{name}_p999": float(p999),
        f"{name}_max": float(finite.max()),
    }


def wait_until(deadline: int, spin: int) -> int:
    """Sleep until ``spin`` ns before ``deadline`` (``perf_counter_ns``), then spin to it;
    return the time reached (ns)."""
    wait = deadline - time.perf_counter_ns() - spin
    if wait > 0:
        time.sleep(wait * 1e-9)
    now = time.perf_counter_ns()
    while now < deadline:
        now = time.perf_counter_ns()
    return now


def _ask_stop(status: np.ndarray, k: int, why: int) -> None:
    """Start the ramp-down at tick ``k`` (as a limit trip does), unless one runs already."""
    if status[0, ST_TRIP_TICK] < 0:
        status[0, ST_TRIP_TICK] = k
        status[0, ST_LIMIT] = why


def _stop_now(status: np.ndarray, k: int, why: int) -> None:
    """End the run after tick ``k`` without a ramp from this side (a lost link: the lab
    ramps on its own watchdog; or the ramp could not be sent)."""
    if status[0, ST_TRIP_TICK] < 0:
        status[0, ST_TRIP_TICK] = k
        status[0, ST_LIMIT] = why
    status[0, ST_REASON] = LIMIT_TRIP
    status[0, ST_STOP] = k + 1
