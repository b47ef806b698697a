"""Identification of the EFT servo-system from its two tests (003 "Identification of
critical parameters"; the tests: :mod:`hybridlab.methods.eft_identification`).

- :func:`fit_flow_curve`: the 21-point no-load flow curve from the detached stroke tests.
  Flow ``Q = A ẋ`` with ``ẋ`` by central differences of the measured stroke (003), after a
  zero-phase low-pass of the stroke and of the spool opening (to keep sensor noise out of
  the difference); the curve is the least-squares piecewise-linear function on the 21
  control points (hat functions at 10 % steps) through all ``(x_v, Q)`` samples of all
  tests — 003's "average of all test results at that spool opening" made exact.
- :func:`fit_servovalve`: ``K_s``, ``ω_v``, ``ζ_v`` of Eq. (4) from the valve sweep: the
  FRF from command voltage to spool opening (Welch H1) fitted by least squares on the
  complex log response with the model as the DSP sees it — Eq. (4) behind a zero-order
  hold, one sample late in the recording — and its low-frequency delay ``2ζ_v/ω_v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal as ss
from scipy.optimize import least_squares

from hybridlab.errors import HybridlabError
from hybridlab.identify.frf import estimate_frf
from hybridlab.plants.force_actuator import SPOOL_POINTS


@dataclass(frozen=True)
class FlowCurveFit:
    """The identified flow curve."""

    spool: np.ndarray
    """Spool openings of the control points (fractions), ``(21,)``."""
    flow: np.ndarray
    """No-load flow at the control points (m³/s), ``(21,)``."""
    samples: int
    """``(x_v, Q)`` samples used."""


def _lowpass(x: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    sos = ss.butter(4, cutoff, fs=1.0 / dt, output="sos")
    return ss.sosfiltfilt(sos, x, axis=-1)


def fit_flow_curve(
    stroke: np.ndarray,
    spool: np.ndarray,
    dt: float,
    piston_area: float,
    cutoff: float = 40.0,
    settle: float = 1.0,
) -> FlowCurveFit:
    """The 21-point flow curve from stroke tests (module docstring).

    Parameters
    ----------
    stroke, spool
        Measured stroke (m) and spool opening (fraction), ``(N,)`` or ``(B, N)`` (one row
        per test).
    dt
        Sample time (s).
    piston_area
        ``A`` (m²).
    cutoff
        Low-pass cutoff (Hz) before differencing.
    settle
        Time (s) left out at the start of each test.
    """
    x = np.atleast_2d(np.asarray(stroke, dtype=float))
    xv = np.atleast_2d(np.asarray(spool, dtype=float))
    if x.shape != xv.shape or x.shape[1] < 10:
        raise HybridlabError(f"stroke {x.shape} and spool {xv.shape}: two equal, long records")
    xf = _lowpass(x, dt, cutoff)
    vf = _lowpass(xv, dt, cutoff)
    q = piston_area * (xf[:, 2:] - xf[:, :-2]) / (2 * dt)
    xs = vf[:, 1:-1]
    start = int(settle / dt)
    q, xs = q[:, start:].ravel(), np.clip(xs[:, start:].ravel(), -1.0, 1.0)
    ok = np.isfinite(q) & np.isfinite(xs)
    q, xs = q[ok], xs[ok]
    basis = np.maximum(0.0, 1.0 - np.abs(xs[:, None] - SPOOL_POINTS[None, :]) / 0.1)
    covered = basis.sum(axis=0) > 0
    if not covered.all():
        missing = ", ".join(f"{100 * p:.0f} %" for p in SPOOL_POINTS[~covered])
        raise HybridlabError(f"the tests never reach the spool openings {missing}")
    flow = np.linalg.lstsq(basis, q, rcond=None)[0]
    return FlowCurveFit(SPOOL_POINTS.copy(), flow, int(q.size))


@dataclass(frozen=True)
class ServovalveFit:
    """The identified Eq. (4)."""

    valve_gain: float
    """``K_s`` (spool fraction per volt)."""
    frequency: float
    """``ω_v/2π`` (Hz)."""
    damping: float
    """``ζ_v``."""

    @property
    def delay(self) -> float:
        """Low-frequency response delay ``2ζ_v/ω_v`` (s)."""
        return 2 * self.damping / (2 * np.pi * self.frequency)


def servovalve_response(
    frequency: np.ndarray, valve_gain: float, f_v: float, zeta_v: float, dt: float
) -> np.ndarray:
    """Eq. (4) as recorded: ZOH-discretised at ``dt``, the output one sample early
    (sample ``k`` of the recording is the spool at ``t_{k+1}``), at ``frequency`` (Hz)."""
    w = 2 * np.pi * f_v
    num, den, _ = ss.cont2discrete(([valve_gain * w**2], [1.0, 2 * zeta_v * w, w**2]), dt)
    z = np.exp(2j * np.pi * np.asarray(frequency) * dt)
    return z * np.polyval(np.ravel(num), z) / np.polyval(den, z)


def fit_servovalve(
    command: np.ndarray,
    spool: np.ndarray,
    dt: float,
    p_gain: float = 1.0,
    band: tuple[float, float] = (2.0, 95.0),
    nperseg: int = 1 << 14,
) -> ServovalveFit:
    """``K_s``, ``f_v``, ``ζ_v`` of Eq. (4) from a valve sweep (module docstring).

    Parameters
    ----------
    command
        The command voltage (V), ``(N,)``; the valve sees ``G_p`` times it.
    spool
        The measured spool opening (fraction), ``(N,)``.
    dt
        Sample time (s).
    p_gain
        ``G_p`` of the controller during the test (003: 1).
    band
        Frequencies (Hz) fitted.
    nperseg
        Welch segment length (samples).
    """
    frf = estimate_frf(p_gain * np.asarray(command), np.asarray(spool), dt, nperseg=nperseg)
    keep = (frf.frequency >= band[0]) & (frf.frequency <= band[1]) & (frf.coherence > 0.9)
    if keep.sum() < 10:
        raise HybridlabError("the sweep has too few coherent frequencies in the band")
    f, h = frf.frequency[keep], frf.response[keep]

    def residual(theta: np.ndarray) -> np.ndarray:
        model = servovalve_response(f, theta[0], theta[1], theta[2], dt)
        r = np.log(h / model)
        return np.concatenate([r.real, r.imag])

    guess = np.array([abs(h[0]), f[np.argmin(np.abs(np.angle(h) + np.pi / 2))], 0.7])
    sol = least_squares(residual, guess, bounds=([1e-6, 1.0, 0.05], [10.0, 1e3, 5.0]))
    return ServovalveFit(float(sol.x[0]), float(sol.x[1]), float(sol.x[2]))
