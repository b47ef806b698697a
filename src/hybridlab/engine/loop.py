"""The loop: every method, every physical side, one compiled tick.

Per tick ``k`` of each batch member (DESIGN "The one picture")::

    scale   = 1, or the ramp 1 → 0 after a stop (a limit trip, or one the real-time
              executor asks for)
    command = method.step(k, measurement of tick k − 1)    while scale = 1
              the last command ramped to rest, the method held  after a stop
    measurement, truth = side.exchange(k, command, ramp=scale)   (one sample later)
    record sample k (every ``record_every``-th tick)
    stop on a non-finite value (numerical_instability), or when the ramp has reached 0
    check the limits (value or rate of a true or a command channel); a trip starts the
    ramp at tick k + 1

The tick is three compiled pieces — ``begin_tick`` (scale and method step),
``side_tick`` (the exchange) and ``end_tick`` (record, stops, limits) — which the
real-time executor calls one by one so that it can time the exchange, or exchange frames
with a remote physical side in between. Each piece works on the rows of one member,
taken from the run's arrays on entry, and the text of the start and the end of the tick
is written once (:data:`_BEGIN`, :data:`_END`). The compiled loop of a virtual run
(``run_member``) takes the member's rows once, before its first tick, and runs the same
text tick by tick with no call between the pieces: in numba every row taken and every
array handed to a compiled call that branches costs two atomic reference counts, and the
three calls of the pieces cost some forty a tick (``docs/performance.md``).

A part that is Python — a remote side, or a method that takes its step in Python (an
OpenSees substructure) — is stepped by the tick-by-tick loop of the pieces, unpaced in a
virtual run (:func:`hybridlab.engine.realtime.run_realtime` with ``paced=False``).

The stop, recording, timing and events are written once, here (the virtual run over the
loop is :func:`hybridlab.engine.executor.run_virtual`), and so is the method's side of the
safe stop (:mod:`hybridlab.engine.safe_stop`): from the first tick with ``scale < 1`` no
method is stepped any more — its model is held — and its commands ramp from their last
values to rest, the same ramp the physical side applies to what it applied last
(:mod:`hybridlab.contracts`, "The safe stop"). No method kernel sees the ramp. The
method and the side are compiled parts (:mod:`hybridlab.contracts`); a virtual run is one
compiled loop over the ticks of each member (``run_member``, which releases the GIL, so
that threads spread the members over the cores). The loop over a method and a side is
generated as a small module (one per pair of kernels, kept with numba's cache in
:func:`hybridlab._kernel_cache.loops_dir`), so that it is compiled once and cached like
every other kernel; :func:`run_loop` gives it the dispatch of only the part kinds the run
packs (:func:`hybridlab.parts.specialise`).

Members are independent: each one stops on its own trip or instability and keeps its
samples up to then; the others go on.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Protocol, TypeGuard

import numpy as np

from hybridlab._kernel_cache import announce, loops_dir
from hybridlab.contracts import Channel, Event, Limit, PhysicalSide, channel_index
from hybridlab.engine.batch import Batch
from hybridlab.engine.clock import check_clock
from hybridlab.engine.result import Result, vector_groups
from hybridlab.engine.safe_stop import stop_vectors
from hybridlab.parts import Family, packing, specialise

RUNNING, COMPLETED, LIMIT_TRIP, NON_FINITE = -1, 0, 1, 2
STOP_INTERRUPT, STOP_OVERRUNS, STOP_COMMUNICATION, STOP_FAULT, STOP_RECORDING, STOP_LINK = range(
    -1, -7, -1
)
_RAMPED = "; the physical side ramped its commands to rest"
STOPS = {
    STOP_INTERRUPT: ("interrupted", "stopped by the user" + _RAMPED),
    STOP_OVERRUNS: ("overrun_abort", "too many consecutive overruns" + _RAMPED),
    STOP_COMMUNICATION: (
        "communication_loss",
        "the physical side stopped answering (the watchdog's consecutive lost frames); "
        "the run stopped at once and the lab ramps its commands to rest on its own watchdog",
    ),
    STOP_FAULT: ("loop_exception", "an exception in the real-time loop" + _RAMPED),
    STOP_RECORDING: ("recording_failed", "the recording failed" + _RAMPED),
    STOP_LINK: (
        "link_fault",
        "the controller's frames were lost, refused or reported a fault" + _RAMPED,
    ),
}
"""Stops the real-time executor asks for (in the limit slot of the status, < 0)."""
(ST_STOP, ST_REASON, ST_TRIP_TICK, ST_LIMIT, ST_VALUE, ST_DONE) = range(6)

_BEGIN = """\
scale = stop_ramp(k, st[2], ramp)
if scale < 1.0:
    hold_method(k, st[2], scale, ramp, c, o)
