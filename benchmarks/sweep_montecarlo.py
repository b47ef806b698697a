"""A large Monte Carlo of the SDOF IFDL ideal lab (10 s each) keeping only the indices:
runtime, peak memory of all the sweep's processes together, member-ticks per second.

The goal: 10⁵ members within 4 GiB. The memory is the sum of the resident set sizes of
this process and its worker processes, sampled every 0.1 s.

    .venv/bin/python benchmarks/sweep_montecarlo.py [--draws 100000] [--memory 1024]
"""

from __future__ import annotations

import argparse
import tempfile
import threading
import time
import tomllib
from pathlib import Path

import psutil
import tomli_w

from hybridlab.sweep.engines import Processes
from hybridlab.sweep.runner import load_sweep, prepare_plan, run_sweep
from hybridlab.sweep.store import SweepStore

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sweep_ifdl_montecarlo.toml"


class PeakMemory:
    """The largest sum of the RSS of this process and its children, sampled in a thread."""

    def __init__(self, interval: float = 0.1) -> None:
        self.interval = interval
        self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        me = psutil.Process()
        while not self._stop.is_set():
            total = 0
            for process in [me, *me.children(recursive=True)]:
                try:
                    total += process.memory_info().rss
                except psutil.Error:  # ended meanwhile
                    pass
            self.peak = max(self.peak, total)
            self._stop.wait(self.interval)

    def __enter__(self) -> PeakMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=100_000, help="members")
    parser.add_argument("--memory", type=float, default=1024, help="MiB per worker's chunk")
    args = parser.parse_args()
    document = tomllib.loads(EXAMPLE.read_text())
    document["sweep"]["montecarlo"]["draws"] = args.draws
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "montecarlo.toml"
        path.write_text(tomli_w.dumps(document))
        with PeakMemory() as memory:
            started = time.perf_counter()
            sweep = load_sweep(path)
            engine = Processes()
            store = SweepStore(Path(tmp) / "out")
            plan = prepare_plan(sweep, store, engine, memory=args.memory * 2**20)
            try:
                run = run_sweep(sweep, store, engine, plan)
            finally:
                engine.close()
            wall = time.perf_counter() - started
        frame = run.table.frame
        print(
            f"Monte Carlo of the SDOF IFDL ideal lab, {args.draws:,} members × "
            f"{sweep.test.n_steps:,} ticks, indices only, on {engine.name}"
        )
        print(f"  {plan.chunks} chunks of {plan.size} members (--memory {args.memory:g} MiB)")
        print(f"  runtime {wall:.1f} s (chunks {run.seconds:.1f} s)")
        print(f"  peak memory of all processes {memory.peak / 2**30:.2f} GiB (goal <= 4 GiB)")
        print(f"  {run.member_ticks / run.seconds:,.0f} member-ticks/s")
        print(f"  members: {frame['status'].value_counts().to_dict()}")
        print(f"  E_s {frame['E_s'].mean():.4f} ± {frame['E_s'].std():.4f} cm (mean ± std)")


if __name__ == "__main__":
    main()
