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

A recording cannot fail quietly:

- before anything is allocated, :func:`check_space` refuses a run whose recording does
  not fit in the free space of the result's file system, of the shared-memory folder
  (``/dev/shm``) or under the process's file-size limit (``ulimit -f``);
- the shared memory is reserved when allocated (``posix_fallocate``), so a full
  ``/dev/shm`` is an error at once, never a bus error in the middle of the run;
- the writer that cannot write (a full disk) says why in one line and ends; the loop
  watches it (:meth:`StreamWriter.failure`) and a writer that has ended — or was killed —
  stops the run with a ``recording_failed`` event and the safe stop. The samples stay in
  the loop's memory and the complete result is written at the end when the disk allows;
- a streamed file that was never replaced (its writer or the disk failed) still opens
  (:meth:`~hybridlab.engine.result.Result.load`), with a ``cut_short`` event saying so.
"""

from __future__ import annotations

import json
import math
import os
import resource
import select
import shutil
import subprocess
import sys
from multiprocessing import resource_tracker
from multiprocessing.shared_memory import SharedMemory
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hybridlab import __version__
from hybridlab.errors import HybridlabError, io_reason

FLUSH_PERIOD = 0.25
"""Seconds between two drains of the writer (the most a crash can lose is one period)."""

SHM_FOLDER = Path("/dev/shm")
"""Where POSIX shared memory lives (Linux)."""

FILE_MARGIN = 1.1
"""Room asked for the result file beyond the samples (HDF5 layout, time axis, timing)."""
FILE_OVERHEAD = 1 << 20
"""Bytes asked for beyond the samples in any case (HDF5 header, events, timing)."""


def _megabytes(size: float) -> str:
    return f"{size / (1 << 20):.1f} MiB"


def check_space(path: Path, size: int) -> None:
    """Refuse a streamed recording of ``size`` bytes that cannot fit, before the run.

    The result file needs ``FILE_MARGIN * size + FILE_OVERHEAD`` bytes on its file system
    (the streamed file and then the complete result beside it); the shared memory ``size``
    in :data:`SHM_FOLDER`; neither may exceed the file-size limit of the process
    (``RLIMIT_FSIZE``, ``ulimit -f``).

    Raises
    ------
    HybridlabError
        Naming what is short, how much is needed and how much there is.
    """
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    needed = int(FILE_MARGIN * size) + FILE_OVERHEAD
    free = shutil.disk_usage(folder).free
    if free < needed:
        raise HybridlabError(
            f"-o {path}: the recording needs {_megabytes(needed)} and {folder} has "
            f"{_megabytes(free)} free"
        )
    if SHM_FOLDER.is_dir():
        shm_free = shutil.disk_usage(SHM_FOLDER).free
        if shm_free < size + FILE_OVERHEAD:
            raise HybridlabError(
                f"the recording needs {_megabytes(size + FILE_OVERHEAD)} of shared memory and "
                f"{SHM_FOLDER} has {_megabytes(shm_free)} free"
            )
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY and limit < needed:
        raise HybridlabError(
            f"-o {path}: the recording needs {_megabytes(needed)} and the file-size limit "
            f"of this process (ulimit -f) is {_megabytes(limit)}"
        )


def _reserve(path: Path, size: int) -> None:
    """Allocate the first ``size`` bytes of file ``path`` (``posix_fallocate``)."""
    fd = os.open(path, os.O_RDWR)
    try:
        os.posix_fallocate(fd, 0, size)
    finally:
        os.close(fd)


class SharedBuffers:
    """``allocate(shape)`` for :func:`~hybridlab.engine.loop.prepare_run`: float64
    arrays in shared memory, whose names a writer process attaches to."""

    def __init__(self) -> None:
        self.blocks: list[tuple[SharedMemory, tuple[int, ...]]] = []

    def __call__(self, shape: tuple[int, ...]) -> np.ndarray:
        size = max(8, 8 * math.prod(shape))
        try:
            block = SharedMemory(create=True, size=size)
        except OSError as err:
            raise HybridlabError(
                f"cannot allocate {_megabytes(size)} of shared memory for the recording "
                f"({err.strerror or err})"
            ) from None
        self.blocks.append((block, shape))
        try:  # reserve the pages now: a full /dev/shm is an error here, not a bus error later
            _reserve(SHM_FOLDER / block.name.lstrip("/"), size)
        except OSError as err:
            self.release()
            raise HybridlabError(
                f"cannot reserve {_megabytes(size)} of shared memory in {SHM_FOLDER} for the "
                f"recording ({err.strerror or err})"
            ) from None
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
    resource_tracker.unregister(block._name, "shared_memory")  # type: ignore[attr-defined]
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
    try:
        _write_stream(path, rec, st, channels, header, every, period)
    finally:
        rec_block.close()
        st_block.close()


def _write_stream(
    path: str,
    rec: np.ndarray,
    st: np.ndarray,
    channels: list[tuple[str, str]],
    header: dict[str, Any],
    every: int,
    period: float,
) -> None:
    """:func:`_drain` on the attached arrays."""
    _, batch, n_max = rec.shape
    written = 0
    with h5py.File(path, "w", libver="latest") as h5:
        for key, value in header.items():
            h5.attrs[key] = value
        h5.attrs["streamed"] = 1
        h5.attrs["record_every"] = every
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
        print("ready", flush=True)  # the file exists and can be read: the run may start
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
        self.path = path
        self._existed = path.exists()
        job = [str(path), recording, status, channels, header, every, period]
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hybridlab.engine.recording", json.dumps(job)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self._failure = ""

    def wait_ready(self, timeout: float = 60.0) -> None:
        """Wait until the writer has created the file (so that a crash of the run from
        its first tick on leaves a readable file).

        Raises
        ------
        HybridlabError
            When the writer ends first (it cannot create the file) or takes ``timeout``.
        """
        assert self.process.stdout is not None
        ready, _, _ = select.select([self.process.stdout], [], [], timeout)
        if ready and self.process.stdout.readline() == b"ready\n":
            return
        if self.process.poll() is None:
            raise HybridlabError(f"the recording writer did not start within {timeout:g} s")
        self.process.wait()
        raise HybridlabError(self.failure() or "the recording writer ended before the run")

    def failure(self) -> str:
        """Why the writer has ended before it was told to (``""``: it runs, or it ended
        normally): its own one line, or the signal that killed it."""
        code = self.process.poll()
        if code is None or code == 0 or self._failure:
            return self._failure
        assert self.process.stderr is not None
        said = self.process.stderr.read().decode(errors="replace").strip().splitlines()
        if code < 0:
            self._failure = f"the recording writer was killed by signal {-code}"
        else:
            self._failure = said[-1] if said else f"the recording writer ended with {code}"
        return self._failure

    def abort(self) -> None:
        """End the writer before the run has started and remove the file it made (a file
        that was there before is left to the command that chose to overwrite it)."""
        self.process.kill()
        self.process.wait()
        if not self._existed:
            self.path.unlink(missing_ok=True)

    def close(self, timeout: float = 30.0) -> None:
        """Let the writer write the rest and close the file; wait for it."""
        assert self.process.stdin is not None
        try:
            self.process.stdin.close()
        except BrokenPipeError:  # it has ended already (see failure())
            pass
        self.process.wait(timeout)


def _main(job: str) -> int:
    """The writer process's entry point: 0, or 1 with one line on stderr when the file
    cannot be written (a full disk, a file-size limit)."""
    path, recording, status, channels, header, every, period = json.loads(job)
    try:
        _drain(
            path,
            (recording[0], tuple(recording[1])),
            (status[0], tuple(status[1])),
            [tuple(c) for c in channels],
            header,
            every,
            period,
        )
    except (OSError, RuntimeError) as err:  # h5py raises either for a file it cannot write
        print(f"the recording writer cannot write {path} ({io_reason(err)})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1]))
