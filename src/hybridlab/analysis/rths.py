"""Analysis of actuator RTHS: the critical delay, delay estimates and the benchmark criteria.

**Critical delay of a split SDOF.** With the mass ``m`` and damping ``c`` numerical, a
numerical stiffness ``k_n`` and a specimen spring ``k_e`` reached through a pure delay
``τ``, the characteristic equation is ``m s² + c s + k_n + k_e e^{−sτ} = 0``. On the
imaginary axis ``s = jω``::

    k_n − m ω² + k_e cos ωτ = 0,     c ω − k_e sin ωτ = 0
    ⇒  m² ω⁴ + (c² − 2 m k_n) ω² + k_n² − k_e² = 0,
       ωτ = atan2(c ω, m ω² − k_n) + 2π n.

A root ``ω₊`` (the larger) crosses into the right half-plane as ``τ`` grows, ``ω₋`` (the
smaller, present only when ``k_e < k_n``) crosses back (Cooke & van den Driessche 1986).
With ``k_e ≥ k_n`` only ``ω₊`` exists: every ``τ`` beyond the first crossing is unstable.
With ``k_e < k_n`` both exist when ``k_e² ≥ c² k_n/m − c⁴/(4m²)`` — about
``k_e/k ≥ 2ζ`` — and stability may return between a stabilising crossing and the next
destabilising one; below that there is no crossing: stable at any delay.

**Benchmark criteria** J1–J9 exactly as the benchmark's distributed code computes them
(``../shared/benchmarks/rths_benchmark.md`` "Evaluation criteria"), from ``x_m`` the
measured specimen displacement, ``y_i`` the numerical floor displacements and ``r_i`` the
reference structure's (``x_m`` is the exact displacement when the lab has no displacement
sensor). The recording holds at sample ``k`` the sensor reading at the end
of tick ``k`` (time ``t_{k+1}``, docs/engine.md "The clock"); ``x_m`` is shifted by one
sample so that every signal is taken at the same instant (``x_m(t_0) = 0``, at rest).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import scipy.signal

from hybridlab.analysis.criteria import CriteriaSet, register
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

J_UNITS = {"J1": "ms", **{f"J{i}": "%" for i in range(2, 10)}}
J_DESCRIPTIONS = {
    "J1": "tracking delay: lag of the best correlation of x_m with y1 (0.1 ms)",
    "J2": "tracking error, 100·std(x_m − y1)/std(y1)",
    "J3": "peak tracking error, 100·max|x_m − y1|/max|y1|",
    "J4": "floor 1 error vs the reference, 100·std(x_m − r1)/std(r1)",
    "J5": "floor 1 peak error vs the reference, 100·max|x_m − r1|/max|r1|",
    "J6": "floor 2 error vs the reference, 100·std(y2 − r2)/std(r2)",
    "J7": "floor 3 error vs the reference, 100·std(y3 − r3)/std(r3)",
    "J8": "floor 2 peak error vs the reference, 100·max|y2 − r2|/max|r2|",
    "J9": "floor 3 peak error vs the reference, 100·max|y3 − r3|/max|r3|",
}
MAX_LAG = 50
"""Lags ``j = 0 … 49`` samples searched by J1."""


def crossings(
    mass: float, damping: float, k_numerical: float, k_specimen: float
) -> list[tuple[float, float, bool]]:
    """The imaginary-axis crossing frequencies of the module docstring.

    Parameters
    ----------
    mass, damping, k_numerical, k_specimen
        ``m`` (kg), ``c`` (N·s/m), ``k_n`` and ``k_e`` (N/m).

    Returns
    -------
    list of (ω, θ, destabilising)
        ``ω`` (rad/s) with ``θ = atan2(cω, mω² − k_n)`` in ``(0, π]`` (rad): the crossings
        happen at ``τ = (θ + 2πn)/ω``; ``destabilising`` for ``ω₊``. Empty when there is
        none.
    """
    m, c, kn, ke = mass, damping, k_numerical, abs(k_specimen)
    b = c * c - 2.0 * m * kn
    disc = b * b - 4.0 * m * m * (kn * kn - ke * ke)
    if disc < 0.0:
        return []
    out = []
    for sign in (1.0, -1.0):
        w2 = (-b + sign * math.sqrt(disc)) / (2.0 * m * m)
        if w2 > 0.0 and (sign > 0.0 or kn > ke):
            w = math.sqrt(w2)
            out.append((w, math.atan2(c * w, m * w2 - kn), sign > 0.0))
        if sign > 0.0 and disc == 0.0:
            break
    return out


def critical_delay(mass: float, damping: float, k_numerical: float, k_specimen: float) -> float:
    """The smallest destabilising delay ``τ_c = θ₊/ω₊`` (s) of the module docstring;
    ``inf`` when there is no crossing (stable at any delay)."""
    for w, theta, destabilising in crossings(mass, damping, k_numerical, k_specimen):
        if destabilising:
            return theta / w
    return math.inf


def stability_windows(
    mass: float, damping: float, k_numerical: float, k_specimen: float, up_to: float
) -> list[tuple[float, float]]:
    """Delay intervals ``[τ₀, τ₁)`` (s) up to ``up_to`` in which the split SDOF is stable.

    Counts the roots in the right half-plane from the crossings: ``+2`` at each
    destabilising crossing ``(θ₊ + 2πn)/ω₊``, ``−2`` at each stabilising one
    ``(θ₋ + 2πn)/ω₋`` (stable at ``τ = 0`` for positive ``m, c, k_n + k_e``).
    """
    events = []
    for w, theta, destabilising in crossings(mass, damping, k_numerical, k_specimen):
        n = 0
        while (theta + 2.0 * math.pi * n) / w <= up_to:
            events.append(((theta + 2.0 * math.pi * n) / w, 2 if destabilising else -2))
            n += 1
    events.sort()
    windows, start, unstable = [], 0.0, 0
    for tau, change in events:
        if unstable == 0:
            windows.append((start, tau))
        unstable = max(0, unstable + change)
        if unstable == 0:
            start = tau
    if unstable == 0:
        windows.append((start, up_to))
    return windows


def growth_rate(t: np.ndarray, x: np.ndarray, period: float, skip: float = 0.0) -> float:
    """Growth rate ``σ`` (1/s) of an oscillation: the slope of the least-squares line
    through the log of its per-period peaks ``max|x|`` after ``skip`` (s);
    ``x ∝ e^{σt}`` gives ``σ``."""
    keep = t >= skip
    t, x = t[keep], np.abs(x[keep])
    n = int((t[-1] - t[0]) // period)
    if n < 3:
        raise DataFileError(f"{n} periods of {period} s: too short to fit a growth rate")
    edges = t[0] + period * np.arange(n + 1)
    idx = np.searchsorted(t, edges)
    peaks_t, peaks = [], []
    for a, b in itertools.pairwise(idx):
        i = a + int(np.argmax(x[a:b]))
        peaks_t.append(t[i])
        peaks.append(x[i])
    return float(np.polyfit(peaks_t, np.log(peaks), 1)[0])


def split_sdof_growth_rates(
    mass: float,
    frequency: float,
    damping_ratio: float,
    specimen_share: float,
    delays: np.ndarray,
    dt: float,
    periods: float = 60.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Growth rates of the split SDOF in free vibration, simulated as an actuator RTHS.

    The SDOF ``m``, ``f``, ``ζ`` (``k = m(2πf)²``, ``c = 2ζm(2πf)``) keeps ``m``, ``c`` and
    ``k_n = (1 − share)·k`` numerical; the specimen is the spring ``k_e = share·k``,
    reached through a :class:`~hybridlab.plants.delayed_actuator.DelayedActuator` of
    ``n`` whole samples, all delays one batched run. A ground-acceleration half-sine
    pulse of one period starts the motion; :func:`growth_rate` fits the log of the
    per-period peaks after it.

    Parameters
    ----------
    mass, frequency, damping_ratio, specimen_share
        kg, Hz, –, ``k_e/k`` (–).
    delays
        Whole-sample delays ``n`` of the members.
    dt
        Sample time (s).
    periods
        Length of the free vibration in periods.

    Returns
    -------
    tau, sigma
        The equivalent delays ``(n + ½)·dt`` (s) and growth rates (1/s).
    """
    from hybridlab.devices.specimen import LinearSpring
    from hybridlab.engine.executor import run_virtual
    from hybridlab.integrators import make_integrator
    from hybridlab.methods.rths import RTHSTest
    from hybridlab.plants.delayed_actuator import DelayedActuator
    from hybridlab.plants.virtual_lab import VirtualLab
    from hybridlab.structures.builders import sdof

    delays = np.asarray(delays, dtype=int)
    period = 1.0 / frequency
    k = mass * (2.0 * math.pi * frequency) ** 2
    whole = sdof(mass, frequency, damping_ratio, device_names=("specimen",))
    numerical = type(whole)(
        mass=whole.mass,
        damping=whole.damping,
        stiffness=whole.stiffness - specimen_share * k,
        influence=whole.influence,
        devices=whole.devices,
        dof_names=whole.dof_names,
        device_names=whole.device_names,
    )
    n = round((periods + 1.0) * period / dt) + 1
    t = np.arange(n) * dt
    ag = np.where(t < period, np.sin(2.0 * math.pi * t / period), 0.0)
    lab = VirtualLab(DelayedActuator(dt, delays), LinearSpring(specimen_share * k))
    test = RTHSTest([make_integrator("exact-zoh", numerical, dt)], ag, lab, batch=delays.size)
    every = max(1, round(period / dt / 200))
    result = run_virtual(test, record_every=every)
    x = result["floor_displacement_1"]
    tr = np.arange(x.shape[1]) * result.dt
    sigma = np.array([growth_rate(tr, x[b], period, skip=2.0 * period) for b in range(x.shape[0])])
    return (delays + 0.5) * dt, sigma


