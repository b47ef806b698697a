"""Results of a run and their HDF5 form.

A :class:`Result` holds every recorded signal of a run as a ``(B, N)`` array in SI units,
the fixed sample time, the resolved configuration, the events (limit trips, overruns) and
timing. It saves to one HDF5 file and loads back, so that a run can be re-analysed
without running it again.

Vector signals (the floor velocities of a multi-storey structure, say) are groups of scalar
signals ``<name>_1 … <name>_n``; :attr:`Result.vectors` names them and
:meth:`Result.vector` returns the ``(B, N, n)`` array, without a copy when the components
are consecutive rows of one recording buffer.

HDF5 layout (other tools read it)::

    /                 attrs: dt (s), n_steps (int64, N), batch (int64, B),
                             n_ticks (int64, ticks run), hybridlab_version,
                             config (TOML text), method, stored_as ("float64" or "float32"),
                             attributes (JSON text of method-specific metadata)
    /time             float64 (N,)  k*dt, attr ``units`` = "s"
    /signals/<name>   float64 (B, N) (float32 when saved with float32=True), attr ``units``
    /vectors/<name>   group without data, attrs: unit, dof_names (JSON list), components
                             (JSON list of the /signals names, "<name>_1" … "<name>_n")
    /events/time      float64 (E,)  seconds from the start of the run
    /events/kind      str (E,)
    /events/message   str (E,)
    /timing           attrs: wall_time (s), ticks (ticks run), record_every; in a real-time
                      run also the summary (lateness_p50 …, overruns, exchange_p50 …), the
                      timing verdict (kept_real_time, longest_overrun, max_overrun_fraction,
                      max_overrun_length; engine/timing_verdict.py) and
                      datasets lateness, compute, exchange (s, one per tick); with a remote
                      lab also frames_lost, frames_dropped, round_trip_p50 … and datasets
                      round_trip (s, NaN when lost) and lost (0/1)

Files written before /time, /vectors, n_ticks and stored_as existed load the same way.
"""

from __future__ import annotations

import itertools
import json
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hybridlab import __version__
from hybridlab.contracts import Event
from hybridlab.errors import DataFileError

VectorSpec = tuple[str, tuple[str, ...]]
"""(SI unit, DOF names) of a vector signal."""

_COMPONENT = re.compile(r"(.+)_([1-9][0-9]*)")
_CHUNK = 1 << 15  # values per HDF5 chunk (256 KiB of float64)
_COMPRESSION: dict[str | None, dict[str, object]] = {
    None: {},
    "gzip": {"compression": "gzip", "compression_opts": 4, "shuffle": True},
    "lzf": {"compression": "lzf", "shuffle": True},
}
_BLOCK_BYTES = 1 << 23  # at most this much of one signal is converted at a time when saving


def component_names(name: str, n: int) -> tuple[str, ...]:
    """Names of the scalar signals of vector signal ``name`` with ``n`` components."""
    return tuple(f"{name}_{i + 1}" for i in range(n))


def vector_groups(
    channels: Iterable[tuple[str, str]], dof_names: object = None
) -> dict[str, VectorSpec]:
    """Vector signals among named channels: every ``<stem>_1 … <stem>_n``, ``n ≥ 2``.

    Parameters
    ----------
    channels
        ``(name, unit)`` pairs, e.g. a method's output channels.
    dof_names
        Names of the degrees of freedom (e.g. ``method.attributes["dof_names"]``); used for
        a group of as many components, otherwise the components are named ``"1" … "n"``.

    Returns
    -------
    dict
        Stem → (unit, DOF names), for the stems whose components are numbered 1 … n without
        a gap and share one unit.
    """
    found: dict[str, dict[int, str]] = {}
    for name, unit in channels:
        match = _COMPONENT.fullmatch(name)
        if match:
            found.setdefault(match[1], {})[int(match[2])] = unit
    dofs = tuple(str(d) for d in dof_names) if isinstance(dof_names, (list, tuple)) else None
    groups: dict[str, VectorSpec] = {}
    for stem, parts in found.items():
        n = len(parts)
        if n < 2 or set(parts) != set(range(1, n + 1)) or len(set(parts.values())) != 1:
            continue
        names = dofs if dofs is not None and len(dofs) == n else tuple(map(str, range(1, n + 1)))
        groups[stem] = (parts[1], names)
    return groups


