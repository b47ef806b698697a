"""Pre-run checks of a test: samples per period, excitation band and recording memory.

Small pure functions an executor calls before the first tick, so that a run which would blow
up, alias its excitation or exhaust the memory is refused (or warned about) with a one-line
message naming the configuration key and what to change:

- :func:`samples_per_period_warning` — accuracy: samples per period of the highest mode;
- :func:`excitation_frequency_warning` and :func:`nyquist_warning` — the excitation against
  the Nyquist frequency ``1/(2 dt)``;
- :func:`recording_bytes` and :func:`check_memory` — the size of the recording against
  the memory available (:func:`hybridlab.memory.available_memory`).

None of them reads the configuration; units are SI (s, rad/s, Hz, bytes). The numerical
stability of the structure integrator at ``run.dt`` is the integrator's own
(:mod:`hybridlab.integrators.stability`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError
from hybridlab.integrators.stability import round_down
from hybridlab.memory import GIB, MEMORY_MARGIN, available_memory

MIN_SAMPLES_PER_PERIOD = 10.0
"""Fewest samples per period of the highest mode before a warning (``T/dt``)."""

MIN_EXCITATION_SAMPLES_PER_PERIOD = 4.0
"""Fewest samples per period of the highest declared excitation frequency."""

NYQUIST_TOP_BAND = 0.9
"""The band ``[0.9 f_N, f_N]`` whose share of the energy :func:`nyquist_warning` judges."""


# ----------------------------------------------------------------------------- helpers


def _positive(value: object, key: str, expected: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(key, value, expected) from None
    if not (math.isfinite(number) and number > 0.0):
        raise ConfigError(key, value, expected)
    return number


def _non_negative(value: object, key: str, expected: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(key, value, expected) from None
    if not (math.isfinite(number) and number >= 0.0):
        raise ConfigError(key, value, expected)
    return number


def _count(value: object, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ConfigError(key, value, "a whole number >= 0")
    return int(value)


# ----------------------------------------------------------------------------- sampling


def samples_per_period_warning(omega_max: float, dt: float) -> str | None:
    """Warn when the highest mode has fewer than 10 samples per period.

    ``T/dt = 2π/(ω_max dt) < 10`` (:data:`MIN_SAMPLES_PER_PERIOD`): the scheme may be stable
    but its period and amplitude errors grow with ``(ωh)²`` (Chopra, *Dynamics of
    Structures*, §5.5, recommends ``Δt ≤ T_n/10``).

    Parameters
    ----------
    omega_max
        Highest natural circular frequency (rad/s), ≥ 0 (:func:`highest_frequency`).
    dt
        Time step (s), > 0.

    Returns
    -------
    str or None
        The warning, naming the mode, the samples per period and the largest ``run.dt``
        that gives 10; ``None`` when there are enough samples (or ``ω_max = 0``).
    """
    omega = _non_negative(omega_max, "omega_max", "a circular frequency >= 0 in rad/s")
    step = _positive(dt, "run.dt", "a positive time step in s")
    if omega == 0.0:
        return None
    period = 2.0 * math.pi / omega
    samples = period / step
    if samples >= MIN_SAMPLES_PER_PERIOD:
        return None
    return (
        f"the structure's highest mode ({1.0 / period:.4g} Hz, period {period:.4g} s) has only "
        f"{samples:.3g} samples per period at run.dt = {step:g} s; fewer than "
        f"{MIN_SAMPLES_PER_PERIOD:g} resolve it poorly (period and amplitude errors), use "
        f"run.dt <= {round_down(period / MIN_SAMPLES_PER_PERIOD):g} s"
    )


def excitation_frequency_warning(max_frequency_hz: float, dt: float) -> str | None:
    """Warn when a declared excitation frequency is not resolved by the time step.

    With the Nyquist frequency ``f_N = 1/(2 dt)`` (Shannon 1949), an excitation component at
    ``f ≥ f_N`` is aliased to ``|f − k/dt|`` or, at ``f = f_N`` exactly, may be sampled at
    its zeros (a 1 Hz sine at dt = 0.5 s gives all-zero samples) — the samples cannot reveal
    it, so the declared frequency must be checked. Below ``f_N`` fewer than 4 samples per
    period (:data:`MIN_EXCITATION_SAMPLES_PER_PERIOD`, ``1/(f dt) < 4``) still distort the
    waveform badly.

    Parameters
    ----------
    max_frequency_hz
        Highest frequency the excitation is declared to contain (Hz): a sine's frequency, a
        sweep's end, a noise band's upper edge.
    dt
        Time step (s), > 0.

    Returns
    -------
    str or None
        The warning naming the frequency, the Nyquist frequency and the largest ``run.dt``
        that gives 4 samples per period; ``None`` when resolved.
    """
    f = _non_negative(max_frequency_hz, "max_frequency_hz", "a frequency >= 0 in Hz")
    step = _positive(dt, "run.dt", "a positive time step in s")
    if f == 0.0:
        return None
    nyquist = 0.5 / step
    advice = (
        f"use run.dt <= {round_down(1.0 / (MIN_EXCITATION_SAMPLES_PER_PERIOD * f)):g} s "
        f"({MIN_EXCITATION_SAMPLES_PER_PERIOD:g} samples per period)"
    )
    if f >= nyquist * (1.0 - 1e-12):
        return (
            f"the excitation frequency {f:.6g} Hz is at or above the Nyquist frequency "
            f"{nyquist:.6g} Hz of run.dt = {step:g} s: it is aliased (or sampled at its zeros) "
            f"and the run does not see it; {advice}"
        )
    samples = 1.0 / (f * step)
    if samples < MIN_EXCITATION_SAMPLES_PER_PERIOD:
        return (
            f"the excitation frequency {f:.6g} Hz has only {samples:.3g} samples per period at "
            f"run.dt = {step:g} s (Nyquist frequency {nyquist:.6g} Hz); {advice}"
        )
    return None


def nyquist_warning(signal: ArrayLike, dt: float, fraction: float = 1e-3) -> str | None:
    """Warn when a sampled excitation has energy just below the Nyquist frequency.

    A record that was low-pass filtered before sampling (or resampled with an anti-alias
    filter) has almost no energy near ``f_N = 1/(2 dt)``. When more than ``fraction`` of
    its energy lies in the top 10 % of the band, ``[0.9 f_N, f_N]``, content of the
    underlying motion at and above ``f_N`` has most likely been folded into the record. The
    energy shares are read from Welch's averaged periodogram (Hann window, segments of up
    to 1024 samples with half overlap, mean removed per segment; Welch 1967), row by row.

    A sampled signal cannot reveal everything: a sine at exactly ``f_N`` may be sampled at
    its zeros. Check declared frequencies with :func:`excitation_frequency_warning` too.

    Parameters
    ----------
    signal
        Excitation samples at ``dt``, ``(N,)`` or ``(B, N)`` (any unit, e.g. m/s²).
    dt
        Sample time (s), > 0.
    fraction
        Largest acceptable share of the energy in ``[0.9 f_N, f_N]``, in (0, 1).

    Returns
    -------
    str or None
        The warning for the worst row (its share, the band, the frequency of its peak there
        and what to do); ``None`` when every row is below ``fraction``, for records shorter
        than 16 samples, and for rows without energy (constant).
    """
    step = _positive(dt, "run.dt", "a positive time step in s")
    share_max = _positive(fraction, "fraction", "a share of the energy between 0 and 1")
    if share_max >= 1.0:
        raise ConfigError("fraction", fraction, "a share of the energy between 0 and 1")
    data = np.asarray(signal, dtype=np.float64)
    if data.ndim not in (1, 2):
        raise ConfigError("excitation", f"array of shape {data.shape}", "a (N,) or (B, N) record")
    if not np.all(np.isfinite(data)):
        raise ConfigError("excitation", "samples that are not finite", "finite samples")
    rows = data.reshape(-1, data.shape[-1])
    n = rows.shape[1]
    if n < 16:
        return None
    freq, psd = scipy.signal.welch(
        rows, fs=1.0 / step, window="hann", nperseg=min(n, 1024), detrend="constant", axis=-1
    )
    nyquist = 0.5 / step
    top = freq >= NYQUIST_TOP_BAND * nyquist
    total = psd.sum(axis=-1)
    high = psd[:, top].sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(total > 0.0, high / np.where(total > 0.0, total, 1.0), 0.0)
    worst = int(np.argmax(share))
    if share[worst] <= share_max:
        return None
    peak = float(freq[top][int(np.argmax(psd[worst, top]))])
    which = f" (run {worst} of the batch)" if data.ndim == 2 else ""
    return (
        f"{100.0 * share[worst]:.3g} % of the excitation's energy{which} lies between "
        f"{NYQUIST_TOP_BAND * nyquist:.4g} Hz and the Nyquist frequency {nyquist:.4g} Hz of "
        f"run.dt = {step:g} s (peak there at {peak:.4g} Hz): content of the motion at or "
        "above the Nyquist frequency has likely been aliased into the record; low-pass "
        f"filter the record below {0.8 * nyquist:.4g} Hz before sampling or resampling it, "
        "or use a smaller run.dt with a properly resampled record"
    )


# ----------------------------------------------------------------------------- memory


def recording_bytes(
    n_samples: int, batch: int, n_values_per_sample: int, itemsize: int = 8
) -> int:
    """Bytes of a recording: ``n_samples · batch · n_values_per_sample · itemsize``.

    Parameters
    ----------
    n_samples
        Recorded samples per signal and run.
    batch
        Runs of the batch B.
    n_values_per_sample
        Values recorded per sample and run (the number of recorded signals).
    itemsize
        Bytes per value; 8 for float64.

    Returns
    -------
    int
        Size in bytes (exact integer arithmetic).
    """
    return (
        _count(n_samples, "n_samples")
        * _count(batch, "batch")
        * _count(n_values_per_sample, "n_values_per_sample")
        * _count(itemsize, "itemsize")
    )


def check_memory(
    n_samples: int,
    batch: int,
    n_values: int,
    dt: float,
    available: int | None = None,
    *,
    log_interval: float | None = None,
    itemsize: int = 8,
    copies: int = 1,
) -> None:
    """Refuse a run whose recording would not fit in memory.

    With ``every = log_interval/dt`` ticks between recorded samples the recording holds
    ``⌈n_samples/every⌉`` samples (the executor's ``-(-n_steps // record_every)``) and
    takes ``copies · recording_bytes(⌈n_samples/every⌉, batch, n_values, itemsize)`` bytes,
    which must not exceed 80 % (:data:`MEMORY_MARGIN`) of ``available``. The smallest
    interval that fits is ``m · dt`` with ``m = ⌈n_samples / R⌉``, ``R`` the most samples
    that fit: ``⌈n/m⌉ ≤ R`` and no smaller ``m`` has that.

    Parameters
    ----------
    n_samples
        Ticks of the run at ``dt`` (``floor(duration/dt) + 1``).
    batch
        Runs of the batch B.
    n_values
        Values recorded per tick and run (the number of recorded signals).
    dt
        Time step (s), > 0.
    available
        Memory available (bytes); default :func:`available_memory` (no check when that is
        unknown).
    log_interval
        Current time between recorded samples (s), a whole multiple of ``dt``; default
        ``dt`` (every tick).
    itemsize
        Bytes per value; 8 for float64.
    copies
        Copies of the recording alive at the peak (2 when the recorded arrays are copied
        once more when the run ends).

    Raises
    ------
    ConfigError
        On ``run.log_interval`` (when one is given) or ``run.duration``, with the estimate
        and the usable memory in GiB, the smallest ``run.log_interval`` (a whole multiple of
        ``dt``) that fits and the longest ``run.duration`` at the current interval.
    """
    n = _count(n_samples, "n_samples")
    b = _count(batch, "batch")
    values = _count(n_values, "n_values")
    size = _count(itemsize, "itemsize")
    held = _count(copies, "copies")
    step = _positive(dt, "run.dt", "a positive time step in s")
    every = 1
    if log_interval is not None:
        interval = _positive(log_interval, "run.log_interval", "a whole multiple of run.dt")
        ratio = interval / step
        every = round(ratio)
        if every < 1 or abs(ratio - every) > 1e-9 * ratio:
            raise ConfigError("run.log_interval", log_interval, f"a whole multiple of {step:g} s")
    if available is None:
        available = available_memory()
        if available is None:
            return
    free = _count(available, "available")
    budget = math.floor(MEMORY_MARGIN * free)
    recorded = -(-n // every)
    need = held * recording_bytes(recorded, b, values, size)
    if need <= budget:
        return
    per_sample = held * recording_bytes(1, b, values, size)
    most = budget // per_sample
    estimate = (
        f"a recording that fits in memory: {recorded} samples × {b} runs × {values} values × "
        f"{size} B{f' × {held} copies' if held != 1 else ''} ≈ {need / GIB:.3g} GiB, but only "
        f"{budget / GIB:.3g} GiB may be used ({100 * MEMORY_MARGIN:g} % of the "
        f"{free / GIB:.3g} GiB available)"
    )
    if most >= 1:
        m = -(-n // most)
        longest = max(most * every - 1, 0) * step
        advice = (
            f"; set run.log_interval to {m * step:.12g} s or more (every {m} ticks of "
            f"run.dt = {step:g} s) or shorten run.duration to {longest:.12g} s"
        )
    else:
        advice = "; not even one sample per run fits, reduce the batch or the recorded signals"
    if log_interval is not None:
        raise ConfigError("run.log_interval", log_interval, estimate + advice)
    raise ConfigError("run.duration", (n - 1) * step if n else 0.0, estimate + advice)
