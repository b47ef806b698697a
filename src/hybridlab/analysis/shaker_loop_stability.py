"""Stability of the compensated shaker loop of 000 §4.4.2 Fig. 4.20: poles, margins, critical K_p.

The closed loop of :class:`~hybridlab.control.shaker_compensation.ShakerCompensator` and the
shaker of Eq. (4.7) is assembled as one discrete state space from the blocks' own state
spaces (:func:`closed_loop_state_space`); its eigenvalues are the closed-loop poles (stable:
all strictly inside the unit circle). The gain and phase margins are read off the loop
transfer ``L(z)`` broken at the command voltage
(:func:`~hybridlab.analysis.shaker_loop_response.loop_transfer`): the gain margin is
``-20 log10 |L|`` at a phase crossover (``Im L = 0``, ``Re L < 0``), the phase margin
``180 - |arg L|`` (deg) at a gain crossover (``|L| = 1``). The critical ``K_p`` is where the
spectral radius reaches 1 with the other gains fixed. :func:`stability_report` gathers them
(``hybridlab stability``, docs/shaker_tuning.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from hybridlab.analysis.shaker_loop_response import loop_transfer
from hybridlab.control.lti import SOSFilter, StateSpaceMatrices, series
from hybridlab.control.pid import PID, PIDGains
from hybridlab.control.shaker_compensation import (
    CONTROLLER_UNITS_PER_SI,
    Prefilter,
    resolve_prefilter,
)
from hybridlab.errors import ConfigError
from hybridlab.plants.shaker import VelocityModeShaker

_DC_ZERO_TOL = 1e-5


def _fir_times_pid(gains: PIDGains, dt: float) -> StateSpaceMatrices:
    """``C(z) (1 - z^-1)``: the PID with its integrator pole cancelled, as a 2-tap FIR."""
    kp, ki, kd = float(gains.kp), float(gains.ki), float(gains.kd)
    b0 = kp + 0.5 * ki * dt + kd / dt
    b1 = -kp + 0.5 * ki * dt - 2.0 * kd / dt
    b2 = kd / dt
    return (
        np.array([[0.0, 0.0], [1.0, 0.0]]),
        np.array([[1.0], [0.0]]),
        np.array([[b1, b2]]),
        np.array([[b0]]),
    )


def _without_dc_zero(sos: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Sections with one real zero at ``z = 1`` divided out, or ``None`` if there is none."""
    best = None
    for k, row in enumerate(sos):
        if row[0] == 0.0:
            continue
        roots = np.roots(row[:3])
        for i, r in enumerate(roots):
            dist = abs(r - 1.0)
            if abs(r.imag) == 0.0 and dist < _DC_ZERO_TOL and (best is None or dist < best[0]):
                other = roots[1 - i].real if roots.size == 2 else 0.0
                best = (dist, k, other)
    if best is None:
        return None
    _, k, other = best
    out = sos.copy()
    out[k, :3] = [sos[k, 0], -sos[k, 0] * other, 0.0]
    return out


