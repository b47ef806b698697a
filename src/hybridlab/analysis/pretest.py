"""The pre-test check: the sensors at rest, then a small identification of the transfer system.

Before a test a lab checks its rig (``hybridlab check FILE``). The check drives the test
file's physical side — any type: the in-process virtual lab, a lab behind ``lab serve``,
any side the executors run — with one playback of two phases:

1. **rest** (``rest_time``): every command at its channel's ``rest`` value. Per measured
   channel ``y`` the straight line ``y ≈ a + b t`` is fitted by least squares over the
   phase; the *offset* is the mean of ``y``, the *drift* is ``b`` (unit/s) and the *noise
   RMS* is the RMS of the residual ``y − a − b t``. The largest reading ``max |y|`` is
   compared with each limit declared on the channel and, when the test file models the
   sensor, with the sensor's full scale.
2. **identification** (``identification_time``): band-limited white noise
   (:func:`~hybridlab.signals.generators.band_limited_white_noise`, ``[f_low, f_high]``)
   added to the rest value of the transfer system's drive channel. The FRF from the
   command to the response channel is the Welch H1 estimate of
   :func:`hybridlab.identify.estimate_frf` (the one ``hybridlab frf`` uses), the gain is
   ``20 log10 |H|`` (dB) and the delay the phase delay ``τ(f) = −∠H(f)/(2π f)`` of
   :func:`hybridlab.identify.phase_delay` (of ``−H`` for a sign-inverting path, 000
   Eq. (4.7)). The check's *delay* is the mean of ``τ`` over the report frequencies whose
   coherence is at least :data:`MIN_COHERENCE`.

The model
---------
The transfer-system model of a test file is its ``[lab]`` when that is a virtual lab, or
the ``rig`` table of a served lab (``[lab] type = "remote"``): the test file is built once
more with that table as its lab, in process, and its sensors and D/A left out. The model is
driven by the same command; its FRF is estimated from its exact response with the same
estimator, so the window and segment effects are the same on both sides and the
*mismatch* (lab − model, in dB and ms) is that of the transfer systems. The model also
sets the amplitude: the signal's RMS is chosen so that the model's largest share of any
declared limit is :data:`AMPLITUDE_SHARE` of ``fraction``, and the lab's run trips at
``fraction`` of every limit (the check never uses more of the rig than that).

Failed items
------------
The check fails, naming the item, when

- a sensor reads out of range at rest: beyond ``fraction`` of a limit declared on its
  channel, or at its full scale;
- the identification run stopped early, by any cause a run can stop by
  (:data:`hybridlab.engine.executor.STOP_CAUSES`: a trip at ``fraction`` of a limit, a lost
  link, a fault of the link to a controller, …) or ended short of its samples;
- no report frequency reached the coherence :data:`MIN_COHERENCE` (the response is lost
  in noise);
- the gain or the delay differs from the model's by more than ``max_gain_mismatch`` (dB)
  or ``max_delay_mismatch`` (s) at a well-coherent frequency;
- the delay lies outside what the test's delay compensator handles
  (:func:`compensated_delay`);
- the capacity model of the test (:func:`hybridlab.analysis.capacity.capacity_check`)
  estimates a demand beyond a limit: a stroke limit closer than the test's expected demand.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Limit, Pack, channel_index, linked
from hybridlab.engine.executor import STOP_CAUSES
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify import FRF, estimate_frf, phase_delay
from hybridlab.units import parse_quantity

DRIVES: dict[str, str] = {
    "shaker_command_voltage": "shaker_relative_velocity",  # 000 §4.4.1, Eq. (4.7)
    "actuator_displacement_command": "actuator_displacement",
    "velocity_command": "cylinder_velocity",
    "table_acceleration_command": "table_acceleration",
    "shaker_force": "shaker_force",  # the ideal drive of 000 §5.4 (a pure delay, §3.5)
}
"""Drive (command) channel of a transfer system → the response channel identified."""

MIN_COHERENCE = 0.8
"""Coherence a frequency needs for its gain and delay to be judged (and averaged)."""

AMPLITUDE_SHARE = 0.5
"""Share of ``fraction`` the model's largest use of a limit is set to by default: the
other half is the margin for a lab that differs from its model."""

_KINDS = {"V": "voltage", "m": "length", "m/s": "velocity", "m/s^2": "acceleration", "N": "force"}
"""Unit of a drive channel → the kind of quantity ``--amplitude`` is read as."""

REPORT_POINTS = 6
"""Frequencies of the FRF reported and judged, log-spaced over the band (FFT bins)."""


@dataclass(frozen=True)
class CheckSettings:
    """What the check plays and how it judges.

    Parameters
    ----------
    rest_time, identification_time
        Lengths of the two phases (s).
    band
        ``(f_low, f_high)`` of the identification signal (Hz).
    fraction
        Largest share of each declared limit the check may use (–); the run trips at it.
    amplitude
        RMS of the identification signal with the drive's unit, e.g. ``"0.1 V"``;
        ``None``: set from the model (:data:`AMPLITUDE_SHARE`).
    max_gain_mismatch, max_delay_mismatch
        Largest difference from the model (dB, s) at a well-coherent frequency.
    delay_tolerance
        Largest difference between the delay and the one the compensator is designed for
        (s); ``None``: ``max(0.2 τ_c, dt)``.
    drive, response
        The command channel driven and the channel identified; ``None``: the transfer
        system's first command and its entry in :data:`DRIVES`.
    seed
        Seed of the identification signal.
    """

    rest_time: float = 2.0
    identification_time: float = 8.0
    band: tuple[float, float] = (0.5, 20.0)
    fraction: float = 0.1
    amplitude: str | None = None
    max_gain_mismatch: float = 1.0
    max_delay_mismatch: float = 1e-3
    delay_tolerance: float | None = None
    drive: str | None = None
    response: str | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for key in ("rest_time", "identification_time"):
            if not getattr(self, key) > 0:
                raise ConfigError(key, getattr(self, key), "a positive time such as '2 s'")
        lo, hi = self.band
        if not 0 <= lo < hi:
            raise ConfigError("band", self.band, "LOW,HIGH in Hz with 0 <= LOW < HIGH")
        if not 0 < self.fraction <= 1:
            raise ConfigError("fraction", self.fraction, "a share of each limit in (0, 1]")


class Playback:
    """A test method that plays a prescribed signal on one command channel.

    Every command is held at its channel's ``rest`` value; the drive channel gets
    ``rest + x[k]``. Its one output, ``check_drive``, is ``x[k]``.

    Parameters
    ----------
    side
        The physical side.
    drive
        The command channel driven.
    signal
        ``x`` (drive's SI unit), one value per tick.
    dt
        Sample time (s).
    limits
        Trip limits of the run.
    """

    name = "pretest_check"
    title = "pre-test check"
    batch = 1
    kernel = ("hybridlab.analysis.pretest", "playback_step", "playback_reset")
    command_outputs: tuple[str | None, ...] = ()
    ramp_time = 0.2

    def __init__(
        self, side: Any, drive: str, signal: np.ndarray, dt: float, limits: list[Limit]
    ) -> None:
        self.side = side
        self.drive = channel_index(side.command_channels, drive)
        unit = side.command_channels[self.drive].unit
        self.output_channels: tuple[Channel, ...] = (Channel("check_drive", unit),)
        self.excitation = np.ascontiguousarray(np.atleast_2d(np.asarray(signal, dtype=float)))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.limits = limits
        self.attributes: dict[str, object] = {"drive": drive}

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed ``[drive, n_commands, offset of rest, rest…]`` and a state of one."""
        pack = Pack(("drive", "n_commands", "rest"), 1)
        pack.add("drive", self.drive)
        pack.add("n_commands", len(self.side.command_channels))
        pack.add_block("rest", np.array([c.rest for c in self.side.command_channels]))
        return pack.array(), 1


@njit(cache=True)
def playback_reset(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> None:
    """Nothing to reset."""
    s[:] = 0.0


@njit(cache=True)
def playback_step(
    k: int, p: np.ndarray, s: np.ndarray, x: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: every command at rest, the drive at ``rest + x[k]``."""
    rest = int(p[2])
    for i in range(int(p[1])):
        command[i] = p[rest + i]
    out[0] = x[k]
    command[int(p[0])] += x[k]


def play(method: Playback) -> Result:
    """Run the playback: in process for a virtual side, against the wall clock for a side
    in another process or on hardware."""
    from hybridlab.engine.executor import run_virtual
    from hybridlab.engine.realtime import run_realtime

    if linked(method.side):
        return run_realtime(method)
    return run_virtual(method)


@dataclass(frozen=True)
class ChannelAtRest:
    """One measured channel over the rest phase (SI units of the channel)."""

    name: str
    unit: str
    offset: float
    noise_rms: float
    drift: float
    """Slope of the fitted line (unit/s)."""
    peak: float
    """Largest ``|reading|``."""
    stated_noise: float | None = None
    """The model's sensor noise RMS (``None``: no sensor model)."""
    resolution: float | None = None
    """The model's A/D step (``None``: no sensor model or no quantisation)."""
    full_scale: float | None = None
    """The model's sensor range in the channel's unit (``None``: no sensor model)."""
    limits: tuple[tuple[str, float], ...] = ()
    """``(limit name, value)`` of every value limit on the channel."""

    @property
    def expected_noise(self) -> float | None:
        """The RMS the model's sensor should read at rest: its noise through its A/D
        (:func:`quantised_rms`); ``None`` without a sensor model."""
        if self.stated_noise is None:
            return None
        return quantised_rms(self.stated_noise, self.resolution or 0.0)


def quantised_rms(sigma: float, step: float) -> float:
    """RMS of ``step · round(σ z / step)``, ``z`` standard normal: zero-mean Gaussian noise
    of RMS ``σ`` read through an A/D of step ``step`` (:mod:`hybridlab.plants.sensors`),

    .. math::

        E[q^2] = \\sum_n (n\\,\\Delta)^2
        \\left[\\Phi\\!\\left(\\tfrac{(n + 1/2)\\Delta}{\\sigma}\\right)
        - \\Phi\\!\\left(\\tfrac{(n - 1/2)\\Delta}{\\sigma}\\right)\\right],

    ``Φ`` the standard normal distribution. For ``σ ≫ Δ`` it tends to
    ``√(σ² + Δ²/12)`` (Sheppard's correction); for ``σ ≪ Δ`` to 0. ``step = 0``: ``σ``.
    """
    from scipy.special import ndtr

    if step <= 0 or sigma <= 0:
        return float(sigma)
    n = np.arange(1, int(np.ceil(10 * sigma / step)) + 2)
    p = ndtr((n + 0.5) * step / sigma) - ndtr((n - 0.5) * step / sigma)
    return float(np.sqrt(2.0 * np.sum((n * step) ** 2 * p)))


def at_rest(
    t: np.ndarray, y: np.ndarray, name: str, unit: str, sensor: Any = None
) -> ChannelAtRest:
    """Offset, noise RMS, drift and peak of one channel at rest (module docstring, 1.)."""
    slope, intercept = np.polyfit(t, y, 1)
    residual = y - (intercept + slope * t)
    return ChannelAtRest(
        name,
        unit,
        float(np.mean(y)),
        float(np.sqrt(np.mean(residual**2))),
        float(slope),
        float(np.max(np.abs(y))),
        None if sensor is None else float(sensor.noise_rms),
        None if sensor is None or not sensor.resolution else float(sensor.resolution),
        None if sensor is None else float(sensor.full_scale / sensor.sensitivity),
    )


@dataclass(frozen=True)
class FrequencyPoint:
    """The identified transfer system at one frequency."""

    frequency: float
    gain_db: float
    delay: float
    coherence: float
    model_gain_db: float | None = None
    model_delay: float | None = None

    @property
    def gain_mismatch(self) -> float | None:
        """Lab − model gain (dB)."""
        return None if self.model_gain_db is None else self.gain_db - self.model_gain_db

    @property
    def delay_mismatch(self) -> float | None:
        """Lab − model delay (s)."""
        return None if self.model_delay is None else self.delay - self.model_delay


@dataclass
class CheckReport:
    """What the check found, and its verdict."""

    title: str
    side_type: str
    dt: float
    settings: CheckSettings
    drive: Channel
    response: Channel
    amplitude: float
    channels: list[ChannelAtRest]
    points: list[FrequencyPoint]
    delay: float
    model_delay: float | None
    frf: FRF | None
    model_frf: FRF | None
    compensator: str
    compensated: tuple[float, float] | None
    failures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    result: Result | None = None

    @property
    def passed(self) -> bool:
        """No failed item."""
        return not self.failures


def model_side(test: Any, config: dict[str, Any], base_dir: Path) -> tuple[Any, Any]:
    """The transfer-system model of a test (module docstring "The model"): ``(side, test
    method)`` in process, exact (no sensors, no D/A); ``(None, None)`` when the test file
    describes none."""
    from hybridlab.config import prepare
    from hybridlab.plants.virtual_lab import VirtualLab

    method = _first(test.method)
    if not isinstance(method.side, VirtualLab):
        lab = config.get("lab", {})
        if not isinstance(lab, dict) or not isinstance(lab.get("rig"), dict):
            return None, None
        method = _first(prepare({**config, "lab": lab["rig"]}, base_dir).method)
        if not isinstance(method.side, VirtualLab):
            return None, None
    side = method.side
    return VirtualLab(side.plant, side.specimen), method


def described_sensors(test: Any) -> dict[str, Any]:
    """The sensors the test file states for its side (its own, or its ``rig``'s)."""
    side = _first(test.method).side
    return dict(
        getattr(side, "sensors", None) or getattr(getattr(side, "rig", None), "sensors", {})
    )


def _first(method: Any) -> Any:
    """The first member of a batch, or the method itself."""
    members = getattr(method, "members", None)
    return members[0] if members else method


def _reading(result: Result, name: str) -> np.ndarray:
    """What the sensors read of channel ``name`` (its true value when it has no sensor)."""
    key = f"measured_{name}" if f"measured_{name}" in result.signals else name
    return np.asarray(result[key][0], dtype=float)


def limit_shares(
    result: Result, side: Any, drive: int, signal: np.ndarray, limits: list[Limit]
) -> dict[str, float]:
    """Peak of each limited channel of a playback as a share of its limit (–): the value
    ``max |x|`` or the rate ``max |Δx|/dt`` of a true channel, or of a command (the drive
    ``rest + signal``, any other command its ``rest``)."""
    shares = {}
    for lim in limits:
        if lim.channel in result.signals:
            values = np.asarray(result[lim.channel][0], dtype=float)
        else:
            i = channel_index(side.command_channels, lim.channel)
            rest = side.command_channels[i].rest
            values = rest + (signal if i == drive else np.zeros_like(signal))
        values = values[np.isfinite(values)]
        peak = np.max(np.abs(np.diff(values))) / result.dt if lim.rate else np.max(np.abs(values))
        shares[lim.name] = float(peak / lim.value)
    return shares


def _amplitude(
    model: Any, drive: str, unit_signal: np.ndarray, dt: float, limits: list[Limit], target: float
) -> tuple[float, dict[str, float]]:
    """The RMS that brings the model's largest share of a limit to ``target``: from a
    small probe, corrected twice for what is not linear (the motor's saturation)."""
    if not limits:
        raise HybridlabError(
            "the test declares no limits to scale the identification signal to; give --amplitude"
        )
    rms = 1e-3
    for _ in range(3):
        shares = _model_shares(model, drive, rms * unit_signal, dt, limits)
        largest = max(shares.values())
        if not largest > 0:
            raise HybridlabError(
                f"the model's {', '.join(shares)} do not respond to {drive}; give --amplitude"
            )
        rms *= target / largest
    return rms, _model_shares(model, drive, rms * unit_signal, dt, limits)


def _model_shares(
    model: Any, drive: str, signal: np.ndarray, dt: float, limits: list[Limit]
) -> dict[str, float]:
    method = Playback(model, drive, signal, dt, [])
    return limit_shares(play(method), model, method.drive, signal, limits)


def compensated_delay(compensator: Any) -> tuple[str, float | None, float | None]:
    """What delay the test's compensator is designed for: ``(description, τ_low, τ_high)``
    (s; ``None, None`` when it does not compensate a delay of the open transfer system).

    - extrapolation, model-based inverse, derivative feed-forward: the ``delay`` ``τ`` it
      is set to (:mod:`hybridlab.control.compensation`);
    - phase lead ``F(s) = (A s + B)/(s + C)``: the time advance of its phase at low
      frequency, ``∠F(jω) = atan(Aω/B) − atan(ω/C) ≈ ω (A/B − 1/C)``;
    - adaptive: the range of ``a₁ · gain`` its bounds allow (default ``τ/2`` to ``2τ``);
    - none: no delay (0 s);
    - a compensator that closes a PI loop on the measurement compensates the loop, which
      the check does not play; the IFDL shaker's PID + band-pass likewise.
    """
    from hybridlab.control.compensation import Adaptive, Compensator, PhaseLead

    if compensator is None:
        return "no compensator (0 s)", 0.0, 0.0
    if not isinstance(compensator, Compensator):
        return f"{type(compensator).__name__} (a feedback loop; not judged)", None, None
    c = compensator
    if c.feedback:
        return f"{c.form} with a PI loop on the measurement (not judged)", None, None
    if c.form == "none":
        return "none (0 s)", 0.0, 0.0
    if isinstance(c, PhaseLead):
        a, b, cc = c.lead
        tau = a / b - 1.0 / cc
        return f"phase lead, low-frequency advance A/B - 1/C = {tau * 1e3:.3g} ms", tau, tau
    if isinstance(c, Adaptive):
        lo, hi = (c.bounds or ((0, 0), (0.5 * c.start[1], 2.0 * c.start[1])))[1]
        return "adaptive, a1 within its bounds", lo * c.gain, hi * c.gain
    delay = getattr(c, "delay", 0.0)  # the rls fit has none of its own
    return f"{c.form}, delay {delay * 1e3:.3g} ms", delay, delay


def _report_bins(frf: FRF, band: tuple[float, float]) -> np.ndarray:
    """Indices of :data:`REPORT_POINTS` FFT bins log-spaced over the band."""
    f = frf.frequency
    lo = max(band[0], 2.0 * f[0])
    hi = min(0.95 * band[1], f[-1])
    if not lo < hi:
        raise HybridlabError(
            f"the band {band[0]:g} to {band[1]:g} Hz holds too few FFT bins of "
            f"{f[0]:.3g} Hz: lengthen the identification or widen the band"
        )
    wanted = np.geomspace(lo, hi, REPORT_POINTS)
    return np.unique([int(np.argmin(np.abs(f - w))) for w in wanted])


def _oriented(frf: FRF, at: int) -> FRF:
    """``H``, or ``−H`` for a sign-inverting path (``Re H < 0`` at bin ``at``)."""
    if frf.response[at].real >= 0:
        return frf
    return FRF(frf.frequency, -frf.response, frf.coherence)


def _segment(n: int) -> int:
    """Welch segment: a quarter of the record, seven half-overlapping segments."""
    return max(n // 4, 8)


def _index(channels: tuple[Channel, ...], name: str, key: str) -> int:
    """Position of channel ``name``; a :class:`ConfigError` naming ``key`` when absent."""
    try:
        return channel_index(channels, name)
    except KeyError as err:
        raise ConfigError(
            key, name, str(err.args[0]).removeprefix(f"no channel {name!r}; ")
        ) from None


def _mismatches(
    points: list[FrequencyPoint],
    what: str,
    mismatch: Any,
    scale: float,
    unit: str,
    tolerance: float,
) -> list[str]:
    """One failed item naming the frequencies where ``|mismatch| · scale`` exceeds the
    tolerance (in ``unit``), and the largest; none when every point is within it."""
    over = [p for p in points if mismatch(p) is not None and abs(mismatch(p) * scale) > tolerance]
    if not over:
        return []
    worst = max(over, key=lambda p: abs(mismatch(p)))
    where = ", ".join(f"{p.frequency:.3g}" for p in over)
    return [
        f"{what} mismatch: the lab's {what} differs from the test file's model by up to "
        f"{mismatch(worst) * scale:+.2f} {unit} (at {worst.frequency:.3g} Hz; beyond "
        f"{tolerance:g} {unit} at {where} Hz)"
    ]


def identify(
    x: np.ndarray,
    y: np.ndarray,
    x_model: np.ndarray | None,
    y_model: np.ndarray | None,
    dt: float,
    band: tuple[float, float],
) -> tuple[FRF, FRF | None, list[FrequencyPoint]]:
    """The FRF from command ``x`` to response ``y`` (and the model's, from its own pair)
    and the gain and phase delay at the report frequencies (module docstring, 2.)."""
    nperseg = _segment(np.size(x))
    frf = estimate_frf(x, y, dt, nperseg=nperseg)
    bins = _report_bins(frf, band)
    delays = phase_delay(_oriented(frf, bins[0]), frf.frequency[bins])
    model_frf, model_delays = None, None
    if x_model is not None and y_model is not None:
        model_frf = estimate_frf(x_model, y_model, dt, nperseg=nperseg)
        model_delays = phase_delay(_oriented(model_frf, bins[0]), frf.frequency[bins])
    points = [
        FrequencyPoint(
            float(frf.frequency[i]),
            float(frf.magnitude_db()[i]),
            float(delays[j]),
            float(frf.coherence[i]),
            None if model_frf is None else float(model_frf.magnitude_db()[i]),
            None if model_delays is None else float(model_delays[j]),
        )
        for j, i in enumerate(bins)
    ]
    return frf, model_frf, points


def run_check(path: Path, settings: CheckSettings) -> CheckReport:
    """The pre-test check of the test file ``path`` (module docstring)."""
    from hybridlab.analysis.capacity import capacity_check
    from hybridlab.config import load_test, read_test_file
    from hybridlab.signals.generators import band_limited_white_noise

    test = load_test(path)
    config, _, _ = read_test_file(path)
    method = _first(test.method)
    side = method.side
    dt = method.dt
    lab = config.get("lab", {})
    side_type = str(lab.get("type", "virtual")) if isinstance(lab, dict) else "virtual"
    drive_name = settings.drive or side.command_channels[0].name
    drive = side.command_channels[_index(side.command_channels, drive_name, "--drive")]
    response_name = settings.response or DRIVES.get(drive_name)
    if response_name is None:
        raise ConfigError(
            "--response", None, f"the channel to identify ({drive_name} has no default one)"
        )
    response = side.truth_channels[_index(side.truth_channels, response_name, "--response")]
    model, model_method = model_side(test, config, path.parent)
    sensors = described_sensors(test)
    limits = list(method.limits)

    n_rest = round(settings.rest_time / dt)
    noise = band_limited_white_noise(
        1.0, *settings.band, settings.identification_time, dt, settings.seed
    ).acceleration
    unit = np.concatenate([np.zeros(n_rest), noise])
    notes: list[str] = []
    if settings.amplitude is not None:
        rms = parse_quantity(
            settings.amplitude, _KINDS.get(drive.unit, "dimensionless"), "--amplitude"
        )
        if not rms > 0:
            raise ConfigError("--amplitude", settings.amplitude, "a positive RMS value")
        predicted = _model_shares(model, drive_name, rms * unit, dt, limits) if model else {}
    else:
        if model is None:
            raise HybridlabError(
                f"{path}: the test file describes no model of its transfer system to set the "
                "identification amplitude by; give --amplitude"
            )
        rms, predicted = _amplitude(
            model, drive_name, unit, dt, limits, AMPLITUDE_SHARE * settings.fraction
        )
    over = {k: v for k, v in predicted.items() if v > settings.fraction}
    if over:
        name, share = max(over.items(), key=lambda kv: kv[1])
        raise HybridlabError(
            f"--amplitude {rms:g} {drive.unit}: the model uses {100 * share:.0f} % of "
            f"{name.replace('_', ' ')}, above the check's {100 * settings.fraction:g} %"
        )
    trips = [dataclasses.replace(lim, value=settings.fraction * lim.value) for lim in limits]
    playback = Playback(side, drive_name, rms * unit, dt, trips)
    result = play(playback)
    result.config = test.config_text
    result.attributes.update(
        {"source_file": path.name, "check_amplitude": rms, "check_fraction": settings.fraction}
    )
    failures: list[str] = []
    stopped = [e for e in result.events if e.kind in STOP_CAUSES]
    for e in stopped:
        tripped_at = (
            f" (the check trips at {100 * settings.fraction:g} % of each limit)"
            if e.kind == "limit_trip"
            else ""
        )
        failures.append(
            f"the identification run stopped at {e.time:.3f} s by {STOP_CAUSES[e.kind]}: "
            f"{e.message}{tripped_at}"
        )
    if not stopped and result.n_steps < playback.n_steps:
        failures.append(
            f"the identification run ended after {result.n_steps} of {playback.n_steps} samples"
        )
    for e in result.events:
        if e.kind not in STOP_CAUSES:
            notes.append(f"{e.kind} at {e.time:.3f} s: {e.message}")

    t = np.arange(result.n_steps) * dt
    rest = slice(0, min(n_rest, result.n_steps))
    channels = []
    for ch in side.measurement_channels:
        c = at_rest(
            t[rest], _reading(result, ch.name)[rest], ch.name, ch.unit, sensors.get(ch.name)
        )
        c = dataclasses.replace(
            c,
            limits=tuple(
                (lim.name, lim.value) for lim in limits if lim.channel == ch.name and not lim.rate
            ),
        )
        channels.append(c)
        for name, value in c.limits:
            if c.peak > settings.fraction * value:
                failures.append(
                    f"sensor out of range: {ch.name} reads {c.peak:.4g} {ch.unit} at rest, "
                    f"{100 * c.peak / value:.0f} % of its limit {name} {value:g} {ch.unit} "
                    f"(the check allows {100 * settings.fraction:g} %)"
                )
        if c.full_scale is not None and c.peak >= c.full_scale * (1 - 1e-9):
            failures.append(
                f"sensor out of range: {ch.name} reads {c.peak:.4g} {ch.unit} at rest, its "
                f"full scale {c.full_scale:g} {ch.unit}"
            )

    frf: FRF | None = None
    model_frf: FRF | None = None
    points: list[FrequencyPoint] = []
    if result.n_steps == playback.n_steps and not stopped:
        ident = slice(n_rest, result.n_steps)
        twin = play(Playback(model, drive_name, rms * unit, dt, [])) if model else None
        frf, model_frf, points = identify(
            result["check_drive"][0][ident],
            _reading(result, response_name)[ident],
            None if twin is None else twin["check_drive"][0][ident],
            None if twin is None else twin[response_name][0][ident],
            dt,
            settings.band,
        )
    good = [p for p in points if p.coherence >= MIN_COHERENCE]
    if frf is not None and not good:
        failures.append(
            f"no frequency of the identification reached a coherence of {MIN_COHERENCE}: "
            "the response is lost in noise (raise --amplitude or --fraction)"
        )
    delay = float(np.mean([p.delay for p in good])) if good else float("nan")
    model_delay = (
        float(np.mean([p.model_delay for p in good])) if good and model is not None else None
    )
    failures += _mismatches(
        good, "gain", lambda p: p.gain_mismatch, 1.0, "dB", settings.max_gain_mismatch
    )
    failures += _mismatches(
        good, "delay", lambda p: p.delay_mismatch, 1e3, "ms", settings.max_delay_mismatch * 1e3
    )
    label, lo, hi = compensated_delay(getattr(method, "compensator", None))
    compensated = None
    if lo is not None and hi is not None and np.isfinite(delay):
        tol = settings.delay_tolerance
        if tol is None:
            tol = max(0.2 * 0.5 * (lo + hi), dt)
        compensated = (lo - tol, hi + tol)
        if not compensated[0] <= delay <= compensated[1]:
            failures.append(
                f"delay {delay * 1e3:.2f} ms beyond what the compensator handles: {label}, "
                f"{compensated[0] * 1e3:.2f} to {compensated[1] * 1e3:.2f} ms"
            )
    if model_method is not None:
        for d in capacity_check(model_method):
            if d.exceeded:
                failures.append(
                    f"{d.limit.replace('_', ' ')} limit {d.value * d.display_scale:g} "
                    f"{d.display_unit} is closer than the test's expected demand "
                    f"{d.peak * d.display_scale:.3g} {d.display_unit}"
                )
    else:
        notes.append("no capacity model: the test file describes no model of its transfer system")
    if model is None:
        notes.append(
            "no model of the transfer system in the test file: gain and delay not compared"
        )
    return CheckReport(
        title=method.title,
        side_type=side_type,
        dt=dt,
        settings=settings,
        drive=drive,
        response=response,
        amplitude=rms,
        channels=channels,
        points=points,
        delay=delay,
        model_delay=model_delay,
        frf=frf,
        model_frf=model_frf,
        compensator=label,
        compensated=compensated,
        failures=failures,
        notes=notes,
        result=result,
    )
