"""Core speed: the compiled IFDL kernels against a plain-Python loop of the same model.

Every figure is measured in this one process run and printed as a ratio against a
baseline measured in the same run; the script prints, it asserts nothing. Goals are
printed next to the figures with ``[met]`` or ``[MISSED]``. The machine may be shared, so
a rate is the best of several runs (timeit's convention: interference only slows a run
down), with the median printed beside it; the load average is printed at both ends.

What is measured
----------------
1. **Baseline** — the idealised IFDL test of ``examples/ifdl_sdof_sine.toml`` written here
   as a plain Python loop over Python floats with numpy's scalar functions (``np.tanh``):
   the SDOF structure (248.53 t, 1 Hz, 2 %) integrated by RK4 with the measured damper
   force held, the shaker force of 000 Eq. (3.6) and the velocity command of Eq. (3.10),
   and an ideal transfer system — the slab of Table 4.1 (24.853 t, 0.55 Hz, 3.86 %) with
   the 2 t shaker, integrated by RK4 with the motor force held and the Gavin damper of
   Eq. (4.6) evaluated at every stage. 10 s at 1 ms; every tick records the same 13
   values the executor records. Its ticks/s is the reference of every ratio below, and
   its response is compared with the compiled run's (same model, so they agree to
   rounding). Its ticks per CPU second (``time.thread_time``) are the reference of the
   CPU-time ratios of sections 2 and 3.
2. **Ideal lab, B = 1** — ``run_virtual`` on ``examples/ifdl_sdof_sine.toml``: ticks/s
   from ``timing["wall_time"]`` (after a warm-up run), the time of
   the first run in this process (kernels loaded from numba's on-disk cache, or compiled
   when it is cold) and the time of a cold first run (compilation from scratch, measured
   in a subprocess with an empty ``HYBRIDLAB_CACHE``). Beside it, the compiled loop alone
   (``run_member`` over the run) in ticks per CPU second: on a shared machine the other
   processes take wall-clock time from both loops unevenly, CPU time much less so.
3. **Shaker lab with sensors** — ``examples/ifdl_sdof_sine_lab.toml``, ticks/s and the
   loop's ticks per CPU second.
4. **Larger structures** — the JDS 8-DOF of ``examples/ifdl_jds_elcentro.toml`` (a sine
   excitation replaces the El Centro record when the record is missing) and a 100-story
   shear building built here, ticks/s.
5. **One tick from Python** — the compiled ``tick`` of the generated run loop called
   from a Python loop, each call timed with ``time.perf_counter_ns``: p50 and p99 (µs),
   next to the same figures for an empty ``@njit`` function of the same 12 arguments
   (the floor set by numba's dispatcher).
6. **Batch** — B = 1, 8, 64, 256, 1000 members of the ideal lab (``specimen.f0_b`` spread
   over 1.0–1.2 kN): member-ticks/s, the ratio of the B = 1000 rate to
   ``os.cpu_count()`` × the B = 1 rate, and, in one subprocess per batch size (its own
   ``ru_maxrss``), the
   peak memory against the recorded data (sum of the result's signal ``nbytes``) plus the
   baseline of a subprocess that imports hybridlab and prepares the B = 1 test without
   running it. The subprocesses are started through ``sh`` so that they do not inherit
   this process's ``ru_maxrss`` (Linux keeps it over ``fork`` and ``exec``).

Run with ``make bench`` or ``python benchmarks/core_speed.py``.
"""

from __future__ import annotations

import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from hybridlab._kernel_cache import kernel_dir
from hybridlab.config import load_test, prepare
from hybridlab.devices import GavinMRDamper
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.loop import prepare_run

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
IDEAL = EXAMPLES / "ifdl_sdof_sine.toml"
SEED_LAW = {"lab": {"washout": "0 Hz"}, "limits": {"preset": "none"}}
"""000's drive law as the plain-Python baseline has it: the example's stroke centring off,
and with it the rig's limits (the seed law's stroke drifts past them in 10 s)."""
SHAKER_LAB = EXAMPLES / "ifdl_sdof_sine_lab.toml"
JDS = EXAMPLES / "ifdl_jds_elcentro.toml"
BATCHES = (1, 8, 64, 256, 1000)
BATCH_DURATION = 10.0  # s of the sine test for every batch size
STORIES = 100


# ----------------------------------------------------------------------------- helpers


def _fmt(value: float) -> str:
    """A rate with an SI prefix: 954 k, 1.23 M."""
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(value) >= scale:
            return f"{value / scale:.3g} {prefix}"
    return f"{value:.3g} "


