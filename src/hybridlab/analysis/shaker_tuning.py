"""Numerical tuning of the shaker PID gains, 000 §5.3.

000 §5.3 obtains the initial guess of Table 5.2 by simulating the shaker loop (Eq. (4.7) in
place of the D/A) for the velocity command of the test structure under El Centro NS and
Kobe NS at 30 gal, and choosing the PID parameters that minimise the standard deviation of
the difference between commanded and realised shaker relative velocity.
:func:`tune_shaker_gains` does the same with :func:`closed_loop_simulation`, subject to a
minimum gain margin of the loop broken at the voltage.

The simulation is a run of the executor (:func:`~hybridlab.engine.executor.run_virtual`):
the closed-loop shaker test (:class:`~hybridlab.methods.shaker_characterisation.
ShakerCharacterisation`, the Fig. 4.20 compensator's kernel that the IFDL test steps too)
on the IFDL rig of the test with the Eq. (4.7) shaker drive (:func:`tuning_lab`): its slab,
shaker mass and specimen, the command voltage exact (no D/A), the shaker's velocity and
stroke measured exactly, no motor-force saturation. A velocity-mode shaker's motion does not
depend on the slab it stands on, so the realised velocity is that of the compensator and
Eq. (4.7) alone; a batch of candidate gain sets is one batch run.

Search: a compass (pattern) search on the logarithms of the magnitudes of the tuned gains
(their signs are kept). Every iteration evaluates the ``2 d`` neighbours ``x +/- h e_i``
(plus the pattern point ``2 x - x_prev`` after a successful move) in one batched run;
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
from hybridlab.contracts import PhysicalSide
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import (
    Prefilter,
    ShakerCompensator,
    resolve_prefilter,
)
from hybridlab.engine.executor import run_virtual
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.methods.shaker_characterisation import ShakerCharacterisation
from hybridlab.plants.ifdl import SHAKER_MASS_TABLE_2_7, IFDLRig, IFDLSlab
from hybridlab.plants.shaker import VelocityModeShaker
from hybridlab.plants.virtual_lab import VirtualLab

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


def tuning_lab(dt: float, side: PhysicalSide | None = None) -> VirtualLab:
    """The IFDL rig of ``side`` driven by the Eq. (4.7) shaker, as the tuning simulates it.

    Parameters
    ----------
    dt
        Sample interval (s), the test's.
    side
        The physical side of an IFDL test on the virtual rig (any drive; the side of a
        one-member batch forwards them): its slab, shaker mass and specimen are kept.
        ``None``: the slab of 000 Table 4.1 and the shaker mass of Table 2.7, no specimen.

    Returns
    -------
    VirtualLab
        The rig with :class:`~hybridlab.plants.shaker.VelocityModeShaker` at ``dt``, no
        motor-force saturation, no sensors and no D/A: 000 §5.3's "Eq. (4.7) in place of
        the D/A".

    Raises
    ------
    HybridlabError
        When ``side`` is not the virtual IFDL rig.
    """
    if side is None:
        return VirtualLab(
            IFDLRig(IFDLSlab.table_4_1(), SHAKER_MASS_TABLE_2_7, dt, VelocityModeShaker(dt))
        )
    plant = getattr(side, "plant", None)
    if getattr(side, "remote", True) or not isinstance(plant, IFDLRig):
        raise HybridlabError(
            f"the shaker loop is simulated on the virtual IFDL rig; this test's physical side "
            f"is {getattr(side, 'title', type(side).__name__)}"
        )
    rig = IFDLRig(plant.slab, plant.shaker_mass, dt, VelocityModeShaker(dt))
    return VirtualLab(rig, getattr(side, "specimen", None))


def closed_loop_simulation(
    command: ArrayLike,
    gains: PIDGains,
    dt: float,
    prefilter: Prefilter | None = None,
    lab: VirtualLab | None = None,
) -> NDArray[np.float64]:
    """Run the compensator of Fig. 4.20 and the shaker in closed loop, from rest.

    One run of the executor: the closed-loop :class:`~hybridlab.methods.
    shaker_characterisation.ShakerCharacterisation` of ``command`` on ``lab``, one batch
    member per gain set. At tick ``k`` the compensator gets ``v_cmd,k`` and the velocity
    ``v_k`` and stroke ``x_k`` the rig returned at tick ``k − 1`` and gives the voltage
    ``u_k``, which the shaker holds over ``[t_k, t_{k+1})``
    (:mod:`hybridlab.control.shaker_compensation`, "Loop timing").

    Parameters
    ----------
    command
        Velocity command (m/s), ``(N,)`` or ``(B, N)``.
    gains
        Gain set; ``(B,)`` arrays run a batch of candidates on the same command.
    dt
        Sample interval (s).
    prefilter
        ``(sos, gain)`` of ``P``; default the Eq. (4.10) design at ``1/dt``.
    lab
        The rig with the shaker drive (:func:`tuning_lab`, its default at ``dt``).

    Returns
    -------
    numpy.ndarray
        Realised velocity ``y_k = v_{k+1}`` (m/s), ``(B, N)``, from rest
        (``y_{-1} = 0``, zero stroke); NaN from the tick at which a member's loop became
        non-finite.
    """
    cmd = np.asarray(command, dtype=float)
    if cmd.ndim == 1:
        cmd = cmd[None, :]
    if cmd.ndim != 2 or not np.all(np.isfinite(cmd)):
        raise ConfigError("command", cmd.shape, "a finite (N,) or (B, N) velocity history (m/s)")
    batch = max(cmd.shape[0], gains.batch_size or 1)
    if cmd.shape[0] not in (1, batch):
        raise ConfigError("command", cmd.shape, f"{batch} rows to match the gain arrays")
    compensator = ShakerCompensator(gains, dt, prefilter)
    side = tuning_lab(dt) if lab is None else lab
    test = ShakerCharacterisation(side, cmd, dt, compensator=compensator, batch=batch)
    realised = run_virtual(test).signals["shaker_relative_velocity"]
    out = np.full((batch, cmd.shape[1]), np.nan)
    out[:, : realised.shape[1]] = realised
    return out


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
    lab: VirtualLab | None = None,
) -> TuningResult:
    """Minimise the velocity tracking error of the shaker loop (000 §5.3).

    Objective: ``std(r_k - y_k)`` over the record, ``y_k`` the realised velocity of
    :func:`closed_loop_simulation` (m/s) and ``r_k``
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
    lab
        The rig the loop is simulated on (:func:`tuning_lab`; default its own at ``dt``).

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
    first = closed_loop_simulation(cmd, start, dt, prefilter, lab)
    initial_std = float(_error_std(target, first)[0])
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
            sims = closed_loop_simulation(cmd, gains_of(cands[idx]), dt, prefilter, lab)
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