def _owner(a: np.ndarray) -> object:
    """The array (or buffer) that owns the memory of ``a``."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a if a.base is None else a.base


def _strided_stack(parts: Sequence[np.ndarray]) -> np.ndarray | None:
    """``np.stack(parts, axis=-1)`` as a view, when the parts are evenly spaced in one buffer.

    The parts must have one dtype, shape and strides and one owner of their memory, and
    the address of part ``i`` must be ``address_0 + i*step``; then element ``[..., i]`` of the
    view is the element of part ``i``, and the view keeps the owner alive through part 0.
    """
    first = parts[0]
    if not all(
        isinstance(p, np.ndarray)
        and p.dtype == first.dtype
        and p.shape == first.shape
        and p.strides == first.strides
        for p in parts
    ):
        return None
    owner = _owner(first)
    if any(_owner(p) is not owner for p in parts[1:]):
        return None
    addresses = [p.__array_interface__["data"][0] for p in parts]
    step = addresses[1] - addresses[0] if len(parts) > 1 else first.itemsize
    if any(b - a != step for a, b in itertools.pairwise(addresses)):
        return None
    return np.lib.stride_tricks.as_strided(
        first, shape=(*first.shape, len(parts)), strides=(*first.strides, step), writeable=False
    )


@dataclass
class Result:
    """Named signals of one run, shape ``(B, N)``, sample ``k`` at time ``k*dt``.

    Attributes
    ----------
    dt
        Sample time (s).
    signals
        Signal name → ``(B, N)`` float array (SI).
    units
        Signal name → SI unit string.
    config
        The resolved configuration as TOML text.
    method
        Name of the test method that produced the run.
    events
        Events in order of time.
    timing
        Wall-clock statistics (s).
    attributes
        Method-specific metadata (JSON-serialisable values), e.g. which floor signals are the
        top floors of a joint-damper system.
    vectors
        Vector-signal name → (SI unit, DOF names). The components of vector ``name`` with
        ``n`` DOF names are the scalar signals ``name_1 … name_n`` of :attr:`signals`; see
        :meth:`vector`.
    """

    dt: float
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    config: str = ""
    method: str = ""
    events: list[Event] = field(default_factory=list)
    timing: dict[str, float] = field(default_factory=dict)
    attributes: dict[str, Any] = field(default_factory=dict)
    """HDF5 attributes of the run: numbers, strings, arrays, JSON tables."""
    vectors: dict[str, VectorSpec] = field(default_factory=dict)
    tick_timing: dict[str, np.ndarray] = field(default_factory=dict)
    """Per-tick timing of a real-time run (s), ``(ticks,)`` each: ``lateness`` of the tick's
    start after its deadline, ``compute`` time of the tick (step + exchange + record),
    ``exchange`` time; with a remote lab ``round_trip`` (NaN when lost) and ``lost`` (0/1)."""

    def __post_init__(self) -> None:
        self.vectors = {
            str(name): (str(unit), tuple(str(d) for d in dofs))
            for name, (unit, dofs) in self.vectors.items()
        }

    @property
    def n_steps(self) -> int:
        """Number of recorded samples ``N``."""
        return next(iter(self.signals.values())).shape[1] if self.signals else 0

    @property
    def batch(self) -> int:
        """Batch size ``B``."""
        return next(iter(self.signals.values())).shape[0] if self.signals else 0

    @property
    def n_ticks(self) -> int:
        """Ticks run (``timing["ticks"]``; ``N`` when the timing does not say)."""
        return round(float(self.timing["ticks"])) if "ticks" in self.timing else self.n_steps

    @property
    def time(self) -> np.ndarray:
        """Sample times ``k*dt`` (s), shape ``(N,)``."""
        return np.arange(self.n_steps) * self.dt

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            known = ", ".join(sorted(self.signals))
            raise DataFileError(f"no signal {name!r} in this result; it has: {known}") from None

    def components(self, name: str) -> tuple[str, ...]:
        """Names of the scalar signals of vector signal ``name``.

        Raises
        ------
        DataFileError
            When there is no such vector signal, or one of its components is missing.
        """
        if name not in self.vectors:
            known = ", ".join(sorted(self.vectors)) or "none"
            raise DataFileError(f"no vector signal {name!r} in this result; it has: {known}")
        names = component_names(name, len(self.vectors[name][1]))
        for part in names:
            if part not in self.signals:
                raise DataFileError(f"vector signal {name!r}: no component signal {part!r}")
        return names

    def vector(self, name: str) -> np.ndarray:
        """Vector signal ``name`` as a read-only ``(B, N, n)`` array, component ``i`` last.

        When the components are evenly spaced in one buffer (consecutive rows of the
        executor's ``(n_signals, B, N)`` recording, or of the buffer :meth:`load` reads into)
        this is a view of that buffer; otherwise a stacked copy. Copy it to modify it.
        """
        parts = [self.signals[c] for c in self.components(name)]
        view = _strided_stack(parts)
        if view is not None:
            return view
        stacked = np.stack(parts, axis=-1)
        stacked.flags.writeable = False
        return stacked

    def member(self, b: int) -> Result:
        """The run of batch member ``b`` alone (a ``B = 1`` result)."""
        return Result(
            dt=self.dt,
            signals={k: v[b : b + 1] for k, v in self.signals.items()},
            units=dict(self.units),
            config=self.config,
            method=self.method,
            events=list(self.events),
            timing=dict(self.timing),
            attributes=dict(self.attributes),
            vectors=dict(self.vectors),
        )

    def save(
        self,
        path: str | os.PathLike[str],
        *,
        float32: bool = False,
        compression: str | None = None,
    ) -> Path:
        """Write the result to ``path`` (HDF5, the layout of this module's docstring).

        Parameters
        ----------
        path
            File to write; its folder is created when missing.
        float32
            Store the signals as float32 (half the size, about 7 significant digits); they
            load back as float64. ``/time`` stays float64.
        compression
            ``None``, ``"gzip"`` (level 4) or ``"lzf"``, with the shuffle filter and chunks
            along ``N``; any HDF5 reader decompresses them.

        The signals are written one at a time from their arrays (a float32 conversion, or a
        contiguous copy of a strided view, is made a block of rows at a time), so saving
        needs little memory beyond the result itself. The file is written under a temporary
        name and renamed when complete, so a failure never leaves a half-written result.
        """
        if compression not in _COMPRESSION:
            raise ValueError(f"compression: got {compression!r}, expected None, 'gzip' or 'lzf'")
        for name in self.vectors:
            self.components(name)
        dtype = np.float32 if float32 else np.float64
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".partial")
        try:
            with h5py.File(tmp, "w") as h5:
                h5.attrs["dt"] = float(self.dt)
                h5.attrs["n_steps"] = np.int64(self.n_steps)
                h5.attrs["batch"] = np.int64(self.batch)
                h5.attrs["n_ticks"] = np.int64(self.n_ticks)
                h5.attrs["hybridlab_version"] = __version__
                h5.attrs["config"] = self.config
                h5.attrs["method"] = self.method
                h5.attrs["stored_as"] = np.dtype(dtype).name
                h5.attrs["attributes"] = json.dumps(self.attributes)
                time = h5.create_dataset(
                    "time", data=self.time, **_layout((self.n_steps,), compression)
                )
                time.attrs["units"] = "s"
                sig = h5.create_group("signals", track_order=True)
                for name, values in self.signals.items():
                    values = np.asarray(values)
                    ds = sig.create_dataset(
                        name, shape=values.shape, dtype=dtype, **_layout(values.shape, compression)
                    )
                    _write(ds, values, dtype)
                    ds.attrs["units"] = self.units.get(name, "")
                vec = h5.create_group("vectors", track_order=True)
                for name, (unit, dofs) in self.vectors.items():
                    group = vec.create_group(name)
                    group.attrs["unit"] = unit
                    group.attrs["dof_names"] = json.dumps(list(dofs))
                    group.attrs["components"] = json.dumps(list(self.components(name)))
                ev = h5.create_group("events")
                str_dt = h5py.string_dtype()
                ev.create_dataset("time", data=np.array([e.time for e in self.events], float))
                ev.create_dataset("kind", data=[e.kind for e in self.events], dtype=str_dt)
                ev.create_dataset("message", data=[e.message for e in self.events], dtype=str_dt)
                timing = h5.create_group("timing")
                for key, value in self.timing.items():
                    timing.attrs[key] = float(value)
                for key, series in self.tick_timing.items():
                    ds = timing.create_dataset(key, data=np.asarray(series, dtype=np.float64))
                    ds.attrs["units"] = "s"
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Result:
        """Read a result written by :meth:`save` (any version of the layout).

        The signals are read as float64 into one ``(n_signals, B, N)`` buffer, the
        components of each vector signal in consecutive rows, so :meth:`vector` is a view.

        Raises
        ------
        DataFileError
            When the file is missing, is not HDF5, or lacks the hybridlab layout.
        """
        path = Path(path)
        if not path.is_file():
            raise DataFileError(f"{path}: no such result file")
        try:
            with open_result_file(path) as h5:
                if "signals" not in h5 or "dt" not in h5.attrs:
                    raise DataFileError(
                        f"{path}: not a hybridlab result (expected attribute 'dt' and group "
                        "'/signals')"
                    )
                vectors = _read_vectors(h5, path)
                signals = _read_signals(h5["signals"], vectors)
                units = {k: str(v.attrs.get("units", "")) for k, v in h5["signals"].items()}
                events: list[Event] = []
                if "events" in h5:
                    ev = h5["events"]
                    times = ev["time"][...]
                    kinds = ev["kind"].asstr()[...] if len(times) else []
                    msgs = ev["message"].asstr()[...] if len(times) else []
                    events = [
                        Event(float(t), str(k), str(m))
                        for t, k, m in zip(times, kinds, msgs, strict=True)
                    ]
                timing = (
                    {k: float(v) for k, v in h5["timing"].attrs.items()} if "timing" in h5 else {}
                )
                tick_timing = (
                    {k: np.array(v[...], dtype=float) for k, v in h5["timing"].items()}
                    if "timing" in h5
                    else {}
                )
                if "streamed" in h5.attrs:  # never replaced by the complete result
                    events.append(_cut_short(h5))
                if "n_ticks" in h5.attrs and "ticks" not in timing:
                    timing["ticks"] = float(h5.attrs["n_ticks"])
                result = cls(
                    dt=float(h5.attrs["dt"]),
                    signals=signals,
                    units=units,
                    config=str(h5.attrs.get("config", "")),
                    method=str(h5.attrs.get("method", "")),
                    events=events,
                    timing=timing,
                    attributes=json.loads(str(h5.attrs.get("attributes", "{}"))),
                    vectors=vectors,
                    tick_timing=tick_timing,
                )
        except OSError as err:
            raise DataFileError(f"{path}: cannot be read as HDF5 ({err})") from None
        except (AttributeError, KeyError, TypeError, ValueError) as err:
            raise DataFileError(f"{path}: not in the hybridlab result layout ({err})") from None
        for name in result.vectors:
            try:
                result.components(name)
            except DataFileError as err:
                raise DataFileError(f"{path}: {err}") from None
        return result


def open_result_file(path: Path) -> h5py.File:
    """``path`` open for reading; a streamed file whose writer never closed it (it still
    carries HDF5's "open for writing" mark) is opened as a single-writer/multiple-reader
    reader instead, which reads what was flushed."""
    try:
        return h5py.File(path, "r")
    except OSError:
        return h5py.File(path, "r", swmr=True)


def _cut_short(h5: h5py.File) -> Event:
    """The note on a streamed recording that the complete result never replaced."""
    n = int(h5["time"].shape[0]) if "time" in h5 else 0
    tick = n * int(h5.attrs.get("record_every", 1))
    return Event(
        n * float(h5.attrs["dt"]),
        "cut_short",
        f"the recording was cut short at tick {tick}: it holds the {n} samples streamed "
        "before the run or its writer stopped",
    )


def _layout(shape: tuple[int, ...], compression: str | None) -> dict[str, object]:
    """Chunking and filters of a dataset: chunks along the last axis (``N``) when compressed."""
    if compression is None or 0 in shape:
        return {}
    n = min(shape[-1], _CHUNK)
    rows = max(1, min(shape[0], _CHUNK // n)) if len(shape) > 1 else None
    chunks = (n,) if rows is None else (rows, *(1,) * (len(shape) - 2), n)
    return {"chunks": chunks, **_COMPRESSION[compression]}


def _write(ds: h5py.Dataset, values: np.ndarray, dtype: type) -> None:
    """Write ``values`` to ``ds`` as ``dtype``, a block of rows at a time."""
    if values.size == 0:
        return
    if values.ndim < 2:
        ds[...] = values.astype(dtype, copy=False)
        return
    row_bytes = values[0].size * np.dtype(dtype).itemsize
    rows = max(1, _BLOCK_BYTES // max(1, row_bytes))
    for b0 in range(0, values.shape[0], rows):
        ds[b0 : b0 + rows] = np.ascontiguousarray(values[b0 : b0 + rows], dtype=dtype)


def _read_vectors(h5: h5py.File, path: Path) -> dict[str, VectorSpec]:
    """The /vectors groups (none in files of the first layout)."""
    vectors: dict[str, VectorSpec] = {}
    for name, group in h5.get("vectors", {}).items():
        try:
            dofs = tuple(str(d) for d in json.loads(str(group.attrs["dof_names"])))
            parts = tuple(json.loads(str(group.attrs.get("components", "null"))) or ())
        except (KeyError, ValueError, TypeError):
            raise DataFileError(
                f"{path}: /vectors/{name} lacks a JSON list attribute 'dof_names'"
            ) from None
        if parts and parts != component_names(name, len(dofs)):
            raise DataFileError(
                f"{path}: /vectors/{name} components {list(parts)} are not "
                f"{list(component_names(name, len(dofs)))}"
            )
        vectors[name] = (str(group.attrs.get("unit", "")), dofs)
    return vectors


def _read_signals(group: h5py.Group, vectors: dict[str, VectorSpec]) -> dict[str, np.ndarray]:
    """The signals as float64, rows of one buffer when they share a shape (vectors together)."""
    names = list(group)
    shapes = {group[name].shape for name in names}
    if len(shapes) != 1:
        return {name: np.array(group[name][...], dtype=np.float64) for name in names}
    order = [
        part
        for vec, (_, dofs) in vectors.items()
        for part in component_names(vec, len(dofs))
        if part in group
    ]
    order = list(dict.fromkeys(order + names))
    buffer = np.empty((len(order), *shapes.pop()))
    for j, name in enumerate(order):
        if buffer[j].size:
            group[name].read_direct(buffer[j])
    rows = {name: j for j, name in enumerate(order)}
    return {name: buffer[rows[name]] for name in names}


def is_result_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a hybridlab result file: HDF5 (its signature) whose root has the
    attributes ``hybridlab_version`` and ``dt`` and the group ``/signals``.

    Both :meth:`Result.save` and the stream writer of a real-time run
    (:mod:`hybridlab.engine.recording`) write these marks; a file that cannot be read as
    HDF5 is not a result.
    """
    path = Path(path)
    try:
        if not path.is_file() or not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as h5:
            return "hybridlab_version" in h5.attrs and "dt" in h5.attrs and "signals" in h5
    except OSError:
        return False
