"""Substructure speed: the 100-DOF linear numerical substructure against openseespy and numpy.

Every figure is measured in this one process run and printed beside the baselines measured
in the same run; the script prints, it asserts nothing. Goals are printed next to the
figures with ``[met]`` or ``[MISSED]``. A rate is the best of several runs (timeit's
convention: on a shared machine interference only slows a run down), with the median
beside it.

The model
---------
A uniform shear building of 100 floors of 1 t, story stiffness chosen for a 0.5 Hz
fundamental (``ω_1 = 2 √(k/m) sin(π / (2(2n + 1)))``), Rayleigh damping of 2 % at the 1st
and 5th modes, the device (the experimental DOF) in story 1, ``dt`` = 1 ms, a 5 gal 0.5 Hz
sine ground motion, 10 s (10 000 steps). The exact first-order-hold map
(``integrator = "exact_foh"``) in hybridlab and in the numpy loop; Newmark's average
acceleration in OpenSees (its linear map has the same size; a hybrid test's loop does not
care which of them it steps).

What is measured
----------------
1. **numpy** — ``z = Φ z + B u`` with ``u = [ẍ_g(t_k), ẍ_g(t_{k+1}), f]``, two ``@``
   products per step in a Python loop (the plain state-space loop), steps/s: the baseline.
2. **openseespy** — the same building as ``zeroLength`` springs between 1-D nodes, the
   Rayleigh damping, ``UniformExcitation`` with the sampled ground motion, ``Newmark 0.5
   0.25``, ``BandSPD``: ``analyze(1, dt)`` and a ``nodeDisp`` read per step from a Python
   loop (as a hybrid test calls it) with ``algorithm Linear`` and with ``Linear
   -factorOnce``, and ``analyze(N, dt)`` in one call. Steps/s.
3. **hybridlab substructure step** — ``substructure_advance`` followed by
   ``device_response`` (what the coupling of RTHS reads each tick), in a compiled loop,
   in the dense and the modal form. Steps/s against (1) and (2).
4. **RTHS ticks** — ``run_virtual`` of an RTHS test of the building with a linear spring
   specimen (10 % of story 1) on the ideal actuator, every floor's displacement and
   velocity recorded each tick: the API path (``RTHSTest`` built in Python, no reference)
   and the test-file path (``[partition] remove_specimen = true``: the numerical
   substructure is the building minus the specimen, and the whole building is stepped
   beside it as the reference). The building of this test is the TOML type
   ``shear_building`` (modal damping, 2 % in every mode). Ticks/s and their ratio (the
   two paths' runs interleaved, so that a change of the machine's load hits both).
5. **Batch** — B = 1000 members of the building (modal form), the compiled step of (3)
   over the members, member-steps/s.
6. **Nonlinear** — the same 100 floors with Bouc–Wen stories (``x_y`` = 5 mm, 5 %
   post-yield stiffness, A = 1, β = γ = ½, n = 2), Rayleigh damping of 2 % at modes 1 and
   2 on the initial stiffness, a 0.5 m/s² 0.5 Hz sine. openseespy on the same model
   (``zeroLength`` elements of its ``BoucWen`` material, as in
   ``tests/integrators/test_nonlinear_against_opensees.py``; ``BandSPD``): Newmark ½/¼ with
   Newton iterations and ``CentralDifference`` (``Linear -factorOnce``), ``analyze(1)`` and
   a ``nodeDisp`` read per step, and ``analyze(N)`` in one call. hybridlab:
   ``nonlinear_advance`` + ``device_response`` in a compiled loop, CR, central difference
   and KR-α (ρ∞ = 1), in the banded form (chosen for this building) and the dense form.
   Steps/s; the goal is ≥ 5× openseespy's fastest ``analyze(1)``-per-step rate.

Run with ``python benchmarks/substructure_speed.py`` (it puts openseespy's bundled BLAS on
the loader path itself, as ``hybridlab opensees`` does).
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from hybridlab.commands.opensees import opensees_environment

try:
    import openseespy.opensees as ops
except (ImportError, RuntimeError):  # the wheel's libblas is not on the loader path yet
    if "HYBRIDLAB_BENCH_REEXEC" in os.environ:
        raise
    env = {**opensees_environment(dict(os.environ)), "HYBRIDLAB_BENCH_REEXEC": "1"}
    os.execve(sys.executable, [sys.executable, *sys.argv], env)

from hybridlab.config import prepare
from hybridlab.devices.hysteretic import BoucWen
from hybridlab.devices.specimen import LinearSpring
from hybridlab.engine.executor import run_virtual
from hybridlab.integrators import ExactDiscretization
from hybridlab.integrators.nonlinear import NonlinearIntegrator, nonlinear_advance, nonlinear_reset
from hybridlab.integrators.nonlinear import device_response as nonlinear_device_response
from hybridlab.integrators.substructure import (
    NumericalSubstructure,
    device_response,
    substructure_advance,
    substructure_reset,
)
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import LinearStructure
from hybridlab.structures.builders import shear_building
from hybridlab.structures.damping import rayleigh_damping
from hybridlab.structures.modal import eigen
from hybridlab.structures.nonlinear import nonlinear_shear_building

FLOORS = 100
FLOOR_MASS = 1000.0  # kg
DT = 1e-3  # s
DURATION = 10.0  # s
BATCH = 1000
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _fmt(rate: float) -> str:
    return f"{rate / 1e3:8.1f} k"


def _goal(ok: bool) -> str:
    return "[met]" if ok else "[MISSED]"


def _best(run: Callable[[], float], repeats: int) -> tuple[float, float]:
    """Best and median of ``repeats`` rates (steps/s) returned by ``run``."""
    rates = [run() for _ in range(repeats)]
    return max(rates), statistics.median(rates)


def story_stiffness() -> float:
    """Uniform story stiffness (N/m) of a 0.5 Hz fundamental."""
    root = 2.0 * math.pi * 0.5 / (2.0 * math.sin(math.pi / (2.0 * (2 * FLOORS + 1))))
    return FLOOR_MASS * root**2


def building() -> tuple[LinearStructure, tuple[float, float]]:
    """The 100-DOF building and its Rayleigh coefficients (α 1/s, β s)."""
    k = np.full(FLOORS, story_stiffness())
    bare = shear_building(FLOOR_MASS, k, device_floors=[1])
    f = eigen(bare)[0]
    c = rayleigh_damping(bare.mass, bare.stiffness, 0.02, f[0], f[4])
    w1, w5 = 2 * np.pi * f[0], 2 * np.pi * f[4]
    beta = 2 * 0.02 / (w1 + w5)
    alpha = beta * w1 * w5
    return shear_building(FLOOR_MASS, k, damping=c, device_floors=[1]), (alpha, beta)


def ground() -> np.ndarray:
    """5 gal, 0.5 Hz sine at the samples (m/s²)."""
    t = np.arange(round(DURATION / DT) + 1) * DT
    return 0.05 * np.sin(2 * np.pi * 0.5 * t)


# ----------------------------------------------------------------------------- 1. numpy


def numpy_loop(integrator: ExactDiscretization, ag: np.ndarray) -> float:
    """Steps/s of ``z = Φ z + B u`` in a Python loop."""
    phi, g0, g1, psi = integrator.maps
    b = np.column_stack([g0, g1, psi])
    z = np.zeros(phi.shape[0])
    u = np.zeros(3)
    steps = ag.size - 1
    start = time.perf_counter()
    for k in range(steps):
        u[0], u[1] = ag[k], ag[k + 1]
        z = phi @ z + b @ u
    return steps / (time.perf_counter() - start)


# ------------------------------------------------------------------------ 2. openseespy


def opensees_model(alpha: float, beta: float, ag: np.ndarray, factor_once: bool) -> None:
    """The building in OpenSees: 1-D nodes, zeroLength springs, Rayleigh, Newmark."""
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    ops.uniaxialMaterial("Elastic", 1, story_stiffness())
    for i in range(1, FLOORS + 1):
        ops.node(i, 0.0)
        ops.mass(i, FLOOR_MASS)
        ops.element("zeroLength", i, i - 1, i, "-mat", 1, "-dir", 1)
    ops.rayleigh(alpha, 0.0, beta, 0.0)
    ops.timeSeries("Path", 1, "-dt", DT, "-values", *ag.tolist())
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandSPD")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear", *(["-factorOnce"] if factor_once else []))
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")


def opensees_per_step(alpha: float, beta: float, ag: np.ndarray, factor_once: bool) -> float:
    """Steps/s of ``analyze(1, dt)`` and a ``nodeDisp`` read per step."""
    opensees_model(alpha, beta, ag, factor_once)
    steps = ag.size - 1
    start = time.perf_counter()
    for _ in range(steps):
        ops.analyze(1, DT)
        ops.nodeDisp(1, 1)
    return steps / (time.perf_counter() - start)


def opensees_one_call(alpha: float, beta: float, ag: np.ndarray) -> float:
    """Steps/s of ``analyze(N, dt)`` in one call (``-factorOnce``)."""
    opensees_model(alpha, beta, ag, True)
    steps = ag.size - 1
    start = time.perf_counter()
    ops.analyze(steps, DT)
    return steps / (time.perf_counter() - start)


# ------------------------------------------------------------- 3. hybridlab substructure


@njit  # not cached: numba would not see a change of the kernels it calls
def _step_loop(p: np.ndarray, s: np.ndarray, ag: np.ndarray, f: np.ndarray) -> float:
    """Every step of the record: advance, then the device's response; returns a checksum."""
    substructure_reset(p, s, ag[0])
    total = 0.0
    for k in range(1, ag.size):
        substructure_advance(p, s, ag[k - 1], ag[k], f)
        total += device_response(p, s, 0)[0]
    return total