else:
    method_step(k, p, s, a, m, c, o)
"""
"""The start of tick ``k`` on the rows of one member: the ramp ``scale`` and the method's
step, or its safe stop (:mod:`hybridlab.engine.safe_stop`)."""

_END = """\
finite = True
for j in range(o.size):
    finite = finite and np.isfinite(o[j])
for j in range(t.size):
    finite = finite and np.isfinite(t[j])
stopped = not finite
if stopped:
    st[0] = k
    st[1] = 2.0
else:
    if k % every == 0:
        i = k // every
        for j in range(o.size):
            rec[j, b, i] = o[j]
        for j in range(t.size):
            rec[o.size + j, b, i] = t[j]
        for j in range(sensed.size):
            rec[o.size + t.size + j, b, i] = m[sensed[j]]
    stopped = scale == 0.0
    if stopped:
        st[0] = k + 1
        st[1] = 1.0
    else:
        for n in range(limit_channel.size):
            ch = limit_channel[n]
            value = t[ch] if ch < t.size else c[ch - t.size]
            checked = value
            if limit_rate[n] > 0.0:  # a rate limit: the backward difference (value − last)/dt
                checked = (value - last[n]) * limit_rate[n] if k > 0 else 0.0
                last[n] = value
            if st[2] < 0.0 and abs(checked) > bound[n]:
                st[2] = k
                st[3] = n
                st[4] = checked
        st[5] = k + 1