def closed_loop_state_space(
    gains: PIDGains,
    dt: float,
    prefilter: Prefilter | None = None,
    minimal: bool = False,
) -> StateSpaceMatrices:
    """State space of the closed loop from the blocks' state spaces.

    Input the command ``v_cmd,k`` (m/s), output ``y_k = v_{k+1}`` (m/s). The state is
    ``(plant x_k, v_k, x_stroke,k, PID, post-filter, pre-filter)`` exactly as stepped by
    :func:`~hybridlab.analysis.shaker_tuning.closed_loop_simulation` (scalar gains only).

    Parameters
    ----------
    gains, dt, prefilter
        As in :func:`~hybridlab.analysis.shaker_tuning.closed_loop_simulation`.
    minimal
        Remove the two modes that never reach the voltage and sit at ``z = 1`` for every
        gain: (i) a constant offset of the PID integral, blocked by the DC zero of the
        post-filter (the trapezoid integrator and that zero are replaced by the 2-tap FIR
        ``C(z)(1 - z^-1)``, the zero taken as exactly at 1), or the integral state itself
        when ``K_i = 0``; (ii) the stroke state when ``K_di = 0``. The remaining modes are
        the closed-loop poles.
    """
    if gains.batch_size is not None:
        raise ConfigError("gains", "arrays", "a scalar gain set")
    sos, pgain = resolve_prefilter(prefilter, dt)
    pre = SOSFilter(sos, dt, pgain)
    plant = VelocityModeShaker(dt)
    a_f, b_f, c_f, _ = plant.state_space()
    kdi = float(gains.kdi)
    n_pl = plant.A.shape[0]
    if minimal and kdi == 0.0:
        keep = np.arange(n_pl + 1)
        a_f, b_f, c_f = a_f[np.ix_(keep, keep)], b_f[keep], c_f[:1, keep]
        c_w = CONTROLLER_UNITS_PER_SI * c_f[0:1]
    else:
        c_w = CONTROLLER_UNITS_PER_SI * (c_f[0:1] + kdi * c_f[1:2])
    merged = _without_dc_zero(sos) if minimal and float(gains.ki) != 0.0 else None
    kg = float(gains.kg1) * float(gains.kg2)
    if merged is not None:
        pid = _fir_times_pid(gains, dt)
        post = SOSFilter(merged, dt, pgain * kg).state_space()
    else:
        pid = PID(gains.kp, gains.ki, gains.kd, dt).state_space()
        if minimal and float(gains.ki) == 0.0:  # the unused integral state is dropped
            pid = (pid[0][1:, 1:], pid[1][1:], pid[2][:, 1:], pid[3])
        post = SOSFilter(sos, dt, pgain * kg).state_space()
    a_k, b_k, c_k, d_k = series(pid, post)
    a_p, b_p, c_p, d_p = pre.state_space()
    b_p, d_p = CONTROLLER_UNITS_PER_SI * b_p, CONTROLLER_UNITS_PER_SI * d_p  # input in kine
    nf, nk, npre = a_f.shape[0], a_k.shape[0], a_p.shape[0]
    # e = P r - w;  u = C_K x_K + D_K e
    ce = np.hstack([-c_w, np.zeros((1, nk)), c_p])
    de = d_p
    cu = np.hstack([np.zeros((1, nf)), c_k, np.zeros((1, npre))]) + d_k @ ce
    du = d_k @ de
    a = np.zeros((nf + nk + npre,) * 2)
    a[:nf, :nf] = a_f
    a[:nf] += b_f @ cu
    a[nf : nf + nk, nf : nf + nk] = a_k
    a[nf : nf + nk] += b_k @ ce
    a[nf + nk :, nf + nk :] = a_p
    b = np.vstack([b_f @ du, b_k @ de, b_p])
    # y_k = v_{k+1}: the velocity row of the plant's next state
    c = a[n_pl : n_pl + 1].copy()
    d = b[n_pl : n_pl + 1].copy()
    return a, b, c, d


@dataclass(frozen=True)
class StabilityReport:
    """Stability of the shaker loop with one gain set.

    Attributes
    ----------
    stable
        All closed-loop poles strictly inside the unit circle.
    max_pole_modulus
        Spectral radius of the minimal closed-loop state matrix
        (:func:`closed_loop_state_space` with ``minimal=True``).
    dominant_pole_hz
        Frequency (Hz) of the pole of largest modulus.
    gain_margin_db
        Smallest ``-20 log10 |L|`` over the phase crossovers of :func:`loop_transfer`
        (negative when the loop is unstable); ``inf`` if there is none.
    phase_crossover_hz
        Frequency (Hz) of that phase crossover.
    phase_margin_deg
        Smallest ``180 - |arg L|`` (deg) over the gain crossovers ``|L| = 1``.
    gain_crossover_hz
        Frequency (Hz) of that gain crossover.
    phase_crossovers_hz, gain_crossovers_hz
        All crossovers found between 1 mHz and the Nyquist frequency (Hz).
    critical_kp
        Smallest ``K_p >= 0`` at which the loop (other gains fixed) is unstable, found by
        bisection on the spectral radius (``0`` if unstable at ``K_p = 0``, ``inf`` if stable
        up to the scan limit).
    """

    stable: bool
    max_pole_modulus: float
    dominant_pole_hz: float
    gain_margin_db: float
    phase_crossover_hz: float
    phase_margin_deg: float
    gain_crossover_hz: float
    phase_crossovers_hz: tuple[float, ...]
    gain_crossovers_hz: tuple[float, ...]
    critical_kp: float


def _frequency_grid(dt: float, points: int) -> NDArray[np.float64]:
    return np.geomspace(1e-3, 0.4999 / dt, points)


def _crossings(values: NDArray[np.float64]) -> NDArray[np.bool_]:
    """True at ``i`` where ``values`` changes sign between ``i`` and ``i+1`` (last axis)."""
    s = np.signbit(values)
    return s[..., 1:] != s[..., :-1]


def gain_margins_db(
    gains: PIDGains, dt: float, prefilter: Prefilter | None = None, points: int = 6000
) -> NDArray[np.float64] | float:
    """Gain margin (dB) of :func:`loop_transfer` on a log grid, batched over ``(B,)`` gains.

    Phase crossovers (``Im L`` changes sign with ``Re L < 0``) are located by linear
    interpolation between grid points; the margin is the smallest ``-20 log10 |L|`` there.
    """
    f = _frequency_grid(dt, points)
    loop = np.atleast_2d(loop_transfer(f, gains, dt, prefilter))
    cross = _crossings(loop.imag)
    t = loop.imag[:, :-1] / (loop.imag[:, :-1] - loop.imag[:, 1:])
    with np.errstate(invalid="ignore", divide="ignore"):
        re = loop.real[:, :-1] + t * (loop.real[:, 1:] - loop.real[:, :-1])
        db = np.where(cross & (re < 0.0), -20.0 * np.log10(-re), np.inf)
    out = db.min(axis=1)
    return float(out[0]) if gains.batch_size is None else out