def estimate_delay(command: np.ndarray, response: np.ndarray, dt: float, max_lag: int) -> float:
    """Delay (s) of ``response`` behind ``command``: the lag of the largest cross
    correlation over ``0 … max_lag`` samples, refined by a parabola through the peak and
    its neighbours (sub-sample)."""
    c = np.asarray(command, dtype=float) - np.mean(command)
    r = np.asarray(response, dtype=float) - np.mean(response)
    n = c.size
    corr = np.array([np.dot(r[j:], c[: n - j]) for j in range(max_lag + 1)])
    j = int(np.argmax(corr))
    if 0 < j < max_lag:
        y0, y1, y2 = corr[j - 1], corr[j], corr[j + 1]
        den = y0 - 2.0 * y1 + y2
        return (j + (0.5 * (y0 - y2) / den if den != 0.0 else 0.0)) * dt
    return j * dt


def equivalent_delay(num: np.ndarray, den: np.ndarray, frequency: float) -> float:
    """Equivalent delay ``−∠G(jω)/ω`` (s) of the transfer function ``num/den``
    (descending powers of ``s``) at ``frequency`` (Hz), the phase unwrapped from 0 Hz."""
    w = 2.0 * math.pi * frequency
    grid = np.linspace(0.0, w, 2001)
    phase = np.unwrap(np.angle(np.polyval(num, 1j * grid) / np.polyval(den, 1j * grid)))
    return float(-phase[-1] / w)


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1))