def _goal(ok: bool) -> str:
    return "[met]" if ok else "[MISSED]"


def _read(path: Path) -> dict[str, Any]:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _rates(method: Any, repeats: int) -> list[float]:
    """Ticks/s (member-ticks/s for a batch) of ``repeats`` runs of ``run_virtual``."""
    rates = []
    for _ in range(repeats):
        result = run_virtual(method)
        rates.append(result.timing["member_ticks"] / result.timing["wall_time"])
    return rates


def loop_cpu_rates(method: Any, repeats: int) -> list[float]:
    """Ticks per CPU second of the compiled loop alone: ``run_member`` over the whole run
    of member 0, timed with ``time.thread_time``. Other processes on a shared machine take
    the wall clock from a run but little of its CPU time, so this ratio to the baseline's
    CPU rate is the steadier one there."""
    rates = []
    for _ in range(repeats):
        run = prepare_run(method)
        start = time.thread_time()
        run.loop.run_member(0, 0, method.n_steps, 1, *run.arrays)
        rates.append(method.n_steps / (time.thread_time() - start))
    return rates


def _cpu_line(method: Any, base_cpu: float) -> str:
    rates = loop_cpu_rates(method, 15)
    rate = max(rates)
    return (
        f"   the compiled loop alone: {_fmt(rate)}ticks per CPU second ({_spread(rates)}) "
        f"= {rate / base_cpu:.1f}× the baseline's"
    )


def _spread(rates: list[float]) -> str:
    return f"best of {len(rates)}; median {_fmt(statistics.median(rates))}"


def batch_config(batch: int, duration: float = BATCH_DURATION) -> dict[str, Any]:
    """The ideal lab with ``batch`` Gavin dampers, ``f0_b`` spread over 1.0–1.2 kN."""
    config = _read(IDEAL)
    config["specimen"]["f0_b"] = [f"{v:.6f} kN" for v in np.linspace(1.0, 1.2, batch)]
    config["excitation"]["duration"] = f"{duration} s"
    return config


def shear_building_config(stories: int) -> dict[str, Any]:
    """A uniform ``stories``-story shear building, 0.5 Hz fundamental, damper in story 1."""
    mass = 500e3  # kg per floor
    omega_1 = 2.0 * math.pi * 0.5
    # uniform shear building: ω_j = 2 √(k/m) sin((2j − 1) π / (2 (2n + 1)))
    root = omega_1 / (2.0 * math.sin(math.pi / (2.0 * (2 * stories + 1))))
    stiffness = mass * root**2
    config = _read(IDEAL)
    config["structure"] = {
        "type": "shear_building",
        "masses": [f"{mass / 1e3} t"] * stories,
        "stiffnesses": [f"{stiffness / 1e3:.9g} kN/m"] * stories,
        "damping_ratios": ["2 %"] * stories,
        "damper_story": 1,
    }
    config["excitation"] = {
        "type": "sine",
        "amplitude": "5 gal",
        "frequency": "0.5 Hz",
        "duration": "10 s",
    }
    return config


# ----------------------------------------------------------------------------- 1. baseline


