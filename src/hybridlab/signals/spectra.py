"""Fourier amplitude spectra and linear elastic response spectra.

The response spectrum uses the exact recurrence of Nigam & Jennings (1969) for a damped
SDOF oscillator driven by a ground acceleration that varies linearly within each time step.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError
from hybridlab.signals.motion import GroundMotion, _check_positive


def fourier_amplitude_spectrum(x: ArrayLike, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Fourier amplitude spectrum ``|X(f)| ≈ |Σ_k x_k e^{−i2πf t_k}| · dt``.

    The discrete estimate of the continuous transform ``X(f) = ∫ x(t) e^{−i2πft} dt`` at
    ``f_j = j / (N dt)``, ``j = 0 … ⌊N/2⌋``: ``|rfft(x)_j| · dt``. A sine of amplitude ``A``
    with an integer number of cycles in ``T = N dt`` gives ``A T / 2`` at its frequency.

    Parameters
    ----------
    x
        Signal, ``(N,)`` or batched ``(B, N)`` (time on the last axis), in any unit ``u``.
    dt
        Time step (s), > 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Frequencies (Hz) ``(⌊N/2⌋+1,)`` and amplitudes (u·s) ``(…, ⌊N/2⌋+1)``.
    """
    step = _check_positive("dt", dt, "s")
    data = np.asarray(x, dtype=np.float64)
    if data.ndim not in (1, 2) or data.shape[-1] == 0:
        raise ConfigError("x", f"array of shape {data.shape}", "an array (N,) or (B, N)")
    n = data.shape[-1]
    freq = np.fft.rfftfreq(n, step)
    amplitude = np.abs(np.fft.rfft(data, axis=-1)) * step
    return freq, amplitude


