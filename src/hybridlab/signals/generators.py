"""Synthetic ground motions: harmonic, swept-sine, band-limited noise and Kanai–Tajimi.

Every generator takes SI values (m/s², Hz, s) and returns a
:class:`~hybridlab.signals.motion.GroundMotion` sampled at ``t_k = k·dt`` for
``k = 0 … floor(duration/dt)``, i.e. the last sample is at ``duration`` when it is a
multiple of ``dt``. The random generators draw from ``numpy.random.default_rng(seed)``,
so a seed reproduces the motion exactly.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

from hybridlab.errors import ConfigError
from hybridlab.signals.motion import GroundMotion, _check_positive, grid_count


def _number(key: str, value: object, expected: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ConfigError(key, value, expected)
    number = float(value)
    if not math.isfinite(number):
        raise ConfigError(key, value, expected)
    return number


def _non_negative(key: str, value: object, unit: str) -> float:
    number = _number(key, value, f"a finite number ≥ 0 ({unit})")
    if number < 0.0:
        raise ConfigError(key, value, f"a finite number ≥ 0 ({unit})")
    return number


def _grid(duration: float, dt: float) -> np.ndarray:
    """Sample times ``k·dt`` in ``[0, duration]`` (s)."""
    length = _check_positive("duration", duration, "s")
    step = _check_positive("dt", dt, "s")
    if length < step:
        raise ConfigError("duration", duration, f"a duration ≥ dt = {step:g} s")
    return np.arange(grid_count(length, step), dtype=np.float64) * step


def _seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or int(seed) < 0:
        raise ConfigError("seed", seed, "a non-negative integer")
    return int(seed)


def sine(
    amplitude: float,
    frequency: float,
    duration: float,
    dt: float,
    ramp: float = 0.0,
    phase: float = 0.0,
    name: str = "",
) -> GroundMotion:
    """Harmonic ground acceleration with an optional linear ramp-up.

    ``a_g(t) = A · r(t) · sin(2π f t + φ)``, with ``r(t) = min(t / t_r, 1)`` for a ramp time
    ``t_r > 0`` and ``r ≡ 1`` for ``t_r = 0`` (the resonance sinusoidal inputs of 000 §5.2.3,
    e.g. "Sin 1 Hz, 5 gal").

    Parameters
    ----------
    amplitude
        Steady amplitude ``A`` (m/s²), ≥ 0.
    frequency
        Frequency ``f`` (Hz), > 0.
    duration
        End time (s), ≥ ``dt``.
    dt
        Time step (s), > 0.
    ramp
        Ramp-up time ``t_r`` (s), ≥ 0.
    phase
        Phase ``φ`` (rad).
    name
        Label; default ``"sine <f> Hz"``.

    Returns
    -------
    GroundMotion
    """
    amp = _non_negative("amplitude", amplitude, "m/s²")
    freq = _check_positive("frequency", frequency, "Hz")
    t_r = _non_negative("ramp", ramp, "s")
    phi = _number("phase", phase, "a finite phase (rad)")
    t = _grid(duration, dt)
    envelope = np.minimum(t / t_r, 1.0) if t_r > 0.0 else np.ones_like(t)
    acc = amp * envelope * np.sin(2.0 * np.pi * freq * t + phi)
    return GroundMotion(float(dt), acc, name or f"sine {freq:g} Hz")


def sweep(
    amplitude: float,
    f_start: float,
    f_end: float,
    duration: float,
    dt: float,
    method: str = "linear",
    name: str = "",
) -> GroundMotion:
    """Constant-amplitude swept sine ``a_g(t) = A sin θ(t)`` (000 §3.5: 10 gal, 0.1–5 Hz).

    The instantaneous frequency ``f(t) = θ'(t)/(2π)`` runs from ``f₀`` at ``t = 0`` to
    ``f₁`` at ``t = T`` (``T`` = ``duration``):

    - ``"linear"``: ``f(t) = f₀ + (f₁ − f₀) t/T``, ``θ(t) = 2π (f₀ t + (f₁ − f₀) t²/(2T))``;
    - ``"log"``: ``f(t) = f₀ (f₁/f₀)^(t/T)``,
      ``θ(t) = 2π f₀ T / ln(f₁/f₀) · ((f₁/f₀)^(t/T) − 1)`` (``θ = 2π f₀ t`` if f₁ = f₀).

    Parameters
    ----------
    amplitude
        Amplitude ``A`` (m/s²), ≥ 0.
    f_start, f_end
        Start and end frequencies (Hz), > 0 (``f_start`` may be 0 for ``"linear"``).
    duration
        Sweep time ``T`` (s), ≥ ``dt``.
    dt
        Time step (s), > 0.
    method
        ``"linear"`` or ``"log"``.
    name
        Label; default ``"sweep <f0>-<f1> Hz"``.
    """
    amp = _non_negative("amplitude", amplitude, "m/s²")
    if method not in ("linear", "log"):
        raise ConfigError("method", method, "'linear' or 'log'")
    if method == "linear":
        f0 = _non_negative("f_start", f_start, "Hz")
    else:
        f0 = _check_positive("f_start", f_start, "Hz")
    f1 = _check_positive("f_end", f_end, "Hz")
    t = _grid(duration, dt)
    big_t = float(duration)
    if method == "linear":
        theta = 2.0 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2.0 * big_t))
    else:
        ratio = f1 / f0
        if math.isclose(ratio, 1.0, rel_tol=1e-12):
            theta = 2.0 * np.pi * f0 * t
        else:
            log_ratio = math.log(ratio)
            theta = 2.0 * np.pi * f0 * big_t / log_ratio * np.expm1(t / big_t * log_ratio)
    return GroundMotion(float(dt), amp * np.sin(theta), name or f"sweep {f0:g}-{f1:g} Hz")


def band_limited_white_noise(
    rms: float,
    f_low: float,
    f_high: float,
    duration: float,
    dt: float,
    seed: int,
    name: str = "",
) -> GroundMotion:
    """Gaussian noise with a brick-wall band ``[f_low, f_high]``, scaled to an RMS value.

    ``w = default_rng(seed).standard_normal(N)``; its real FFT ``W_j`` at
    ``f_j = j/(N dt)`` is zeroed outside ``f_low ≤ f_j ≤ f_high``, transformed back and
    scaled so that ``sqrt(mean(a_g²)) = rms`` exactly. (000 §4.2 identifies the slab by a
    white-noise excitation.)

    Parameters
    ----------
    rms
        Root-mean-square acceleration (m/s²), > 0.
    f_low, f_high
        Band edges (Hz): ``0 ≤ f_low < f_high``; ``f_high`` is capped at the Nyquist
        frequency ``1/(2 dt)``; the band must contain at least one FFT bin.
    duration
        End time (s), ≥ ``dt``.
    dt
        Time step (s), > 0.
    seed
        Non-negative integer seed of ``numpy.random.default_rng``.
    name
        Label; default ``"noise <f_low>-<f_high> Hz"``.
    """
    target = _check_positive("rms", rms, "m/s²")
    lo = _non_negative("f_low", f_low, "Hz")
    hi = _check_positive("f_high", f_high, "Hz")
    if hi <= lo:
        raise ConfigError("f_high", f_high, f"a frequency above f_low = {lo:g} Hz")
    t = _grid(duration, dt)
    rng = np.random.default_rng(_seed(seed))
    white = rng.standard_normal(t.size)
    spectrum = np.fft.rfft(white)
    freq = np.fft.rfftfreq(t.size, float(dt))
    band = (freq >= lo) & (freq <= hi)
    if not np.any(band & (freq > 0.0)):
        raise ConfigError(
            "f_low",
            f_low,
            f"a band [f_low, f_high] that holds a non-zero FFT bin (spacing {freq[1]:g} Hz)"
            if freq.size > 1
            else "a duration long enough for an FFT bin",
        )
    spectrum[~band] = 0.0
    acc = np.fft.irfft(spectrum, n=t.size)
    acc *= target / math.sqrt(float(np.mean(acc**2)))
    return GroundMotion(float(dt), acc, name or f"noise {lo:g}-{hi:g} Hz")


def jennings_envelope(t: np.ndarray, t_rise: float, t_strong: float, decay: float) -> np.ndarray:
    """Jennings-type amplitude envelope (Jennings, Housner & Tsai 1968).

    ``e(t) = (t/t₁)²`` for ``t < t₁``; ``1`` for ``t₁ ≤ t ≤ t₂``;
    ``exp(−c (t − t₂))`` for ``t > t₂``, with ``t₁ = t_rise``, ``t₂ = t_rise + t_strong``
    and ``c = decay``.

    Parameters
    ----------
    t
        Times (s).
    t_rise
        Rise time ``t₁`` (s), ≥ 0.
    t_strong
        Length of the strong (constant) phase ``t₂ − t₁`` (s), ≥ 0.
    decay
        Decay rate ``c`` (1/s), ≥ 0.

    Returns
    -------
    numpy.ndarray
        Envelope values in [0, 1] (dimensionless), same shape as ``t``.
    """
    t1 = _non_negative("envelope.t_rise", t_rise, "s")
    strong = _non_negative("envelope.t_strong", t_strong, "s")
    c = _non_negative("envelope.decay", decay, "1/s")
    t2 = t1 + strong
    t = np.asarray(t, dtype=np.float64)
    rise = (t / t1) ** 2 if t1 > 0.0 else np.ones_like(t)
    tail = np.exp(-c * np.maximum(t - t2, 0.0))
    return np.where(t < t1, rise, np.where(t <= t2, 1.0, tail))


def kanai_tajimi_filter(omega_g: float, zeta_g: float) -> tuple[np.ndarray, np.ndarray]:
    """Continuous Kanai–Tajimi transfer function from bedrock white noise to ground acceleration.

    ``H(s) = (2ζ_g ω_g s + ω_g²) / (s² + 2ζ_g ω_g s + ω_g²)``: the absolute acceleration
    ``a_g = ẍ_f + w`` of a soil oscillator ``ẍ_f + 2ζ_g ω_g ẋ_f + ω_g² x_f = −w`` driven by
    the bedrock acceleration ``w`` (Kanai 1957, Tajimi 1960). Its power spectrum is
    ``S(ω) = S₀ (ω_g⁴ + 4ζ_g² ω_g² ω²) / ((ω_g² − ω²)² + 4ζ_g² ω_g² ω²)``.

    Parameters
    ----------
    omega_g
        Soil frequency ``ω_g`` (rad/s), > 0.
    zeta_g
        Soil damping ratio ``ζ_g`` (dimensionless), > 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator coefficients in descending powers of ``s``.
    """
    w = _check_positive("omega_g", omega_g, "rad/s")
    z = _check_positive("zeta_g", zeta_g, "dimensionless")
    return np.array([2.0 * z * w, w**2]), np.array([1.0, 2.0 * z * w, w**2])


SYNTHETIC_EARTHQUAKE_ENVELOPE: tuple[float, float, float] = (2.0, 8.0, 0.4)
"""Default Jennings envelope ``(t_rise, t_strong, decay)``: 2 s rise, 8 s strong phase,
decay 0.4 1/s (used by :func:`kanai_tajimi` and :func:`synthetic_earthquake`)."""


def kanai_tajimi(
    peak: float,
    duration: float,
    dt: float,
    seed: int,
    omega_g: float = 15.6,
    zeta_g: float = 0.6,
    envelope: tuple[float, float, float] = SYNTHETIC_EARTHQUAKE_ENVELOPE,
    name: str = "",
) -> GroundMotion:
    """Non-stationary Kanai–Tajimi ground acceleration scaled to a peak value.

    1. ``w_k = default_rng(seed).standard_normal(N)`` (bedrock white noise, held constant
       over each step);
    2. ``a_k`` = output of the Kanai–Tajimi filter :func:`kanai_tajimi_filter`
       ``H(s) = (2ζ_g ω_g s + ω_g²)/(s² + 2ζ_g ω_g s + ω_g²)`` driven by ``w`` from rest,
       discretised exactly for a zero-order-hold input (``scipy.signal.cont2discrete``,
       ZOH);
    3. multiplied by the Jennings envelope :func:`jennings_envelope` ``e(t_k)``;
    4. scaled so that ``max_k |a_g(t_k)| = peak``.

    The defaults ``ω_g = 15.6 rad/s``, ``ζ_g = 0.6`` are the firm-soil values of Kanai and
    Tajimi.

    Parameters
    ----------
    peak
        Peak ground acceleration (m/s²), > 0.
    duration
        End time (s), ≥ ``dt``.
    dt
        Time step (s), > 0.
    seed
        Non-negative integer seed.
    omega_g
        Soil frequency (rad/s), > 0.
    zeta_g
        Soil damping ratio (dimensionless), > 0.
    envelope
        ``(t_rise, t_strong, decay)``: rise time (s), length of the strong phase (s) and
        decay rate (1/s) of the envelope.
    name
        Label; default ``"Kanai-Tajimi seed <seed>"``.
    """
    target = _check_positive("peak", peak, "m/s²")
    t = _grid(duration, dt)
    try:
        t_rise, t_strong, decay = envelope
    except (TypeError, ValueError):
        raise ConfigError(
            "envelope", envelope, "a tuple (t_rise (s), t_strong (s), decay (1/s))"
        ) from None
    env = jennings_envelope(t, t_rise, t_strong, decay)
    num, den = kanai_tajimi_filter(omega_g, zeta_g)
    numd, dend, _ = scipy.signal.cont2discrete((num, den), float(dt), method="zoh")
    rng = np.random.default_rng(_seed(seed))
    white = rng.standard_normal(t.size)
    filtered = scipy.signal.lfilter(np.ravel(numd), dend, white)
    acc = env * filtered
    acc *= target / float(np.max(np.abs(acc)))
    return GroundMotion(float(dt), acc, name or f"Kanai-Tajimi seed {int(seed)}")


def synthetic_earthquake(seed: int = 2024) -> GroundMotion:
    """The project's default synthetic earthquake, "synthetic KT 30 gal".

    :func:`kanai_tajimi` with peak 0.30 m/s² (30 gal, the level of the ECNS/KBNS hybrid
    tests of 000 Table 5.6), 20 s at ``dt = 0.005`` s, ``ω_g = 15.6`` rad/s, ``ζ_g = 0.6`` and
    the envelope :data:`SYNTHETIC_EARTHQUAKE_ENVELOPE` (strong phase 2–10 s, then
    ``exp(−0.4 (t − 10))``).

    Parameters
    ----------
    seed
        Random seed (default 2024).
    """
    return kanai_tajimi(
        peak=0.30,
        duration=20.0,
        dt=0.005,
        seed=seed,
        envelope=SYNTHETIC_EARTHQUAKE_ENVELOPE,
        name="synthetic KT 30 gal",
    )