def _percent(error: float, reference: float) -> float:
    """``100 · error / reference`` (%); NaN where the reference is 0 (a run whose reference
    did not move, such as the first seconds of a record that starts at rest, has no
    normalised error)."""
    return 100.0 * error / reference if reference > 0.0 else float("nan")


def lagged_correlations(x: np.ndarray, y: np.ndarray, lags: int) -> np.ndarray:
    """Pearson correlation of ``x[j:]`` with ``y[:N−j]`` for ``j = 0 … lags − 1``, each
    with its own means (the sums by FFT cross-correlation and cumulative sums)."""
    n = x.size
    j = np.arange(lags)
    m = n - j
    xy = scipy.signal.correlate(x, y, mode="full", method="fft")[n - 1 : n - 1 + lags]
    cx, cxx = np.concatenate(([0.0], np.cumsum(x))), np.concatenate(([0.0], np.cumsum(x * x)))
    cy, cyy = np.concatenate(([0.0], np.cumsum(y))), np.concatenate(([0.0], np.cumsum(y * y)))
    sx, sxx = cx[n] - cx[j], cxx[n] - cxx[j]
    sy, syy = cy[m], cyy[m]
    cov = xy - sx * sy / m
    return cov / np.sqrt((sxx - sx * sx / m) * (syy - sy * sy / m))


