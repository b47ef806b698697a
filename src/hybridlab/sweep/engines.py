"""Where the chunks of a sweep run: this process, local processes, or a Dask cluster.

Every engine runs the same :func:`~hybridlab.sweep.evaluate.evaluate` on the same
:class:`~hybridlab.sweep.evaluate.ChunkTask` and yields each chunk's output as soon as it
is finished, so that the sweep writes it at once; the results are identical whichever
engine ran them.

- :class:`InProcess`: one chunk after the other here, the batch's members spread over
  ``threads`` cores;
- :class:`Processes`: one process per core (``spawn``, each with one numba thread), the
  default — on the SDOF IFDL test it is faster than the threads of one batch because the
  building of the members and the summary run in parallel too (``benchmarks/
  sweep_engines.py``). The first chunk's kernels are compiled (or loaded) here before the
  workers start (:func:`~hybridlab.sweep.evaluate.compile_kernels`), so that the workers
  load one compilation from the kernel cache instead of each compiling the same;
- :class:`DaskCluster`: the workers of a ``dask.distributed`` scheduler
  (``tcp://HOST:PORT``), one task per chunk; start them with one thread each
  (``dask worker tcp://HOST:PORT --nthreads 1``), since a compiled batch holds the GIL.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from typing import Protocol

from hybridlab.errors import HybridlabError
from hybridlab.sweep.evaluate import ChunkOutput, ChunkTask, compile_kernels, evaluate

Tasks = Iterable[tuple[int, ChunkTask]]
_LOST = (
    "{what} ended while running a chunk (out of memory?); the finished chunks are kept: "
    "rerun the command to continue, with a smaller --memory if memory ran out"
)


def local_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class Engine(Protocol):
    """What a sweep needs of an engine."""

    name: str
    workers: int
    """Chunks it runs at the same time."""
    threads: int
    """numba threads each chunk's batch runs on."""

    def run(self, tasks: Tasks) -> Iterator[tuple[int, ChunkOutput]]:
        """Run every ``(chunk, task)``; yield ``(chunk, output)`` as each one finishes."""
        ...

    def close(self) -> None:
        """Release the workers."""
        ...


class InProcess:
    """The chunks one after the other in this process, each batch on ``threads`` cores."""

    workers = 1

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads or local_cores()
        self.name = f"this process, {self.threads} numba thread{'s' if self.threads > 1 else ''}"

    def run(self, tasks: Tasks) -> Iterator[tuple[int, ChunkOutput]]:
        for chunk, task in tasks:
            yield chunk, evaluate(task)

    def close(self) -> None:
        pass


class Processes:
    """``workers`` local processes (started with ``spawn``), one chunk and one core each."""

    threads = 1

    def __init__(self, workers: int | None = None) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers or local_cores()
        self.name = f"{self.workers} local processes"
        context = multiprocessing.get_context("spawn")  # numba's threads do not survive fork
        self.pool = ProcessPoolExecutor(self.workers, mp_context=context)

    def run(self, tasks: Tasks) -> Iterator[tuple[int, ChunkOutput]]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        todo = list(tasks)
        if todo:
            compile_kernels(todo[0][1])
        futures = {self.pool.submit(evaluate, task): chunk for chunk, task in todo}
        try:
            for future in as_completed(futures):
                chunk = futures.pop(future)  # dropping the future releases its result
                try:
                    output = future.result()
                except BrokenProcessPool:
                    raise HybridlabError(_LOST.format(what="a worker process")) from None
                yield chunk, output
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskCluster:
    """The workers of the Dask scheduler at ``address`` (``tcp://HOST:PORT``); the
    connection waits as long as Dask's ``distributed.comm.timeouts.connect`` says."""

    threads = 1

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - distributed is a dependency
            raise HybridlabError("--scheduler needs the 'distributed' package") from None
        try:
            self.client = Client(address, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as err:
            raise HybridlabError(
                f"--scheduler {address}: cannot connect ({err}); expected a running Dask "
                "scheduler such as tcp://127.0.0.1:8786"
            ) from None
        threads = sum(self.client.nthreads().values())
        if threads < 1:
            self.client.close()
            raise HybridlabError(f"--scheduler {address}: the scheduler has no workers")
        self.workers = threads
        self.name = f"Dask scheduler {address}, {threads} worker threads"

    def run(self, tasks: Tasks) -> Iterator[tuple[int, ChunkOutput]]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        futures = {self.client.submit(evaluate, task, pure=False): chunk for chunk, task in tasks}
        try:
            for future in as_completed(futures, loop=self.client.loop):
                chunk = futures.pop(future)  # dropping the future releases its result
                try:
                    output = future.result()
                except KilledWorker:
                    raise HybridlabError(_LOST.format(what="Dask workers")) from None
                yield chunk, output
        finally:
            self.client.cancel(list(futures))

    def close(self) -> None:
        self.client.close()