@njit
def _batch_loop(p: np.ndarray, s: np.ndarray, ag: np.ndarray, f: np.ndarray) -> float:
    """The members' steps of the record, member after member within each step."""
    total = 0.0
    for b in range(p.shape[0]):
        substructure_reset(p[b], s[b], ag[0])
    for k in range(1, ag.size):
        for b in range(p.shape[0]):
            substructure_advance(p[b], s[b], ag[k - 1], ag[k], f)
            total += device_response(p[b], s[b], 0)[0]
    return total


def substructure_rate(sub: NumericalSubstructure, ag: np.ndarray) -> float:
    """Steps/s (member-steps/s for a batch) of the compiled advance + device response."""
    force = np.array([1.0e3])
    p = sub.parameters
    s = np.zeros((p.shape[0], sub.state_size))
    start = time.perf_counter()
    if p.shape[0] == 1:
        _step_loop(p[0], s[0], ag, force)
    else:
        _batch_loop(p, s, ag, force)
    return p.shape[0] * (ag.size - 1) / (time.perf_counter() - start)


# -------------------------------------------------------------------------- 4. RTHS


def rths_config() -> dict[str, Any]:
    """The RTHS test file of the 100-floor building with its reference structure."""
    k = story_stiffness()
    return {
        "run": {"method": "rths", "dt": "1 ms", "integrator": "exact_foh"},
        "structure": {
            "type": "shear_building",
            "masses": ["1 t"] * FLOORS,
            "stiffnesses": [f"{k:.12g} N/m"] * FLOORS,
            "damping_ratios": ["2 %"] * FLOORS,
            "damper_story": 1,
        },
        "partition": {"remove_specimen": True},
        "specimen": {"type": "linear_spring", "stiffness": f"{0.1 * k:.12g} N/m"},
        "lab": {"type": "actuator"},
        "excitation": {
            "type": "sine",
            "amplitude": "5 gal",
            "frequency": "0.5 Hz",
            "duration": f"{DURATION} s",
        },
    }


