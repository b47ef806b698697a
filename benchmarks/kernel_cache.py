"""What the kernel cache compiles: a cold demo, a warm one, and after two kinds of edit.

Runs ``hybridlab run examples/ifdl_sdof_demo.toml`` (0.5 s of test) in subprocesses on a
copy of the package with its own empty cache, and counts the functions numba really
compiles (``numba:compile`` events; a cache load is not one):

1. cold: an empty cache (goal: at most 20 s on 2 cores);
2. warm: the same again (goal: nothing compiled);
3. after a docstring edit of ``devices/specimen.py`` (goal: nothing compiled);
4. after an edit of the body of one specimen kernel (goal: only kernels of modules that
   import ``devices/specimen.py``, directly or through others, are compiled);

then the Monte Carlo of the RTHS benchmark (``examples/rths_benchmark_montecarlo.toml``,
80 members in local worker processes) on an empty cache and again on the filled one (goal:
cold at most 20 s more than warm: the workers load one compilation made before they
start). The seconds are wall time on this machine and the CPU seconds of the demo's
process beside them (a shared machine stretches the first, not the second).

Usage: ``python benchmarks/kernel_cache.py [--no-sweep]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "examples" / "ifdl_sdof_demo.toml"
MONTE_CARLO = ROOT / "examples" / "rths_benchmark_montecarlo.toml"

COUNT = """
import json, sys, time
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        compiled.append(f"{f.__module__}.{f.__qualname__}")
    def on_end(self, ev):
        pass
event.register("numba:compile", Listener())
t0 = time.perf_counter()
from hybridlab.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "seconds": time.perf_counter() - t0, "cpu": time.process_time(),
                  "compiled": compiled}))
"""


def _run(src: Path, cache: Path, out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), HYBRIDLAB_CACHE=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    args = [sys.executable, "-c", COUNT, "run", str(DEMO), "--duration", "0.5 s", "-q"]
    args += ["-o", str(out)]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"the demo run failed: {done.stderr.strip()}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _sweep(src: Path, cache: Path, out: Path) -> float:
    """Wall seconds of the Monte Carlo sweep into ``out`` (the records are looked for
    where the checkout's ``../shared/records`` is, unless ``HYBRIDLAB_RECORDS`` says)."""
    env = dict(os.environ, PYTHONPATH=str(src), HYBRIDLAB_CACHE=str(cache))
    env.setdefault("HYBRIDLAB_RECORDS", str(ROOT.parent / "shared" / "records"))
    env.pop("NUMBA_CACHE_DIR", None)
    args = [sys.executable, "-m", "hybridlab.cli", "sweep", str(MONTE_CARLO), "-q"]
    started = time.perf_counter()
    done = subprocess.run(
        [*args, "-o", str(out)], env=env, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise SystemExit(f"the Monte Carlo sweep failed: {done.stderr.strip()}")
    return time.perf_counter() - started


def _ours(names: list[str]) -> list[str]:
    return sorted({n for n in names if n.startswith("hybridlab")})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-sweep", action="store_true", help="leave out the Monte Carlo")
    sweep = not parser.parse_args().no_sweep
    print(f"hybridlab kernel cache — {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory(prefix="hybridlab-cache-bench-") as tmp:
        src = Path(tmp) / "src"
        shutil.copytree(
            ROOT / "src" / "hybridlab", src / "hybridlab", ignore=shutil.ignore_patterns("*.pyc")
        )
        cache = Path(tmp) / "cache"
        specimen = src / "hybridlab" / "devices" / "specimen.py"
        text = specimen.read_text()
        steps = [
            ("cold (empty cache)", None),
            ("warm", None),
            ("docstring edit", text.replace('"""', '"""An edited docstring line.\n', 1)),
            ("kernel body edit", text.replace("return p[0] * x\n", "return x * p[0]\n", 1)),
        ]
        for i, (name, edit) in enumerate(steps):
            if edit is not None:
                if edit == text:
                    raise SystemExit(f"the {name} found nothing to change in {specimen}")
                specimen.write_text(edit)
            got = _run(src, cache, Path(tmp) / f"run{i}.h5")
            ours = _ours(got["compiled"])
            modules = sorted({n.rsplit(".", 1)[0] for n in ours})
            print(
                f"  {name:20s} {got['seconds']:7.2f} s ({got['cpu']:6.2f} s CPU)  compiled "
                f"{len(ours):3d} package kernels ({len(got['compiled'])} functions with "
                "numba's own)"
            )
            if name == "cold (empty cache)":
                goal = "met" if got["seconds"] <= 20 else "NOT met"
                print(f"  {'':20s} goal: cold demo ≤ 20 s on 2 cores: {goal}")
            elif name in ("warm", "docstring edit"):
                print(f"  {'':20s} goal: nothing compiled: {'met' if not ours else 'NOT met'}")
            else:
                print(f"  {'':20s} recompiled modules: {', '.join(modules)}")
        specimen.write_text(text)
        if sweep:
            cache = Path(tmp) / "sweep-cache"
            cold = _sweep(src, cache, Path(tmp) / "sweep-cold")
            warm = _sweep(src, cache, Path(tmp) / "sweep-warm")
            print(f"  Monte Carlo (80 members) cold {cold:7.2f} s, warm {warm:7.2f} s")
            goal = "met" if cold <= warm + 20.0 else "NOT met"
            print(f"  {'':20s} goal: cold ≤ warm + 20 s: {goal} ({cold - warm:+.1f} s)")


if __name__ == "__main__":
    main()