"""
"""The end of tick ``k`` on the rows of one member: the non-finite guard, the recording of
sample ``k``, the stop at the end of the ramp and the limits; ``stopped`` when the member
stops here."""

_ROWS = {
    "begin": {"p": "mp[b]", "s": "ms[b]", "a": "ag[min(b, ag.shape[0] - 1)]", "c": "command[b]",
              "m": "measured[b]", "o": "out[b]", "ramp": "stop[b]", "st": "status[b]"},
    "side": {"lab": "lp[b]", "lab_state": "ls[b]", "c": "command[b]", "m": "measured[b]",
             "t": "truth[b]"},
    "end": {"c": "command[b]", "m": "measured[b]", "t": "truth[b]", "o": "out[b]",
            "bound": "limit_value[b]", "last": "limit_last[b]", "st": "status[b]"},
}  # fmt: skip
"""The rows of member ``b`` that each piece of the tick works on, by local name."""


def _take(*pieces: str) -> str:
    """The line that takes the rows of ``pieces`` (:data:`_ROWS`), each name once."""
    rows = {name: row for piece in pieces for name, row in _ROWS[piece].items()}
    return f"{', '.join(rows)} = {', '.join(rows.values())}"


_TEMPLATE = '''"""Run loop of {{method}} on {{side}}; generated by hybridlab.engine.loop."""

import numpy as np
from numba import njit

from {{method_module}} import {{method_step}} as method_step
from {{method_module}} import {{method_reset}} as method_reset
from {{side_module}} import {{side_exchange}} as side_exchange
from {{side_module}} import {{side_reset}} as side_reset
from hybridlab.engine.safe_stop import hold_method, stop_ramp


@njit(cache=True)
def reset_member(b, mp, ms, ag, lp, ls, measured, truth, status):
    method_reset(mp[b], ms[b], ag[min(b, ag.shape[0] - 1)])
    side_reset(lp[b], ls[b], measured[b], truth[b])
    status[b, :] = -1.0


@njit(cache=True)
def begin_tick(k, b, mp, ms, ag, command, measured, out, stop, status):
    {rows_begin}
{begin_4}    return scale


@njit(cache=True)
def side_tick(k, scale, b, lp, ls, command, measured, truth):
    {rows_side}
    side_exchange(k, lab, lab_state, c, m, t, scale)


@njit(cache=True)
def end_tick(k, scale, b, every, command, measured, truth, out, rec, sensed,
             limit_channel, limit_rate, limit_value, limit_last, status):
    {rows_end}
{end_4}    return stopped


@njit(cache=True, nogil=True)
def run_member(b, k0, k1, every, mp, ms, ag, lp, ls, command, measured, truth, out,
               rec, sensed, limit_channel, limit_rate, limit_value, limit_last, stop,
               status):
    {rows_all}
    for k in range(k0, k1):
{begin_8}        side_exchange(k, lab, lab_state, c, m, t, scale)
{end_8}        if stopped:
            return
'''.format(
    rows_begin=_take("begin"),
    rows_side=_take("side"),
    rows_end=_take("end"),
    rows_all=_take("begin", "side", "end"),
    begin_4=textwrap.indent(_BEGIN, " " * 4),
    end_4=textwrap.indent(_END, " " * 4),
    begin_8=textwrap.indent(_BEGIN, " " * 8),
    end_8=textwrap.indent(_END, " " * 8),
)
"""The generated module: the tick's pieces, each on the rows of one member, and
``run_member``, which takes the rows once and steps the same pieces (the text of
:data:`_BEGIN` and :data:`_END`, written once) tick by tick without a call between them."""


class CompiledMethod(Protocol):
    """What the executor needs of a test method (see :mod:`hybridlab.methods`)."""

    name: str
    batch: int
    dt: float
    n_steps: int
    kernel: tuple[str, str, str]
    excitation: np.ndarray
    output_channels: tuple[Channel, ...]
    limits: list[Limit]
    ramp_time: float
    command_outputs: tuple[str | None, ...]
    attributes: dict[str, object]
    side: PhysicalSide

    @property
    def title(self) -> str: ...

    def compiled(self) -> tuple[np.ndarray, int]: ...


class SteppedInPython(CompiledMethod, Protocol):
    """A method whose step is taken in Python (:func:`stepped_in_python`)."""

    stepped_in_python: bool

    def open(self) -> None: ...

    def step(self, k: int, measured: np.ndarray, command: np.ndarray, out: np.ndarray) -> None: ...


def run_loop_module(method_kernel: tuple[str, str, str], side_kernel: tuple[str, str, str]):
    """The generated, cached run loop of a method kernel on a side kernel (imported)."""
    source = _TEMPLATE.format(
        method=method_kernel[1],
        side=side_kernel[1],
        method_module=method_kernel[0],
        method_step=method_kernel[1],
        method_reset=method_kernel[2],
        side_module=side_kernel[0],
        side_exchange=side_kernel[1],
        side_reset=side_kernel[2],
    )
    digest = hashlib.sha256(source.encode()).hexdigest()[:12]
    name = f"hybridlab_run_{method_kernel[1]}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    folder = loops_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(".tmp")
        tmp.write_text(source)
        tmp.replace(path)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module: ModuleType = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


LOOP_FUNCTIONS = ("reset_member", "begin_tick", "side_tick", "end_tick", "run_member")
"""The compiled functions of a generated run loop."""


def run_loop(
    method_kernel: tuple[str, str, str],
    side_kernel: tuple[str, str, str],
    used: dict[Family, set[str]],
) -> ModuleType:
    """The run loop of :func:`run_loop_module` calling only the part kinds of ``used``
    (:func:`hybridlab.parts.specialise`), as a module of its :data:`LOOP_FUNCTIONS`."""
    module = run_loop_module(method_kernel, side_kernel)
    functions = specialise({f: getattr(module, f) for f in LOOP_FUNCTIONS}, used)
    announce([functions["reset_member"], functions["run_member"]])
    if all(functions[f] is getattr(module, f) for f in LOOP_FUNCTIONS):
        return module
    loop = ModuleType(module.__name__, module.__doc__)
    loop.__dict__.update(functions)
    return loop


@dataclass
class Prepared:
    """The arrays of one run, with the generated loop that steps them."""

    loop: ModuleType
    arrays: tuple
    rec: np.ndarray
    status: np.ndarray
    lab_state: np.ndarray
    names: list[Channel]
    every: int


Allocate = Callable[[tuple[int, ...]], np.ndarray]
"""Makes a float64 array of a shape (the recording and status may live in shared memory)."""


def prepare_run(
    method: CompiledMethod, record_every: int = 1, allocate: Allocate | None = None
) -> Prepared:
    """Pack the method and its side, allocate the recording, reset every member.

    ``allocate(shape)`` provides the recording and the status arrays (default: in this
    process); a real-time run puts them in shared memory for its writer process. A part
    holding another time step than the method's is refused first
    (:func:`hybridlab.engine.clock.check_clock`).
    """
    check_clock(method, method.dt, "the method's dt")
    make = allocate or (lambda shape: np.empty(shape))
    side = method.side
    b = method.batch
    with packing() as used:
        mp, m_size = method.compiled()
        lp, l_size = side.compiled(b)
    ms = np.zeros((b, m_size))
    ls = np.zeros((b, l_size))
    n_ch = len(side.truth_channels)
    command = np.zeros((b, len(side.command_channels)))
    measured = np.zeros((b, n_ch))
    truth = np.zeros((b, n_ch))
    out = np.zeros((b, len(method.output_channels)))
    sensed = np.array(
        [channel_index(side.truth_channels, c.name) for c in side.sensed], dtype=np.int64
    )
    names = (
        list(method.output_channels)
        + list(side.truth_channels)
        + [Channel(f"measured_{c.name}", c.unit) for c in side.sensed]
    )
    n_rec = -(-method.n_steps // record_every)
    rec = make((len(names), b, n_rec))
    rec.fill(np.nan)  # never-recorded samples read NaN; touched here, not in the timed loop
    monitored = tuple(side.truth_channels) + tuple(side.command_channels)
    limit_channel = np.array(
        [channel_index(monitored, lim.channel) for lim in method.limits], dtype=np.int64
    )
    limit_rate = np.array([1.0 / method.dt if lim.rate else 0.0 for lim in method.limits])
    limit_last = np.zeros((b, len(method.limits)))
    limit_value = np.array(
        [[lim.value for lim in limits] for limits in member_limits(method)], dtype=float
    ).reshape(b, len(method.limits))
    stop = stop_vectors(
        b, method.ramp_time, method.dt, side.command_channels,
        method.output_channels, method.command_outputs,
    )  # fmt: skip
    status = make((b, 6))
    loop = run_loop(method.kernel, side.kernel, used)
    ag = method.excitation
    for member in range(b):
        loop.reset_member(member, mp, ms, ag, lp, ls, measured, truth, status)
    if stepped_in_python(method):
        method.open()
    arrays = (
        mp, ms, ag, lp, ls, command, measured, truth, out,
        rec, sensed, limit_channel, limit_rate, limit_value, limit_last, stop, status,
    )  # fmt: skip
    return Prepared(loop, arrays, rec, status, ls, names, record_every)


def stepped_in_python(method: CompiledMethod) -> TypeGuard[SteppedInPython]:
    """Whether ``method`` takes its step in Python (e.g. an OpenSees substructure,
    :mod:`hybridlab.methods.rths_opensees`): its ``step(k, measured, command, out)``
    follows the compiled ``begin_tick`` of every tick until a stop, after its ``open()``."""
    return bool(getattr(method, "stepped_in_python", False))


def member_limits(method: CompiledMethod) -> list[list[Limit]]:
    """The limits of each member (a :class:`~hybridlab.engine.batch.Batch` has its own)."""
    if isinstance(method, Batch):
        return method.member_limits
    return [method.limits] * method.batch


def _result(
    method: CompiledMethod,
    run: Prepared,
    wall: float,
    config: str,
    interrupted_at: int | None,
    timing: dict[str, float] | None = None,
    tick_timing: dict[str, np.ndarray] | None = None,
) -> Result:
    """The recorded samples as views, with every event of the run."""
    status = run.status
    dt = method.dt
    done = np.maximum(status[:, ST_DONE], 0)  # ticks each member has completed
    stop = np.where(status[:, ST_STOP] < 0, done, status[:, ST_STOP]).astype(int)
    n_rec = -(-stop // run.every)
    kept = int(n_rec.max()) if n_rec.size else 0
    for short in np.flatnonzero(n_rec < kept):
        run.rec[:, short, n_rec[short] :] = np.nan
    events: list[Event] = []
    batch = method.batch
    for b in range(batch):
        member = f" (batch member {b})" if batch > 1 else ""
        reason = status[b, ST_REASON]
        # a trip or stop is an event even when the record ended before its ramp reached rest
        tripped = reason == LIMIT_TRIP or status[b, ST_TRIP_TICK] >= 0.0
        if tripped and status[b, ST_LIMIT] < 0:  # a stop asked for, ramped down
            kind, why = STOPS[int(status[b, ST_LIMIT])]
            events.append(Event(status[b, ST_TRIP_TICK] * dt, kind, why + member))
        elif tripped:
            lim = member_limits(method)[b][int(status[b, ST_LIMIT])]
            value, bound = distinct_digits(
                abs(status[b, ST_VALUE]) * lim.display_scale, lim.value * lim.display_scale
            )
            events.append(
                Event(
                    status[b, ST_TRIP_TICK] * dt,
                    "limit_trip",
                    f"{lim.name.replace('_', ' ')} {value} {lim.display_unit} exceeds the "
                    f"limit {bound} {lim.display_unit}{member}",
                )
            )
        if reason == NON_FINITE:
            events.append(
                Event(
                    status[b, ST_STOP] * dt,
                    "numerical_instability",
                    f"the state became non-finite at t = {status[b, ST_STOP] * dt:.6g} s"
                    f"{member}; every sample before it is kept (a smaller run.dt or another "
                    "integrator may help)",
                )
            )
    if interrupted_at is not None:
        ticks_done = int(stop.max()) if stop.size else 0
        events.append(
            Event(ticks_done * dt, "interrupted", f"stopped by the user after {ticks_done} ticks")
        )
    events.extend(method.side.events(run.lab_state, int(stop.max()) if stop.size else 0))
    events.sort(key=lambda e: e.time)
    signals = {ch.name: run.rec[j, :, :kept] for j, ch in enumerate(run.names)}
    units = {ch.name: ch.unit for ch in run.names}
    vectors = vector_groups(
        ((ch.name, ch.unit) for ch in method.output_channels),
        method.attributes.get("dof_names"),
    )
    ticks = int(stop.max()) if stop.size else 0
    return Result(
        dt=dt * run.every,
        signals=signals,
        units=units,
        config=config,
        method=method.name,
        events=events,
        timing={
            "wall_time": wall,
            "ticks": float(ticks),
            "record_every": float(run.every),
            "member_ticks": float(stop.sum()),
            **(timing or {}),
        },
        attributes=dict(method.attributes),
        tick_timing=dict(tick_timing or {}),
        vectors=vectors,
    )


def distinct_digits(value: float, limit: float) -> tuple[str, str]:
    """``value`` and ``limit`` printed with the fewest significant digits (at least 3, at
    most 17) that tell them apart, so that a trip message shows the excess."""
    for digits in range(3, 18):
        shown = f"{value:.{digits}g}", f"{limit:.{digits}g}"
        if shown[0] != shown[1]:
            return shown
    return shown
