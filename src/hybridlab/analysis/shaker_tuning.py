"""Numerical tuning of the shaker PID gains, 000 §5.3.

000 §5.3 obtains the initial guess of Table 5.2 by simulating the shaker loop (Eq. (4.7) in
place of the D/A) for the velocity command of the test structure under El Centro NS and
Kobe NS at 30 gal, and choosing the PID parameters that minimise the standard deviation of
the difference between commanded and realised shaker relative velocity.
:func:`tune_shaker_gains` does the same with :func:`~hybridlab.control.shaker_compensation.
closed_loop_simulation`, subject to a minimum gain margin of the loop broken at the voltage.

Search: a compass (pattern) search on the logarithms of the magnitudes of the tuned gains
(their signs are kept). Every iteration evaluates the ``2 d`` neighbours ``x +/- h e_i``
(plus the pattern point ``2 x - x_prev`` after a successful move) in one batched simulation;
a neighbour whose loop is unstable or whose gain margin is below the minimum is rejected
without simulation. The best improving neighbour is taken, otherwise ``h`` is halved.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from hybridlab.analysis.shaker_loop_response import closed_loop_response
from hybridlab.analysis.shaker_loop_stability import (
    StabilityReport,
    gain_margins_db,
    spectral_radius,
    stability_report,
)
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import (
    Prefilter,
    closed_loop_simulation,
    resolve_prefilter,
)
from hybridlab.errors import ConfigError, HybridlabError

TUNABLE = ("kg2", "kp", "ki", "kd", "kdi")
"""Names of the gains that may be tuned (``kg1`` is the polarity and stays fixed)."""


@dataclass(frozen=True)
class TuningStep:
    """One iteration of the search.

    Attributes
    ----------
    evaluations
        Closed-loop simulations run so far (one per simulated candidate).
    error_std
        Best standard deviation of ``reference - realised`` velocity so far (m/s).
    gains
        The best gain set so far.
    step
        Current step in log-gain (natural log).
    """

    evaluations: int
    error_std: float
    gains: PIDGains
    step: float


@dataclass(frozen=True)
class TuningResult:
    """Outcome of :func:`tune_shaker_gains`.

    Attributes
    ----------
    gains
        Best gain set found (scalar).
    velocity_error_std
        Its standard deviation of ``reference - realised`` velocity (m/s).
    initial_error_std
        The same for the initial gain set (m/s; ``inf`` if that loop diverges).
    stability
        :func:`~hybridlab.analysis.shaker_loop_stability.stability_report` of ``gains``.
    history
        One :class:`TuningStep` per iteration.
    evaluations
        Number of closed-loop simulations run.
    """

    gains: PIDGains
    velocity_error_std: float
    initial_error_std: float
    stability: StabilityReport
    history: tuple[TuningStep, ...]
    evaluations: int


def _error_std(command: NDArray[np.float64], realised: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(over="ignore", invalid="ignore"):
        std = np.std(command[None, :] - realised, axis=1)
    return np.where(np.isfinite(std), std, np.inf)


def tune_shaker_gains(
    command: ArrayLike,
    dt: float,
    initial: PIDGains | None = None,
    min_gain_margin_db: float = 2.5,
    tune: Sequence[str] = ("kp", "ki", "kd", "kg2"),
    max_evaluations: int = 200,
    initial_step: float = 0.4,
    min_step: float = 0.01,
    prefilter: Prefilter | None = None,
    reference: str = "raw",
    max_peak_db: float = 6.0,
) -> TuningResult:
    """Minimise the velocity tracking error of the shaker loop (000 §5.3).

    Objective: ``std(r_k - y_k)`` over the record, ``y_k`` the realised velocity of
    :func:`~hybridlab.control.shaker_compensation.closed_loop_simulation` (m/s) and ``r_k``
    the velocity the loop is asked to track: by default the command ``v_cmd`` itself, which
    is what the hybrid test needs the shaker to realise; ``reference="prefiltered"`` uses
    ``P v_cmd``, the command after the band-pass of Fig. 4.20 (DC and drift removed).
    Constraints: closed loop stable, gain margin at the voltage ``>= min_gain_margin_db``, and
    no resonant peak of the closed loop ``|H_io|`` above ``max_peak_db`` between 0.1 Hz and
    0.45/dt (a lightly damped peak is an oscillation waiting for a disturbance).

    Parameters
    ----------
    command
        Velocity command of the shaker (m/s), shape ``(N,)``.
    dt
        Sample interval (s).
    initial
        Starting gain set (scalar); default 000 Table 5.2.
    min_gain_margin_db
        Minimum gain margin (dB) of accepted candidates.
    tune
        Names of the gains to tune, from ``("kg2", "kp", "ki", "kd", "kdi")``; their
        initial values must be non-zero. (``K_g2`` scales ``K_p, K_i, K_d`` together.)
    max_evaluations
        Budget of candidate simulations (the initial set not counted).
    initial_step, min_step
        First and smallest step in natural-log gain (``0.4`` is a factor of 1.49).
    prefilter
        ``(sos, gain)`` of the band-pass; default the Eq. (4.10) design at ``1/dt``.
    reference
        ``"raw"`` (track ``v_cmd``) or ``"prefiltered"`` (track ``P v_cmd``).
    max_peak_db
        Largest accepted closed-loop gain ``max |H_io|`` (dB).

    Returns
    -------
    TuningResult
    """
    cmd = np.asarray(command, dtype=float)
    if cmd.ndim != 1 or cmd.size < 2 or not np.all(np.isfinite(cmd)):
        raise ConfigError("command", cmd.shape, "a finite 1-D velocity command (m/s)")
    start = PIDGains.table_5_2() if initial is None else initial
    if start.batch_size is not None:
        raise ConfigError("initial", "arrays", "a scalar gain set")
    names = tuple(tune)
    if not names or any(n not in TUNABLE for n in names) or len(set(names)) != len(names):
        raise ConfigError("tune", tune, f"distinct names from {TUNABLE}")
    values = np.array([float(getattr(start, n)) for n in names])
    if np.any(values == 0.0):
        raise ConfigError("initial", start, "non-zero initial values of the tuned gains")
    if not (np.isfinite(min_gain_margin_db)):
        raise ConfigError("min_gain_margin_db", min_gain_margin_db, "a finite margin in dB")
    if int(max_evaluations) != max_evaluations or max_evaluations < 1:
        raise ConfigError("max_evaluations", max_evaluations, "a positive integer")
    if not (0.0 < min_step <= initial_step):
        raise ConfigError("min_step", min_step, f"a positive step <= initial_step {initial_step}")
    prefilter = resolve_prefilter(prefilter, dt)
    if reference not in ("prefiltered", "raw"):
        raise ConfigError("reference", reference, "'prefiltered' or 'raw'")
    sos, gain = prefilter
    target = gain * scipy.signal.sosfilt(sos, cmd) if reference == "prefiltered" else cmd
    signs = np.sign(values)

    def gains_of(x: NDArray[np.float64]) -> PIDGains:
        batch = np.atleast_2d(x)
        fields = {n: signs[i] * np.exp(batch[:, i]) for i, n in enumerate(names)}
        g = replace(start, **fields)
        return g if x.ndim == 2 else g.select(0)

    grid = np.geomspace(0.1, 0.45 / dt, 400)

    def feasible(batch: PIDGains, size: int) -> NDArray[np.bool_]:
        margins = np.atleast_1d(gain_margins_db(batch, dt, prefilter))
        peaks = np.atleast_2d(np.abs(closed_loop_response(grid, batch, dt, prefilter)))
        ok = (margins >= min_gain_margin_db) & (20 * np.log10(peaks.max(axis=-1)) <= max_peak_db)
        for i in np.nonzero(ok)[0]:
            ok[i] = spectral_radius(batch.select(int(i)), dt, prefilter) < 1.0
        return ok[:size]

    x = np.log(np.abs(values))
    initial_std = float(_error_std(target, closed_loop_simulation(cmd, start, dt, prefilter))[0])
    best = initial_std if feasible(start, 1)[0] else np.inf
    evaluations = 0
    step = float(initial_step)
    x_prev: NDArray[np.float64] | None = None
    history: list[TuningStep] = []
    eye = np.eye(len(names))
    while evaluations < max_evaluations and step >= min_step:
        cands = np.vstack([x + step * eye, x - step * eye])
        if x_prev is not None:
            cands = np.vstack([2.0 * x - x_prev, cands])
        batch = gains_of(cands)
        ok = feasible(batch, cands.shape[0])
        idx = np.nonzero(ok)[0][: max_evaluations - evaluations]
        stds = np.full(cands.shape[0], np.inf)
        if idx.size:
            sims = closed_loop_simulation(cmd, gains_of(cands[idx]), dt, prefilter)
            stds[idx] = _error_std(target, sims)
            evaluations += int(idx.size)
        j = int(np.argmin(stds))
        if stds[j] < best:
            x_prev, x, best = x, cands[j], float(stds[j])
        else:
            x_prev = None
            step *= 0.5
        history.append(TuningStep(evaluations, best, gains_of(x), step))
    final = gains_of(x)
    if not np.isfinite(best):
        raise ConfigError(
            "initial",
            start,
            f"a gain set near which a loop with >= {min_gain_margin_db} dB exists",
        )
    return TuningResult(
        gains=final,
        velocity_error_std=best,
        initial_error_std=initial_std,
        stability=stability_report(final, dt, prefilter),
        history=tuple(history),
        evaluations=evaluations,
    )


def tuning_command(signals: Mapping[str, NDArray[np.float64]], source: str) -> NDArray[np.float64]:
    """The idealised shaker velocity command of an IFDL run with the ideal lab (000 §5.3).

    Raises
    ------
    HybridlabError
        When the run's ``signals`` are not those of such a run (a shaker drive records
        its command voltage, and
        its velocity command is then no longer the idealised one).
    """
    if "shaker_velocity_command" not in signals or "shaker_command_voltage" in signals:
        raise HybridlabError(
            f"{source}: tune needs an IFDL test with the ideal lab (its shaker velocity "
            "command is the idealised one, 000 §5.3)"
        )
    return np.asarray(signals["shaker_velocity_command"][0])