def rths_rate(method: Any) -> float:
    """Ticks/s of ``run_virtual`` (wall time of the run loop)."""
    result = run_virtual(method)
    return result.timing["ticks"] / result.timing["wall_time"]


# ---------------------------------------------------------------------- 6. nonlinear

NONLINEAR_AMPLITUDE = 0.5  # m/s², the 0.5 Hz sine of ground()
BOUC_WEN_YIELD = 0.005  # m, yield drift of every story
BOUC_WEN_POST_YIELD = 0.05


def nonlinear_building(form: str, scheme: str) -> NonlinearIntegrator:
    """The 100-floor building of :func:`building` with Bouc–Wen stories (A = 1,
    β = γ = ½, n = 2), Rayleigh damping of 2 % at modes 1 and 2, the device in story 1."""
    k = story_stiffness()
    laws = [BoucWen(k, BOUC_WEN_YIELD, BOUC_WEN_POST_YIELD) for _ in range(FLOORS)]
    structure = nonlinear_shear_building([FLOOR_MASS] * FLOORS, laws, 0.02, device_stories=[1])
    return NonlinearIntegrator(structure, DT, scheme, form=form)


@njit
def _nonlinear_loop(p: np.ndarray, s: np.ndarray, ag: np.ndarray, f: np.ndarray) -> float:
    """Every step of the record: advance, then the device's response; returns a checksum."""
    nonlinear_reset(p, s, ag[0])
    total = 0.0
    for k in range(1, ag.size):
        nonlinear_advance(p, s, ag[k - 1], ag[k], f)
        total += nonlinear_device_response(p, s, 0)[0]
    return total


