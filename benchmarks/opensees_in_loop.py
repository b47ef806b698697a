"""An OpenSees model in the RTHS loop: its per-tick cost and the rates at which it keeps
real time, side by side with the native substructure in one process.

1. **The 3-DOF frame** (``examples/rths_opensees_frame.toml``, its experimental DOF
   force-imposed, and ``examples/rths_opensees_frame_imposed.toml``, displacement-imposed):
   the real-time executor at 1024 Hz for ``--seconds``, with the timing verdict, the
   tick's p50/p99 and the lateness; then the same test with the native frame
   (``rths_benchmark`` case 1, Newmark), the baseline.
2. **Model size**: shear-building chains of ``n`` DOFs (1 t floors, 2 MN/m stories,
   Rayleigh damping through each spring's damping tangent, one experimental DOF at the
   first floor, ``system('BandSPD')``) as openseespy scripts; for each ``n`` the tick's
   cost in a virtual run (ticks/s, against the native chain's, the ratio) and a real-time
   run at ``--rate`` for ``--seconds``: whether it kept real time. The largest ``n``
   that did is printed last.

Usage::

    .venv/bin/python benchmarks/opensees_in_loop.py [--seconds 10] [--rate 1024] [--cpu 1]
        [--rt-priority 50] [--sizes 3,10,30,100,200,300,500]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import tomllib
from pathlib import Path

from hybridlab.config import prepare
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.realtime import run_realtime
from hybridlab.engine.timing_verdict import TimingCriterion, judge_timing

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FRAME = EXAMPLES / "rths_opensees_frame.toml"
FRAME_IMPOSED = EXAMPLES / "rths_opensees_frame_imposed.toml"

CHAIN = """
import openseespy.opensees as ops
n, m, k, c = {n}, 1000.0, 2.0e6, {c!r}
ops.model("basic", "-ndm", 1, "-ndf", 1)
ops.node(0, 0.0)
ops.fix(0, 1)
ops.uniaxialMaterial("Elastic", 1, k, c)
for i in range(1, n + 1):
    ops.node(i, 0.0)
    ops.mass(i, m)
    ops.element("zeroLength", i, i - 1, i, "-mat", 1, "-dir", 1)
ops.timeSeries("Path", 1, "-dt", dt, "-values", *ground_acceleration, ground_acceleration[-1])
ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
ops.constraints("Plain")
ops.numberer("Plain")
ops.system("BandSPD")
ops.algorithm("Linear")
ops.integrator("Newmark", 0.5, 0.25)
ops.analysis("Transient")
experimental_dofs = [(1, 1)]
response_dofs = [(n, 1)]
"""

TEST = """
[run]
method = "rths"
dt = "{dt!r} s"
integrator = "newmark"
duration = "{seconds} s"

[structure]
{structure}

[specimen]
type = "linear_spring"
stiffness = "1.0e6 N/m"

[lab]
type = "actuator"

[excitation]
type = "sine"
amplitude = "0.5 m/s^2"
frequency = "1 Hz"
duration = "{seconds} s"
"""


def build(structure: str, dt: float, seconds: float, folder: Path):
    """The RTHS test on ``structure`` (its TOML lines) at ``dt`` for ``seconds``."""
    text = TEST.format(dt=dt, seconds=seconds, structure=structure)
    return prepare(tomllib.loads(text), folder).method


def chain_structure(n: int, folder: Path, opensees: bool) -> str:
    """TOML lines of the ``n``-DOF chain: an openseespy script, or the native twin."""
    c = 2.0e6 * 0.002  # a stiffness-proportional damping tangent (N·s/m)
    if opensees:
        script = folder / f"chain_{n}.py"
        script.write_text(CHAIN.format(n=n, c=c))
        return f'type = "opensees"\nscript = "{script}"'
    masses = ", ".join(['"1000 kg"'] * n)
    stiff = ", ".join(['"2.0e6 N/m"'] * n)
    ratios = ", ".join(["0.02"] * n)
    return (
        f'type = "shear_building"\nmasses = [{masses}]\nstiffnesses = [{stiff}]\n'
        f"damping_ratios = [{ratios}]\ndamper_story = 1"
    )


def tick_rate(method) -> float:
    """Ticks per second of a virtual run (the run's own wall time)."""
    result = run_virtual(method)
    return result.n_steps / result.timing["wall_time"]


def paced(method, cpu: int | None, priority: int | None) -> tuple[bool, str, dict[str, float]]:
    """A real-time run: whether it kept real time, the verdict line, its timing."""
    result = run_realtime(method, affinity=cpu, realtime_priority=priority)
    t = result.tick_timing
    verdict = judge_timing(t["lateness"], t["compute"], method.dt, TimingCriterion())
    return verdict.kept, verdict.line(), result.timing | verdict.timing()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=1024.0)
    parser.add_argument("--cpu", type=int, default=None)
    parser.add_argument("--rt-priority", type=int, default=None, help="SCHED_FIFO priority")
    parser.add_argument("--sizes", default="3,10,30,100,200,300,500")
    args = parser.parse_args()
    dt = 1.0 / args.rate
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"1. the 3-DOF frame at {args.rate:g} Hz for {args.seconds:g} s")
        frames = []
        for example in (FRAME, FRAME_IMPOSED):
            config = tomllib.loads(example.read_text())
            config["run"]["dt"] = f"{dt!r} s"
            config["run"]["duration"] = f"{args.seconds} s"
            config["excitation"]["duration"] = f"{args.seconds} s"
            frames.append(prepare(config, EXAMPLES).method)
        native = build('type = "rths_benchmark"\ncase = 1', dt, args.seconds, folder)
        for name, method in (
            ("OpenSees, force-imposed", frames[0]),
            ("OpenSees, displacement-imposed", frames[1]),
            ("native", native),
        ):
            kept, line, t = paced(method, args.cpu, args.rt_priority)
            print(
                f"   {name:30s} tick p50 {t['compute_p50'] * 1e6:6.1f} µs, p99 "
                f"{t['compute_p99'] * 1e6:6.1f} µs; lateness p99 "
                f"{t['lateness_p99'] * 1e6:7.1f} µs; {line}"
            )
        print(f"2. model size: virtual ticks/s and real time at {args.rate:g} Hz")
        print(
            "   n     OpenSees ticks/s   native ticks/s   ratio   OpenSees tick p99"
            "   overruns   longest   kept"
        )
        largest = 0
        for n in (int(s) for s in args.sizes.split(",")):
            short = min(args.seconds, 2.0)
            os_rate = tick_rate(build(chain_structure(n, folder, True), dt, short, folder))
            nat_rate = tick_rate(build(chain_structure(n, folder, False), dt, short, folder))
            test = build(chain_structure(n, folder, True), dt, args.seconds, folder)
            kept, _, t = paced(test, args.cpu, args.rt_priority)
            largest = n if kept else largest
            print(
                f"   {n:<5d} {os_rate:16,.0f}   {nat_rate:14,.0f}   {os_rate / nat_rate:5.3f}"
                f"   {t['compute_p99'] * 1e6:14.1f} µs   {t['overruns']:8.0f}"
                f"   {t['longest_overrun'] * 1e3:5.2f} ms   {'yes' if kept else 'no'}"
            )
        print(f"   the largest chain that kept real time at {args.rate:g} Hz: n = {largest}")
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"   (load average {load})")


if __name__ == "__main__":
    main()