def _refine(fun: Callable[[float], float], lo: float, hi: float) -> float:
    """Root of ``fun`` in ``[lo, hi]`` (log-frequency bisection/Brent)."""
    root = scipy.optimize.brentq(lambda u: fun(np.exp(u)), np.log(lo), np.log(hi), xtol=1e-12)
    return float(np.exp(root))


def spectral_radius(gains: PIDGains, dt: float, prefilter: Prefilter | None = None) -> float:
    """Largest closed-loop pole modulus (:func:`closed_loop_state_space`, ``minimal=True``)."""
    a = closed_loop_state_space(gains, dt, prefilter, minimal=True)[0]
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def critical_kp(
    gains: PIDGains,
    dt: float,
    prefilter: Prefilter | None = None,
    kp_max: float | None = None,
    points: int = 81,
) -> float:
    """Smallest ``K_p`` at which the loop loses stability, the other gains fixed.

    ``K_p`` is scanned on ``points`` values in ``[0, kp_max]`` (default
    ``max(5 K_p, 0.1)`` V/kine) and the first stable→unstable change is bisected on the
    spectral radius of :func:`closed_loop_state_space` (``minimal=True``) to 1e-9 relative.
    Returns 0 when the loop is unstable at ``K_p = 0`` and ``inf`` when it stays stable.
    """
    prefilter = resolve_prefilter(prefilter, dt)
    top = max(5.0 * abs(float(gains.kp)), 0.1) if kp_max is None else float(kp_max)
    grid = np.linspace(0.0, top, points)

    def rho(kp: float) -> float:
        return spectral_radius(replace(gains, kp=kp), dt, prefilter)

    radii = np.array([rho(kp) for kp in grid])
    unstable = np.nonzero(radii >= 1.0)[0]
    if unstable.size == 0:
        return float("inf")
    i = int(unstable[0])
    if i == 0:
        return 0.0
    lo, hi = grid[i - 1], grid[i]
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        if rho(mid) >= 1.0:
            hi = mid
        else:
            lo = mid
    return float(0.5 * (lo + hi))


def stability_report(
    gains: PIDGains, dt: float, prefilter: Prefilter | None = None
) -> StabilityReport:
    """Poles, gain and phase margins and critical ``K_p`` of the shaker loop.

    Parameters
    ----------
    gains
        A scalar gain set (kine, cm, V units, see module docstring).
    dt
        Sample interval (s).
    prefilter
        ``(sos, gain)`` of ``P``; default the Eq. (4.10) design at ``1/dt``.
    """
    prefilter = resolve_prefilter(prefilter, dt)
    a = closed_loop_state_space(gains, dt, prefilter, minimal=True)[0]
    poles = np.linalg.eigvals(a)
    i = int(np.argmax(np.abs(poles)))
    rho = float(np.abs(poles[i]))
    pole_hz = float(abs(np.angle(poles[i])) / (2.0 * np.pi * dt))

    def loop(f: float) -> complex:
        return complex(loop_transfer(np.array([f]), gains, dt, prefilter)[0])

    f = _frequency_grid(dt, 20000)
    lgrid = loop_transfer(f, gains, dt, prefilter)
    phase_x: list[tuple[float, float]] = []
    for j in np.nonzero(_crossings(lgrid.imag))[0]:
        if lgrid.real[j] < 0.0 or lgrid.real[j + 1] < 0.0:
            fc = _refine(lambda x: loop(x).imag, f[j], f[j + 1])
            lc = loop(fc)
            if lc.real < 0.0:
                phase_x.append((fc, -20.0 * np.log10(abs(lc))))
    gain_x: list[tuple[float, float]] = []
    for j in np.nonzero(_crossings(np.abs(lgrid) - 1.0))[0]:
        fc = _refine(lambda x: abs(loop(x)) - 1.0, f[j], f[j + 1])
        gain_x.append((fc, 180.0 - abs(np.degrees(np.angle(loop(fc))))))
    gm = min(phase_x, key=lambda t: t[1], default=(float("nan"), float("inf")))
    pm = min(gain_x, key=lambda t: t[1], default=(float("nan"), float("inf")))
    return StabilityReport(
        stable=rho < 1.0,
        max_pole_modulus=rho,
        dominant_pole_hz=pole_hz,
        gain_margin_db=float(gm[1]),
        phase_crossover_hz=float(gm[0]),
        phase_margin_deg=float(pm[1]),
        gain_crossover_hz=float(pm[0]),
        phase_crossovers_hz=tuple(float(t[0]) for t in phase_x),
        gain_crossovers_hz=tuple(float(t[0]) for t in gain_x),
        critical_kp=critical_kp(gains, dt, prefilter),
    )