def nigam_jennings_coefficients(
    omega: np.ndarray, damping: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact step matrices for ``ü + 2ζωu̇ + ω²u = −a_g`` with piecewise-linear ``a_g``.

    ``[u, u̇]_{k+1} = A [u, u̇]_k + B [a_k, a_{k+1}]`` (Nigam & Jennings 1969), with
    ``s = √(1−ζ²)``, ``ω_d = ωs``, ``E = e^{−ζωΔt}``, ``S = sin ω_dΔt``, ``C = cos ω_dΔt``:

    - ``a11 = E (ζ/s S + C)``, ``a12 = E S/ω_d``, ``a21 = −(ω/s) E S``,
      ``a22 = E (C − ζ/s S)``;
    - ``b11 = E [(q + ζ/ω) S/ω_d + (r + 1/ω²) C] − r``,
      ``b12 = −E [q S/ω_d + r C] − 1/ω² + r``,
    - ``b21 = E [(q + ζ/ω)(C − ζ/s S) − (r + 1/ω²)(ω_d S + ζω C)] + 1/(ω²Δt)``,
      ``b22 = −E [q (C − ζ/s S) − r (ω_d S + ζω C)] − 1/(ω²Δt)``,

    where ``q = (2ζ² − 1)/(ω²Δt)`` and ``r = 2ζ/(ω³Δt)``.

    Parameters
    ----------
    omega
        Natural circular frequencies ω (rad/s), ``(P,)``, > 0.
    damping
        Damping ratio ζ, 0 ≤ ζ < 1.
    dt
        Time step Δt (s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``A`` and ``B``, each ``(P, 2, 2)``; ``B`` maps ground acceleration (m/s²) to
        displacement (m) and velocity (m/s).
    """
    w = np.asarray(omega, dtype=np.float64)
    z = float(damping)
    s = math.sqrt(1.0 - z * z)
    wd = w * s
    e = np.exp(-z * w * dt)
    sn = np.sin(wd * dt)
    cs = np.cos(wd * dt)
    q = (2.0 * z * z - 1.0) / (w**2 * dt)
    r = 2.0 * z / (w**3 * dt)
    c_minus = cs - z / s * sn
    d_term = wd * sn + z * w * cs
    a = np.empty((*w.shape, 2, 2))
    a[..., 0, 0] = e * (z / s * sn + cs)
    a[..., 0, 1] = e * sn / wd
    a[..., 1, 0] = -w / s * e * sn
    a[..., 1, 1] = e * c_minus
    b = np.empty_like(a)
    b[..., 0, 0] = e * ((q + z / w) * sn / wd + (r + 1.0 / w**2) * cs) - r
    b[..., 0, 1] = -e * (q * sn / wd + r * cs) - 1.0 / w**2 + r
    b[..., 1, 0] = e * ((q + z / w) * c_minus - (r + 1.0 / w**2) * d_term) + 1.0 / (w**2 * dt)
    b[..., 1, 1] = -e * (q * c_minus - r * d_term) - 1.0 / (w**2 * dt)
    return a, b


def response_spectrum(
    motion: GroundMotion, periods: ArrayLike, damping: float = 0.05
) -> dict[str, np.ndarray]:
    """Linear elastic response spectra of a ground motion.

    For each period ``T`` (``ω = 2π/T``) the relative displacement ``u`` of
    ``ü + 2ζωu̇ + ω²u = −a_g(t)`` from rest is computed by the exact piecewise-linear
    recurrence :func:`nigam_jennings_coefficients`, vectorised over the periods. Then

    - ``sd = max |u|`` (m), ``sv = max |u̇|`` (m/s, true relative velocity),
    - ``psv = ω sd`` (m/s), ``psa = ω² sd`` (m/s², pseudo-acceleration),
    - ``sa = max |ü + a_g| = max |2ζωu̇ + ω²u|`` (m/s², absolute acceleration).

    Maxima are taken over the samples of the record.

    Parameters
    ----------
    motion
        Ground motion (m/s²).
    periods
        Natural periods (s), ``(P,)`` or scalar, all > 0.
    damping
        Damping ratio ζ (dimensionless), 0 ≤ ζ < 1.

    Returns
    -------
    dict[str, numpy.ndarray]
        ``"periods"``, ``"sd"``, ``"sv"``, ``"psv"``, ``"psa"``, ``"sa"``, each ``(P,)``.
    """
    t = np.atleast_1d(np.asarray(periods, dtype=np.float64))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(t <= 0.0):
        raise ConfigError("periods", periods, "a non-empty 1-D array of periods > 0 (s)")
    if isinstance(damping, bool) or not isinstance(damping, int | float | np.floating):
        raise ConfigError("damping", damping, "a damping ratio 0 ≤ ζ < 1")
    zeta = float(damping)
    if not (0.0 <= zeta < 1.0):
        raise ConfigError("damping", damping, "a damping ratio 0 ≤ ζ < 1")
    omega = 2.0 * np.pi / t
    a_mat, b_mat = nigam_jennings_coefficients(omega, zeta, motion.dt)
    ag = np.asarray(motion.acceleration)
    # Forcing of each step for every period, (N-1, P) each.
    f_u = np.outer(ag[:-1], b_mat[:, 0, 0]) + np.outer(ag[1:], b_mat[:, 0, 1])
    f_v = np.outer(ag[:-1], b_mat[:, 1, 0]) + np.outer(ag[1:], b_mat[:, 1, 1])
    a11, a12 = a_mat[:, 0, 0], a_mat[:, 0, 1]
    a21, a22 = a_mat[:, 1, 0], a_mat[:, 1, 1]
    u = np.zeros((ag.size, t.size))
    v = np.zeros((ag.size, t.size))
    for k in range(ag.size - 1):
        u[k + 1] = a11 * u[k] + a12 * v[k] + f_u[k]
        v[k + 1] = a21 * u[k] + a22 * v[k] + f_v[k]
    sd = np.max(np.abs(u), axis=0)
    sv = np.max(np.abs(v), axis=0)
    sa = np.max(np.abs(2.0 * zeta * omega * v + omega**2 * u), axis=0)
    return {
        "periods": t,
        "sd": sd,
        "sv": sv,
        "psv": omega * sd,
        "psa": omega**2 * sd,
        "sa": sa,
    }