def python_baseline(ag: list[float], dt: float) -> tuple[float, float, list[tuple[float, ...]]]:
    """The idealised IFDL SDOF test as a plain Python loop; returns (wall time, CPU time of
    this thread, records), in s.

    Tick ``k`` as in :func:`hybridlab.methods.ifdl.ifdl_step` and the ideal rig: the
    structure is advanced ``t_{k−1} → t_k`` by RK4 with the damper force measured at tick
    ``k − 1`` held (ground acceleration linearly interpolated), Eq. (3.6) and (3.10) give
    the shaker force and velocity command, and the slab is advanced by RK4 with that force
    held. Records the executor's 13 channels per tick.
    """
    damper = GavinMRDamper.eq_4_6()
    f0_a, f0_b = float(damper.f0_a), float(damper.f0_b)
    d0, v0, k0, c0 = float(damper.d0), float(damper.v0), float(damper.k0), float(damper.c0)
    current = 0.0
    # structure, 000 Table 5.5
    m = 248.53e3
    w = 2.0 * math.pi * 1.0
    k = m * w * w
    c = 2.0 * 0.02 * m * w
    # slab (000 Table 4.1) and shaker mass (Table 2.7)
    m_s = 24.853e3
    w_s = 2.0 * math.pi * 0.55
    h_s = 0.0386
    k_s = m_s * w_s * w_s
    c_s = 2.0 * h_s * w_s * m_s
    m_e = 2.0e3
    h = dt
    y0 = f0_a * current + f0_b

    def damper_force(x: float, v: float) -> float:  # 000 Eq. (4.1) with (4.3)
        return y0 * np.tanh(x / d0 + v / v0) + k0 * x + c0 * v

    def slab_acc(x: float, v: float, load: float) -> float:  # 000 Eq. (3.3a)
        return (load - c_s * v - k_s * x - damper_force(x, v)) / m_s

    x = v = 0.0
    a = -ag[0]
    x_s = v_s = a_s = x_e = v_e = f_m = f_d = 0.0
    v_cmd = 0.0
    rows: list[tuple[float, ...]] = []
    append = rows.append
    start = time.perf_counter()
    cpu = time.thread_time()
    for n in range(len(ag)):
        g1 = ag[n]
        if n > 0:  # structure t_{n−1} → t_n, f_d(n−1) held
            g0 = ag[n - 1]
            gm = 0.5 * (g0 + g1)
            k1x = v
            k1v = -(c * v + k * x + f_d) / m - g0
            x2, v2 = x + 0.5 * h * k1x, v + 0.5 * h * k1v
            k2x = v2
            k2v = -(c * v2 + k * x2 + f_d) / m - gm
            x3, v3 = x + 0.5 * h * k2x, v + 0.5 * h * k2v
            k3x = v3
            k3v = -(c * v3 + k * x3 + f_d) / m - gm
            x4, v4 = x + h * k3x, v + h * k3v
            k4x = v4
            k4v = -(c * v4 + k * x4 + f_d) / m - g1
            x = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            v = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            a = -(c * v + k * x + f_d) / m - g1
        f = -m_s * (a + 2.0 * h_s * w_s * v + w_s * w_s * x) - f_d  # Eq. (3.6)
        v_cmd = v_cmd + h * (f / m_e - a_s)  # Eq. (3.10), a_s measured at n − 1
        # ideal transfer system: slab RK4 with the motor force held (load −f)
        load = -f
        xs0, vs0 = x_s, v_s
        k1x = v_s
        k1v = slab_acc(x_s, v_s, load)
        x2, v2 = x_s + 0.5 * h * k1x, v_s + 0.5 * h * k1v
        k2x = v2
        k2v = slab_acc(x2, v2, load)
        x3, v3 = x_s + 0.5 * h * k2x, v_s + 0.5 * h * k2v
        k3x = v3
        k3v = slab_acc(x3, v3, load)
        x4, v4 = x_s + h * k3x, v_s + h * k3v
        k4x = v4
        k4v = slab_acc(x4, v4, load)
        x_s = x_s + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v_s = v_s + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        f_d = damper_force(x_s, v_s)
        a_s = (load - c_s * v_s - k_s * x_s - f_d) / m_s
        # shaker relative motion, Eq. (3.3b) integrated over the sample
        x_e = x_e + v_e * h + f * h * h / (2.0 * m_e) - (x_s - xs0 - vs0 * h)
        v_e = v_e + f * h / m_e - (v_s - vs0)
        f_m = f
        append((g1, x, v, a, v_cmd, x_s, v_s, a_s, f_d, current, f_m, v_e, x_e))
    return time.perf_counter() - start, time.thread_time() - cpu, rows


# ----------------------------------------------------------------------------- 5. one tick


@njit
def _empty_tick(k, scale, b, mp, ms, ag, lp, ls, command, measured, truth, out):
    """Does nothing: the dispatch cost of a 12-argument call from Python."""
    return None


def tick_latencies(method: Any, function: Any = None) -> np.ndarray:
    """Nanoseconds of each tick from Python: the real-time loop's three compiled pieces
    (method step, exchange, recording and limits), or ``function`` with the 12 arguments."""

    def run(calls: int) -> np.ndarray:
        prep = prepare_run(method)
        (mp, ms, ag, lp, ls, command, measured, truth, out, rec, sensed, limit_channel,
         limit_rate, limit_value, limit_last, stop, status) = prep.arrays  # fmt: skip
        begin, side, end = prep.loop.begin_tick, prep.loop.side_tick, prep.loop.end_tick
        times = np.empty(calls, dtype=np.int64)
        clock = time.perf_counter_ns
        for k in range(calls):
            t0 = clock()
            if function is not None:
                function(k, 1.0, 0, mp, ms, ag, lp, ls, command, measured, truth, out)
            else:
                scale = begin(k, 0, mp, ms, ag, command, measured, out, stop, status)
                side(k, scale, 0, lp, ls, command, measured, truth)
                end(k, scale, 0, 1, command, measured, truth, out, rec, sensed, limit_channel,
                    limit_rate, limit_value, limit_last, status)  # fmt: skip
            times[k] = clock() - t0
        return times

    run(1)  # load / compile
    return run(method.n_steps)