def benchmark_criteria(
    xm: np.ndarray, y: np.ndarray, r: np.ndarray, dt: float
) -> dict[str, float]:
    """J1–J9 of one run (module docstring) from aligned samples.

    Parameters
    ----------
    xm
        ``(N,)`` measured specimen displacement (m).
    y, r
        ``(3, N)`` numerical and reference floor displacements (m).
    dt
        Sample time (s).

    Returns
    -------
    dict
        ``J1`` in ms (rounded to 0.1 ms), ``J2`` … ``J9`` in %; NaN for a criterion
        whose reference did not move (``J1`` when no lag correlates).
    """
    with np.errstate(invalid="ignore", divide="ignore"):  # a signal that did not move
        rho = lagged_correlations(xm, y[0], MAX_LAG)
    finite = np.isfinite(rho)
    # the lag of the best correlation, I − 1 of the index I; none when no lag correlates
    lag = int(np.argmax(np.where(finite, rho, -np.inf))) if finite.any() else None
    out = {"J1": round(lag * dt * 1e3, 1) if lag is not None else float("nan")}
    out["J2"] = _percent(_std(xm - y[0]), _std(y[0]))
    out["J3"] = _percent(float(np.max(np.abs(xm - y[0]))), float(np.max(np.abs(y[0]))))
    out["J4"] = _percent(_std(xm - r[0]), _std(r[0]))
    out["J5"] = _percent(float(np.max(np.abs(xm - r[0]))), float(np.max(np.abs(r[0]))))
    out["J6"] = _percent(_std(y[1] - r[1]), _std(r[1]))
    out["J7"] = _percent(_std(y[2] - r[2]), _std(r[2]))
    out["J8"] = _percent(float(np.max(np.abs(y[1] - r[1]))), float(np.max(np.abs(r[1]))))
    out["J9"] = _percent(float(np.max(np.abs(y[2] - r[2]))), float(np.max(np.abs(r[2]))))
    return {k: float(v) for k, v in out.items()}


def _needs(result: Result) -> list[str]:
    measured = "measured_actuator_displacement"
    names = [
        measured if measured in result.signals else "actuator_displacement",
        *(f"floor_displacement_{i}" for i in (1, 2, 3)),
        *(f"reference_displacement_{i}" for i in (1, 2, 3)),
    ]
    missing = [n for n in names if n not in result.signals]
    if missing:
        raise DataFileError(
            f"the result has no {', '.join(missing)}: the rths-benchmark criteria need a "
            "3-DOF RTHS run with a reference structure and an actuator displacement"
        )
    return names


def rths_benchmark_criteria(result: Result) -> dict[str, np.ndarray]:
    """J1–J9 of every batch member, ``{key: (B,) array}`` (module docstring); a member
    that stopped early is evaluated over the samples it ran."""
    names = _needs(result)
    out: dict[str, list[float]] = {k: [] for k in J_UNITS}
    for b in range(result.batch):
        data = np.stack([result[name][b] for name in names])
        finite = np.all(np.isfinite(data), axis=0)
        end = int(np.argmin(finite)) if not finite.all() else finite.size
        data = data[:, :end]
        xm = np.concatenate(([0.0], data[0, :-1]))  # the reading at t_k (module docstring)
        values = benchmark_criteria(xm, data[1:4], data[4:7], result.dt)
        for k, v in values.items():
            out[k].append(v)
    return {k: np.array(v) for k, v in out.items()}


register(
    CriteriaSet(
        name="rths-benchmark",
        title="RTHS benchmark criteria J1–J9 (Silva et al. 2020, distributed code)",
        compute=rths_benchmark_criteria,
        units=J_UNITS,
        descriptions=J_DESCRIPTIONS,
        methods=("rths",),
        note=(
            "J1 the tracking delay (ms); J2–J9 normalised RMS (std, mean removed) and peak "
            "errors in % of the measured and numerical floor displacements against the "
            "numerical target and the reference structure."
        ),
    )
)