def nonlinear_rate(integrator: NonlinearIntegrator, ag: np.ndarray) -> float:
    """Steps/s of the compiled nonlinear advance + device response."""
    s = np.zeros(integrator.state_size)
    force = np.array([1.0e3])
    start = time.perf_counter()
    _nonlinear_loop(integrator.parameters, s, ag, force)
    return (ag.size - 1) / (time.perf_counter() - start)


def opensees_nonlinear_model(integrator: NonlinearIntegrator, ag: np.ndarray, scheme: str) -> None:
    """The Bouc–Wen building in OpenSees: ``zeroLength`` elements of its ``BoucWen``
    material (``z`` in metres: ``γ, β`` over ``x_yⁿ``), the same Rayleigh damping; Newmark's
    average acceleration with Newton iterations (``NormDispIncr`` 1e-10) or
    ``CentralDifference`` (no iteration, ``Linear -factorOnce``), ``BandSPD``."""
    structure = integrator.structure
    w = 2 * np.pi * eigen(structure.linearised())[0][:2]
    alpha = 2 * 0.02 * w[0] * w[1] / (w[0] + w[1])
    beta = 2 * 0.02 / (w[0] + w[1])
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for e, law in enumerate(structure.laws):
        k, a, xy, amp, b, g, power = law.parameters()
        ops.node(e + 1, 0.0)
        ops.mass(e + 1, FLOOR_MASS)
        ops.uniaxialMaterial(
            "BoucWen", e + 1, a, k, power, g / xy**power, b / xy**power, amp, 0.0, 0.0, 0.0
        )
        ops.element("zeroLength", e + 1, e, e + 1, "-mat", e + 1, "-dir", 1, "-doRayleigh", 1)
    ops.rayleigh(alpha, 0.0, beta, 0.0)
    ops.timeSeries("Path", 1, "-dt", DT, "-values", *ag.tolist())
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandSPD")
    if scheme == "newmark":
        ops.test("NormDispIncr", 1e-10, 20)
        ops.algorithm("Newton")
        ops.integrator("Newmark", 0.5, 0.25)
    else:  # M + ½hC is constant: factorised once
        ops.algorithm("Linear", "-factorOnce")
        ops.integrator("CentralDifference")
    ops.analysis("Transient")


