"""Sweep engines side by side on one Monte Carlo of the SDOF IFDL sine test (10 s each).

Prints the wall time and member-ticks per second of

- one core (this process, one numba thread) — the baseline;
- numba's parallel batch over the cores (this process);
- the local engine (one process per core);
- a Dask cluster of one worker and of two workers (``LocalCluster``, one thread each);

and the ratios local / one core and Dask two workers / one worker (goal on an idle 2-core
machine: at least 1.7 each), after the anatomy of one chunk on one core (the share of its
time outside the compiled loop bounds numba's parallel batch). Every engine is warmed up
first (worker processes started, kernels loaded) on a small sweep; the tables of all
engines must be identical.

    .venv/bin/python benchmarks/sweep_engines.py [--draws 1024] [--chunk 64]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tomllib
from pathlib import Path

import pandas as pd
import tomli_w

from hybridlab.sweep.engines import DaskCluster, InProcess, Processes, local_cores
from hybridlab.sweep.runner import load_sweep, prepare_plan, run_sweep
from hybridlab.sweep.store import SweepStore

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sweep_ifdl_montecarlo.toml"


def _file(folder: Path, draws: int, name: str) -> Path:
    document = tomllib.loads(EXAMPLE.read_text())
    document["sweep"]["montecarlo"]["draws"] = draws
    path = folder / name
    path.write_text(tomli_w.dumps(document))
    return path


def _sweep(engine, path: Path, out: Path, chunk: int) -> tuple[float, float, pd.DataFrame]:
    sweep = load_sweep(path)
    store = SweepStore(out)
    plan = prepare_plan(sweep, store, engine, chunk=chunk, restart=True)
    started = time.perf_counter()
    run = run_sweep(sweep, store, engine, plan)
    return time.perf_counter() - started, run.member_ticks, run.table.frame


def chunk_anatomy(path: Path, size: int) -> None:
    """Where one chunk's time goes on one core: the compiled loop, which numba's parallel
    batch spreads over the cores, and the rest (building the members, allocating and
    filling the recording, the summary), which only separate processes run in parallel.
    Amdahl's law then bounds numba's parallel batch on ``n`` cores by
    ``1 / (s + (1 − s)/n)`` with ``s`` the serial share."""
    import numba

    from hybridlab.engine.executor import run_virtual
    from hybridlab.sweep.evaluate import _build, _summary

    numba.set_num_threads(1)
    sweep = load_sweep(path)
    warm = _build(sweep.task(0, 1, 1), [0])
    run_virtual(warm.method, warm.n_steps)  # kernels loaded before the clock
    task = sweep.task(0, size, 1)
    t0 = time.perf_counter()
    test = _build(task, list(range(size)))
    t1 = time.perf_counter()
    result = run_virtual(test.method, test.n_steps)
    t2 = time.perf_counter()
    _summary(task, result, test.n_steps)
    t3 = time.perf_counter()
    loop = result.timing["wall_time"]
    total = t3 - t0
    serial = (total - loop) / total
    cores = local_cores()
    print(
        f"  one chunk of {size} on one core: build {t1 - t0:.2f} s, run {t2 - t1:.2f} s "
        f"(compiled loop {loop:.2f} s), summary {t3 - t2:.2f} s; outside the loop "
        f"{100 * serial:.0f} % → numba's parallel batch at most "
        f"{1 / (serial + (1 - serial) / cores):.2f}x on {cores} cores"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=1024, help="members of the timed sweep")
    parser.add_argument("--chunk", type=int, default=64, help="members per chunk")
    args = parser.parse_args()
    from distributed import LocalCluster

    cores = local_cores()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        timed = _file(folder, args.draws, "timed.toml")
        warm = _file(folder, 2 * cores, "warm.toml")
        engines = [
            ("one core (1 process, 1 numba thread)", lambda: InProcess(threads=1), None),
            (f"numba parallel batch ({cores} threads)", lambda: InProcess(threads=cores), None),
            (f"local engine ({cores} processes)", lambda: Processes(cores), None),
            ("Dask, 1 worker", None, 1),
            ("Dask, 2 workers", None, 2),
        ]
        times: dict[str, float] = {}
        tables = []
        print(
            f"Monte Carlo of the SDOF IFDL sine test (10 s at 1 ms): {args.draws} members in "
            f"chunks of {args.chunk}, {cores} cores"
        )
        chunk_anatomy(timed, args.chunk)
        for label, make, dask_workers in engines:
            cluster = None
            if dask_workers is not None:
                cluster = LocalCluster(
                    n_workers=dask_workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                engine = DaskCluster(cluster.scheduler_address)
            else:
                engine = make()
            try:
                _sweep(engine, warm, folder / "warm", 1)
                seconds, ticks, frame = _sweep(engine, timed, folder / label, args.chunk)
            finally:
                engine.close()
                if cluster is not None:
                    cluster.close()
            times[label] = seconds
            tables.append(frame)
            print(f"  {label:<40} {seconds:8.2f} s  {ticks / seconds:>12,.0f} member-ticks/s")
        for frame in tables[1:]:
            pd.testing.assert_frame_equal(frame, tables[0], check_exact=True)
        one, numba_parallel, local, dask1, dask2 = times.values()
        print(f"  local engine / one core:           {one / local:5.2f}x  (goal >= 1.7x)")
        print(f"  numba parallel batch / one core:   {one / numba_parallel:5.2f}x")
        print(f"  Dask 2 workers / 1 worker:         {dask1 / dask2:5.2f}x  (goal >= 1.7x)")
        print("  tables of all engines identical")


if __name__ == "__main__":
    main()