# ----------------------------------------------------------------------------- subprocesses


def _maxrss() -> int:
    """Peak resident set of this process, ``ru_maxrss`` (bytes; Linux reports kB)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024


def _vmhwm() -> int:
    """The kernel's high-water mark of this process's own memory map (bytes; 0 if unknown)."""
    try:
        text = Path("/proc/self/status").read_text()
    except OSError:
        return 0
    return int(text.split("VmHWM:")[1].split()[0]) * 1024 if "VmHWM:" in text else 0


def _member_run(batch: int) -> None:
    """Subprocess: one run of ``batch`` members (0: prepare B = 1 only); print JSON."""
    if batch == 0:
        prepare(batch_config(1), EXAMPLES)
        print(json.dumps({"maxrss": _maxrss(), "vmhwm": _vmhwm()}))
        return
    test = prepare(batch_config(batch), EXAMPLES)
    result = run_virtual(test.method)
    recorded = sum(v.nbytes for v in result.signals.values())
    print(json.dumps({"maxrss": _maxrss(), "vmhwm": _vmhwm(), "recorded": recorded}))


def _cold_compile() -> None:
    """Subprocess with an empty kernel cache: time of the first and second B = 1 run."""
    test = load_test(IDEAL, SEED_LAW)
    t0 = time.perf_counter()
    run_virtual(test.method)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_virtual(test.method)
    second = time.perf_counter() - t0
    print(json.dumps({"first": first, "second": second}))


def _subprocess(*args: str, env: dict[str, str] | None = None) -> dict[str, Any]:
    """Run this file with ``args`` in a fresh interpreter; its last stdout line as JSON.

    Started through ``sh``, which forks it: Linux carries ``ru_maxrss`` over ``fork`` and
    ``exec``, so a direct child of this (large) process would report this process's peak.
    """
    command = ["/bin/sh", "-c", '"$0" "$@"; exit $?', sys.executable, __file__, *args]
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr else "failed"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def section_baseline(ideal: Any, compiled: Any) -> tuple[float, float, float]:
    """1. The plain-Python baseline; returns (ticks/s, µs per tick, ticks per CPU second)."""
    ag = ideal.method.excitation[0].tolist()
    walls, cpus = [], []
    rows: list[tuple[float, ...]] = []
    for _ in range(5):
        wall, cpu, rows = python_baseline(ag, ideal.method.dt)
        walls.append(wall)
        cpus.append(cpu)
    rates = [len(ag) / w for w in walls]
    rate = max(rates)
    cpu_rate = len(ag) / min(cpus)
    ref = np.array(rows).T
    columns = {"structure_displacement": 1, "slab_displacement": 5, "damper_force": 8}
    worst = max(
        float(np.max(np.abs(compiled[name][0] - ref[j])) / np.max(np.abs(ref[j])))
        for name, j in columns.items()
    )
    print()
    print("1. Baseline: plain Python loop, idealised IFDL SDOF (ifdl_sdof_sine), 10 s at 1 ms")
    print(
        f"   {_fmt(rate)}ticks/s ({1e6 / rate:.2f} µs/tick; {_spread(rates)}; {len(ag)} ticks)"
        "  (the reference of every ratio)"
    )
    print(
        f"   same model as the compiled run: max |Δ|/peak = {worst:.1e} over the structure "
        "and slab displacements and the damper force"
    )
    print(f"   {_fmt(cpu_rate)}ticks per CPU second (best of 5, this thread's CPU time)")
    return rate, 1e6 / rate, cpu_rate


def section_single(
    ideal: Any, first_run: float, cache_entries: int, base: float, base_cpu: float
) -> float:
    """2. The ideal lab, B = 1; returns its ticks/s."""
    rates = _rates(ideal.method, 15)
    rate = max(rates)
    print()
    print("2. Ideal lab, B = 1 (examples/ifdl_sdof_sine.toml), run_virtual")
    ok = rate / base >= 15 and rate >= 1.2e6
    print(
        f"   {_fmt(rate)}ticks/s ({_spread(rates)}) = {rate / base:.1f}× the baseline  "
        f"(goal ≥ 15× and ≥ 1.2 M ticks/s) {_goal(ok)}"
    )
    print(_cpu_line(ideal.method, base_cpu))
    eight = prepare(batch_config(8, 0.1), EXAMPLES)
    t0 = time.perf_counter()
    run_virtual(eight.method)
    first_batch = time.perf_counter() - t0
    state = f"{cache_entries} cached kernels found" if cache_entries else "cache was empty"
    warm = ideal.n_steps / rate
    print(
        f"   first run in this process: {first_run:.2f} s ({state}) = {first_run / warm:.0f}× "
        f"a warm run; first B = 8 run (members on threads): {first_batch:.2f} s"
    )
    with tempfile.TemporaryDirectory(prefix="hybridlab-cold-") as folder:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env["HYBRIDLAB_CACHE"] = folder
        cold = _subprocess("--cold-compile", env=env)
    if "error" in cold:
        print(f"   cold compile: subprocess failed ({cold['error']})")
    else:
        print(
            f"   cold first run (empty kernel cache, subprocess): {cold['first']:.2f} s "
            f"compile + run = {cold['first'] / warm:.0f}× a warm run (its second run: "
            f"{cold['second'] * 1e3:.1f} ms)"
        )
    return rate


def section_lab(lab: Any, base: float, base_cpu: float) -> None:
    """3. The shaker lab with sensors."""
    run_virtual(lab.method)
    rates = _rates(lab.method, 15)
    rate = max(rates)
    print()
    print("3. Shaker lab with sensors (examples/ifdl_sdof_sine_lab.toml), B = 1, run_virtual")
    print(
        f"   {_fmt(rate)}ticks/s ({_spread(rates)}) = {rate / base:.1f}× the baseline  "
        f"(goal ≥ 4×) {_goal(rate / base >= 4)}"
    )
    print(_cpu_line(lab.method, base_cpu))


def section_structures(base: float) -> None:
    """4. JDS 8-DOF and a 100-story shear building."""
    print()
    print("4. Larger structures, ideal lab, B = 1, run_virtual")
    config = _read(JDS)
    record = (JDS.parent / config["excitation"]["path"]).resolve()
    if record.is_file():
        what = f"El Centro record {record.name}"
    else:
        what = f"a 1.75 Hz, 30 gal, 30 s sine (record {record} is missing)"
        config["excitation"] = {
            "type": "sine",
            "amplitude": "30 gal",
            "frequency": "1.75 Hz",
            "duration": "30 s",
        }
    jds = prepare(config, JDS.parent)
    run_virtual(jds.method)
    rates = _rates(jds.method, 7)
    rate = max(rates)
    print(
        f"   JDS 8-DOF (ifdl_jds_elcentro.toml, {what}, {jds.n_steps} ticks): "
        f"{_fmt(rate)}ticks/s ({_spread(rates)}) = {rate / base:.1f}× the SDOF baseline  "
        "(no goal)"
    )
    tall = prepare(shear_building_config(STORIES), EXAMPLES)
    run_virtual(tall.method, 10)
    runs = [run_virtual(tall.method) for _ in range(3)]
    rates = [r.timing["ticks"] / r.timing["wall_time"] for r in runs]
    rate = max(rates)
    events = [e.message for e in runs[0].events]
    note = f"; events: {events}" if events else ""
    print(
        f"   {STORIES}-story shear building (0.5 Hz, 2 %, damper in story 1, 5 gal 0.5 Hz "
        f"sine, 10 s, {tall.n_steps} ticks): {_fmt(rate)}ticks/s ({_spread(rates)}) = "
        f"{rate / base:.2f}× the SDOF baseline  (no goal){note}"
    )


def section_tick(ideal: Any, lab: Any, base_tick_us: float) -> None:
    """5. One compiled tick called from Python."""
    print()
    print("5. One compiled tick called from Python (perf_counter_ns around each call)")
    floor = tick_latencies(ideal.method, _empty_tick)
    p50, p99 = np.percentile(floor, [50, 99]) / 1e3
    print(
        f"   empty @njit function, same 12 arguments (dispatch floor): p50 {p50:.2f} µs, "
        f"p99 {p99:.2f} µs ({floor.size} calls)"
    )
    for label, test, goal in (("ideal lab", ideal, None), ("shaker lab", lab, 20.0)):
        times = tick_latencies(test.method)
        p50, p99 = np.percentile(times, [50, 99]) / 1e3
        text = f"(goal p99 ≤ {goal:.0f} µs) {_goal(p99 <= goal)}" if goal else "(no goal)"
        print(
            f"   {label}: p50 {p50:.2f} µs, p99 {p99:.2f} µs, max {times.max() / 1e3:.0f} µs; "
            f"p50 = {p50 / base_tick_us:.2f}× the baseline's {base_tick_us:.2f} µs/tick "
            f"{text}"
        )


def section_batch(base: float) -> None:
    """6. Batch sizes: member-ticks/s, scaling over the CPUs, peak memory."""
    cpus = os.cpu_count() or 1
    print()
    print(
        f"6. Batch over specimen.f0_b (1.0–1.2 kN), ideal lab, {BATCH_DURATION:g} s each, "
        "run_virtual"
    )
    rates_of: dict[int, float] = {}
    for batch in BATCHES:
        test = prepare(batch_config(batch), EXAMPLES)
        repeats = 9 if batch <= 8 else (3 if batch <= 256 else 2)
        rates = _rates(test.method, repeats)
        rates_of[batch] = max(rates)
        print(
            f"   B = {batch:4d}: {_fmt(rates_of[batch])}member-ticks/s ({_spread(rates)}) "
            f"= {rates_of[batch] / base:.1f}× the baseline, "
            f"{rates_of[batch] / rates_of[1]:.2f}× B = 1"
        )
        del test
    big = BATCHES[-1]
    scaling = rates_of[big] / (cpus * rates_of[1])
    print(
        f"   B = {big} rate / ({cpus} CPUs × B = 1 rate) = {scaling:.2f}  (goal ≥ 0.9) "
        f"{_goal(scaling >= 0.9)}"
    )
    base_mem = _subprocess("--member-run", "0")
    if "error" in base_mem:
        print(f"   memory: baseline subprocess failed ({base_mem['error']})")
        return
    mib = 2.0**20
    floor = base_mem["maxrss"]
    print(
        "   peak memory, one subprocess each (ru_maxrss): interpreter baseline (import + "
        f"prepare B = 1, no run) {floor / mib:.0f} MiB"
    )
    for batch in BATCHES:
        got = _subprocess("--member-run", str(batch))
        if "error" in got:
            print(f"   B = {batch:4d}: subprocess failed ({got['error']})")
            continue
        peak, recorded = got["maxrss"], got["recorded"]
        check = "" if abs(got["vmhwm"] - peak) <= 0.02 * peak else f" (VmHWM {got['vmhwm']})"
        line = (
            f"   B = {batch:4d}: peak {peak / mib:6.0f} MiB{check}, recorded {recorded / mib:6.1f}"
            f" MiB; peak − baseline = {(peak - floor) / mib:6.1f} MiB = "
            f"{(peak - floor) / recorded:5.2f}× recorded"
        )
        budget = 1.3 * recorded + floor
        line += f"; peak / (1.3 × recorded + baseline) = {peak / budget:.2f}"
        if batch == big:
            line += f"  (goal ≤ 1) {_goal(peak <= budget)}"
        else:
            line += "  (goal only at B = 1000)"
        print(line)


def main() -> None:
    t_script = time.perf_counter()
    print(
        f"hybridlab core speed — {os.cpu_count()} CPUs, 1 ms ticks; load average at start "
        f"{os.getloadavg()[0]:.2f}"
    )
    print("(every ratio is against the plain-Python baseline of section 1 of this run; rates")
    print(" are the best of several runs, the medians beside them, as the machine is shared)")
    cache_entries = sum(1 for _ in (kernel_dir() / "numba").rglob("*.nbi"))
    ideal = load_test(IDEAL, SEED_LAW)
    t0 = time.perf_counter()
    compiled = run_virtual(ideal.method)  # the warm-up run: kernels loaded or compiled
    first_run = time.perf_counter() - t0
    base, base_tick_us, base_cpu = section_baseline(ideal, compiled)
    section_single(ideal, first_run, cache_entries, base, base_cpu)
    lab = load_test(SHAKER_LAB)
    section_lab(lab, base, base_cpu)
    section_structures(base)
    section_tick(ideal, lab, base_tick_us)
    section_batch(base)
    print()
    print(
        f"whole benchmark: {time.perf_counter() - t_script:.0f} s; load average at the end "
        f"{os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--member-run":
        _member_run(int(sys.argv[2]))
    elif len(sys.argv) == 2 and sys.argv[1] == "--cold-compile":
        _cold_compile()
    else:
        main()