def opensees_nonlinear_rate(
    integrator: NonlinearIntegrator, ag: np.ndarray, scheme: str, per_step: bool
) -> float:
    """Steps/s of ``analyze(1, dt)`` and a ``nodeDisp`` read per step, or ``analyze(N)``."""
    opensees_nonlinear_model(integrator, ag, scheme)
    steps = ag.size - 1
    start = time.perf_counter()
    if per_step:
        for _ in range(steps):
            ops.analyze(1, DT)
            ops.nodeDisp(1, 1)
    else:
        ops.analyze(steps, DT)
    return steps / (time.perf_counter() - start)


def nonlinear_section(ag: np.ndarray) -> None:
    """Section 6: hybridlab's compiled step against openseespy on the Bouc–Wen building."""
    motion = ag * (NONLINEAR_AMPLITUDE / np.max(np.abs(ag)))
    cr = nonlinear_building("auto", "cr")
    peak = np.max(np.abs(cr.simulate(motion)[0][:, 0]))
    print(
        f"   Bouc–Wen stories (x_y = {BOUC_WEN_YIELD * 1e3:g} mm, a = {BOUC_WEN_POST_YIELD:g}), "
        f"{NONLINEAR_AMPLITUDE:g} m/s² 0.5 Hz sine: peak story-1 drift "
        f"{peak / BOUC_WEN_YIELD:.2f} x_y"
    )
    rates = {}
    for name, scheme, per_step in (
        ("Newmark ½/¼ + Newton, analyze(1) per step", "newmark", True),
        ("CentralDifference, analyze(1) per step", "central-difference", True),
        ("CentralDifference, analyze(N) in one call", "central-difference", False),
    ):
        rates[name], med = _best(
            lambda s=scheme, one=per_step: opensees_nonlinear_rate(cr, motion, s, one), 3
        )
        print(f"   openseespy {name:42s} {_fmt(rates[name])}steps/s ({_fmt(med)})")
    ops.wipe()
    fastest = max(rate for name, rate in rates.items() if "per step" in name)
    for scheme in ("cr", "central-difference", "kr-alpha"):
        for form in ("banded", "dense"):
            integrator = nonlinear_building(form, scheme)
            nonlinear_rate(integrator, motion[:3])  # compile or load the kernels
            rate, med = _best(lambda i=integrator: nonlinear_rate(i, motion), 5)
            print(
                f"   hybridlab {scheme:18s} {form:6s}: {_fmt(rate)}steps/s ({_fmt(med)}) = "
                f"{rate / fastest:5.1f}× openseespy analyze(1)"
                + (f" (goal ≥ 5×) {_goal(rate >= 5 * fastest)}" if form == "banded" else "")
            )


