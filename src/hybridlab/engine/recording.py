"""Loss-free recording of a real-time run: shared memory drained to HDF5 by another process.

The loop records into its preallocated buffer as always; in a real-time run that buffer
and the run's status live in POSIX shared memory (:class:`SharedBuffers`). A writer
process (:class:`StreamWriter`) reads how many ticks are done from the status and appends
the new samples to the result file every ``period`` (0.25 s), flushing each time, so the
loop never waits on the disk. The file is written in HDF5's single-writer/multiple-reader
mode: it can be opened while it grows, and if the loop's process is killed the writer
notices, writes what was recorded and closes the file — at worst the samples of the last
period are missing. When the run ends normally the complete result (events, timing)
replaces the streamed file.
"""

from __future__ import annotations

import json
import math
import select
import subprocess
import sys
from multiprocessing import resource_tracker
from multiprocessing.shared_memory import SharedMemory
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hybridlab import __version__

FLUSH_PERIOD = 0.25
"""Seconds between two drains of the writer (the most a crash can lose is one period)."""


class SharedBuffers:
    """``allocate(shape)`` for :func:`~hybridlab.engine.executor.prepare_run`: float64
    arrays in shared memory, whose names a writer process attaches to."""

    def __init__(self) -> None:
        self.blocks: list[tuple[SharedMemory, tuple[int, ...]]] = []

    def __call__(self, shape: tuple[int, ...]) -> np.ndarray:
        size = max(8, 8 * math.prod(shape))
        block = SharedMemory(create=True, size=size)
        self.blocks.append((block, shape))
        return np.ndarray(shape, dtype=np.float64, buffer=block.buf)

    def names(self) -> list[tuple[str, tuple[int, ...]]]:
        """Shared-memory name and shape of every array, in allocation order."""
        return [(block.name, shape) for block, shape in self.blocks]

    def release(self) -> None:
        """Close and remove every block (the arrays are invalid afterwards)."""
        for block, _ in self.blocks:
            block.close()
            try:
                block.unlink()
            except FileNotFoundError:
                pass
        self.blocks = []


def _attach(name: str, shape: tuple[int, ...]) -> tuple[SharedMemory, np.ndarray]:
    block = SharedMemory(name=name)
    # the creating process owns the block: this one must not remove it when it exits
    resource_tracker.unregister(block._name, "shared_memory")
    return block, np.ndarray(shape, dtype=np.float64, buffer=block.buf)


def _drain(
    path: str,
    recording: tuple[str, tuple[int, ...]],
    status: tuple[str, tuple[int, ...]],
    channels: list[tuple[str, str]],
    header: dict[str, Any],
    every: int,
    period: float,
) -> None:
    """The writer process: append new samples every ``period`` until its standard input
    closes — the loop's process closes it at the end, or dies — then write the rest."""
    rec_block, rec = _attach(*recording)
    st_block, st = _attach(*status)
    _, batch, n_max = rec.shape
    written = 0
    with h5py.File(path, "w", libver="latest") as h5:
        for key, value in header.items():
            h5.attrs[key] = value
        h5.attrs["streamed"] = 1
        signals = h5.create_group("signals", track_order=True)
        chunk = (batch, min(max(1, n_max), 4096))
        datasets = []
        for name, unit in channels:
            ds = signals.create_dataset(
                name, shape=(batch, 0), maxshape=(batch, None), dtype="f8", chunks=chunk
            )
            ds.attrs["units"] = unit
            datasets.append(ds)
        time_ds = h5.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8")
        time_ds.attrs["units"] = "s"
        events = h5.create_group("events")
        events.create_dataset("time", data=np.zeros(0))
        events.create_dataset("kind", data=[], dtype=h5py.string_dtype())
        events.create_dataset("message", data=[], dtype=h5py.string_dtype())
        h5.swmr_mode = True
        dt = header["dt"]
        while True:
            finished = _closed(sys.stdin, period)
            done = int(max(0.0, float(np.max(st[:, 5]))))
            n = min(n_max, -(-done // every))
            if n > written:
                for j, ds in enumerate(datasets):
                    ds.resize((batch, n))
                    ds[:, written:n] = rec[j, :, written:n]
                time_ds.resize((n,))
                time_ds[written:n] = np.arange(written, n) * dt
                written = n
                h5.flush()
            if finished:
                break
    rec_block.close()
    st_block.close()


def _closed(stream: Any, timeout: float) -> bool:
    """Wait up to ``timeout`` s; whether ``stream`` has reached its end (or was told to)."""
    ready, _, _ = select.select([stream], [], [], timeout)
    return bool(ready) and stream.buffer.read1(4096) in (b"", b"stop\n")


class StreamWriter:
    """The writer process of one run (see the module docstring).

    Parameters
    ----------
    path
        The result file it writes as the run goes.
    buffers
        The shared buffers of the run: the recording first, then the status.
    channels
        ``(name, unit)`` of every recorded signal, in recording order.
    dt
        Time between recorded samples (s).
    every
        Ticks between recorded samples.
    config, method, attributes
        Stored in the file header, as :meth:`Result.save` does.
    period
        Seconds between drains.
    """

    def __init__(
        self,
        path: Path,
        buffers: SharedBuffers,
        channels: list[tuple[str, str]],
        dt: float,
        every: int,
        config: str,
        method: str,
        attributes: dict[str, object],
        period: float = FLUSH_PERIOD,
    ) -> None:
        names = buffers.names()
        recording, status = names[0], names[-1]
        header = {
            "dt": float(dt),
            "batch": int(recording[1][1]),
            "hybridlab_version": __version__,
            "config": config,
            "method": method,
            "attributes": json.dumps(attributes),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        job = [str(path), recording, status, channels, header, every, period]
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hybridlab.engine.recording", json.dumps(job)],
            stdin=subprocess.PIPE,
        )

    def close(self, timeout: float = 30.0) -> None:
        """Let the writer write the rest and close the file; wait for it."""
        assert self.process.stdin is not None
        self.process.stdin.close()
        self.process.wait(timeout)


if __name__ == "__main__":
    _path, _recording, _status, _channels, _header, _every, _period = json.loads(sys.argv[1])
    _drain(
        _path,
        (_recording[0], tuple(_recording[1])),
        (_status[0], tuple(_status[1])),
        [tuple(c) for c in _channels],
        _header,
        _every,
        _period,
    )
