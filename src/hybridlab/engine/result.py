"""Results of a run and their HDF5 form.

A :class:`Result` holds every recorded signal of a run as a ``(B, N)`` array in SI units,
the fixed sample time, the resolved configuration, the events (limit trips, overruns) and
timing. It saves to one HDF5 file and loads back, so that a run can be re-analysed
without running it again.

HDF5 layout (other tools read it)::

    /                 attrs: dt (s), n_steps, batch, hybridlab_version, config (TOML text),
                             method, attributes (JSON text of method-specific metadata)
    /signals/<name>   float64 (B, N), attr ``units`` (SI)
    /events/time      float64 (E,)  seconds from the start of the run
    /events/kind      str (E,)
    /events/message   str (E,)
    /timing           attrs: wall_time (s), ticks (ticks run), record_every
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from hybridlab import __version__
from hybridlab.contracts import Event
from hybridlab.errors import DataFileError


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
    """

    dt: float
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    config: str = ""
    method: str = ""
    events: list[Event] = field(default_factory=list)
    timing: dict[str, float] = field(default_factory=dict)
    attributes: dict[str, object] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """Number of recorded samples ``N``."""
        return next(iter(self.signals.values())).shape[1] if self.signals else 0

    @property
    def batch(self) -> int:
        """Batch size ``B``."""
        return next(iter(self.signals.values())).shape[0] if self.signals else 0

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
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the result to ``path`` (HDF5).

        The file is written under a temporary name and renamed when complete, so a failure
        never leaves a half-written result behind.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".partial")
        try:
            with h5py.File(tmp, "w") as h5:
                h5.attrs["dt"] = float(self.dt)
                h5.attrs["n_steps"] = int(self.n_steps)
                h5.attrs["batch"] = int(self.batch)
                h5.attrs["hybridlab_version"] = __version__
                h5.attrs["config"] = self.config
                h5.attrs["method"] = self.method
                h5.attrs["attributes"] = json.dumps(self.attributes)
                sig = h5.create_group("signals")
                for name, values in self.signals.items():
                    ds = sig.create_dataset(name, data=np.asarray(values, dtype=np.float64))
                    ds.attrs["units"] = self.units.get(name, "")
                ev = h5.create_group("events")
                str_dt = h5py.string_dtype()
                ev.create_dataset("time", data=np.array([e.time for e in self.events], float))
                ev.create_dataset("kind", data=[e.kind for e in self.events], dtype=str_dt)
                ev.create_dataset("message", data=[e.message for e in self.events], dtype=str_dt)
                timing = h5.create_group("timing")
                for key, value in self.timing.items():
                    timing.attrs[key] = float(value)
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Result:
        """Read a result written by :meth:`save`.

        Raises
        ------
        DataFileError
            When the file is missing, is not HDF5, or lacks the hybridlab layout.
        """
        path = Path(path)
        if not path.is_file():
            raise DataFileError(f"{path}: no such result file")
        try:
            with h5py.File(path, "r") as h5:
                if "signals" not in h5 or "dt" not in h5.attrs:
                    raise DataFileError(
                        f"{path}: not a hybridlab result (expected attribute 'dt' and group "
                        "'/signals')"
                    )
                signals = {k: np.array(v[...], dtype=float) for k, v in h5["signals"].items()}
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
                return cls(
                    dt=float(h5.attrs["dt"]),
                    signals=signals,
                    units=units,
                    config=str(h5.attrs.get("config", "")),
                    method=str(h5.attrs.get("method", "")),
                    events=events,
                    timing=timing,
                    attributes=json.loads(str(h5.attrs.get("attributes", "{}"))),
                )
        except OSError as err:
            raise DataFileError(f"{path}: cannot be read as HDF5 ({err})") from None