def main() -> None:
    print(f"Substructure speed, load average {os.getloadavg()[0]:.2f}")
    structure, (alpha, beta) = building()
    ag = ground()
    steps = ag.size - 1
    print(
        f"{FLOORS}-DOF shear building, 1 t floors, 0.5 Hz, 2 % Rayleigh (modes 1 and 5), "
        f"dt = {DT * 1e3:g} ms, {steps} steps"
    )
    exact = ExactDiscretization(structure, DT, "foh")

    print("\n1. Plain numpy loop z = Φz + Bu (the baseline)")
    base, med = _best(lambda: numpy_loop(exact, ag), 5)
    print(f"   {_fmt(base)}steps/s (median {_fmt(med)})")

    print("\n2. openseespy (Newmark 0.5/0.25, BandSPD)")
    per_step, med = _best(lambda: opensees_per_step(alpha, beta, ag, False), 3)
    print(f"   analyze(1) per step, Linear:             {_fmt(per_step)}steps/s ({_fmt(med)})")
    once, med = _best(lambda: opensees_per_step(alpha, beta, ag, True), 3)
    print(f"   analyze(1) per step, Linear -factorOnce: {_fmt(once)}steps/s ({_fmt(med)})")
    whole, med = _best(lambda: opensees_one_call(alpha, beta, ag), 3)
    print(f"   analyze(N) in one call:                  {_fmt(whole)}steps/s ({_fmt(med)})")
    ops.wipe()
    fastest_per_step = max(per_step, once)

    print(
        "\n3. hybridlab substructure step (advance + device response, compiled loop; no "
        "energy sums, as numpy and OpenSees compute none)"
    )
    rates = {}
    for form in ("dense", "modal"):
        sub = NumericalSubstructure([exact], 1, form, energy=False)
        substructure_rate(sub, ag[:3])  # compile or load the kernels
        rates[form], med = _best(lambda sub=sub: substructure_rate(sub, ag), 7)
        summed = NumericalSubstructure([exact], 1, form)
        substructure_rate(summed, ag[:3])
        with_energy, _ = _best(lambda sub=summed: substructure_rate(sub, ag), 3)
        print(f"   {form:5s} with the energy balance (the default): {_fmt(with_energy)}steps/s")
        print(
            f"   {form:5s}: {_fmt(rates[form])}steps/s ({_fmt(med)}) = "
            f"{rates[form] / base:5.2f}× numpy, {rates[form] / fastest_per_step:6.1f}× "
            "openseespy analyze(1)"
        )
    auto = NumericalSubstructure([exact], 1).form
    best = rates[auto]
    print(
        f"   form chosen for this building: {auto}; goals: ≥ 10× openseespy per step "
        f"{_goal(best >= 10 * fastest_per_step)}, ≥ 1× numpy (dense) "
        f"{_goal(rates['dense'] >= base)}, modal ≥ 5× numpy {_goal(rates['modal'] >= 5 * base)}"
    )

    print("\n4. RTHS ticks, run_virtual, every floor recorded each tick")
    test_file = prepare(rths_config(), EXAMPLES).method
    api = RTHSTest(
        test_file.integrators,
        test_file.excitation,
        VirtualLab(IdealActuator(DT), LinearSpring(0.1 * story_stiffness())),
    )
    run_virtual(api, 10)
    run_virtual(test_file, 10)
    runs = [(rths_rate(api), rths_rate(test_file)) for _ in range(7)]  # interleaved
    api_rate, med_a = max(r[0] for r in runs), statistics.median(r[0] for r in runs)
    file_rate, med_f = max(r[1] for r in runs), statistics.median(r[1] for r in runs)
    print(
        f"   API path ({api.numerical.form} form, no reference):          "
        f"{_fmt(api_rate)}ticks/s ({_fmt(med_a)}) = {api_rate / fastest_per_step:.1f}× "
        "openseespy analyze(1)"
    )
    print(
        f"   test-file path (remove_specimen, {test_file.reference.form} reference): "
        f"{_fmt(file_rate)}ticks/s ({_fmt(med_f)}) = {file_rate / api_rate:.2f}× the API "
        f"path (goal ≥ 0.8×) {_goal(file_rate >= 0.8 * api_rate)}"
    )

    print(f"\n5. Batch, B = {BATCH}, modal form, the compiled step of 3")
    members = NumericalSubstructure([exact], BATCH, energy=False)
    short = ag[:1001]
    substructure_rate(members, short[:3])
    rate, med = _best(lambda: substructure_rate(members, short), 3)
    print(f"   {_fmt(rate)}member-steps/s ({_fmt(med)}), {rate / rates[members.form]:.2f}× B = 1")

    print("\n6. Nonlinear (Bouc–Wen) 100-DOF shear building against openseespy")
    nonlinear_section(ag)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
