"""Shaker dynamics compensation of the IFDL loading system, 000 §4.4.2 Fig. 4.20.

The compensator turns the velocity command of the shaker mass into the command voltage::

    e = P v_cmd - v_meas - K_di x_meas
    u = K_g2 P( K_g1 (K_p e + K_i int e dt + K_d de/dt) )

with the band-pass ``P`` of 000 §4.4.3 Eq. (4.10) (:func:`~hybridlab.control.filters.
chebyshev_bandpass`) used twice, as pre-filter and as post-filter (separate states), and the
stroke ``x_meas`` of the shaker mass fed back so that it does not drift. In the continuous
domain the loop closed around Eq. (4.7) is 000 §4.4.2 Eq. (4.8)-(4.9)::

    H_io = s P G / (s (1 + G) + K_di G),   G = K_g1 K_g2 P (K_p + K_d s + K_i/s) H.

Units
-----
The gains of 000 Tables 5.2 and 5.3 act on the signals in kine (cm/s) and cm and produce
volts, and Eq. (4.7) gives kine per volt (:mod:`hybridlab.plants.shaker`). This is the one
consistent reading in which Table 5.2 gives a stable, well-behaved loop on Eq. (4.7):
|H_io| = -0.9 dB and -12 deg at 1 Hz, gain margin 5.0 dB at 4.15 Hz, phase margin 64 deg
at the 1.60 Hz crossover (62 deg at the 0.10 Hz crossover of the stroke feedback), critical
K_p 0.0229 V/kine. (The loop gain is the product of the controller and plant scalings:
a controller fed in m/s while Eq. (4.7) stands for kine/V would shrink it 100 times, giving
|H_io| = -36 dB at 1 Hz, i.e. no tracking; the converse reading raises it 100 times and the
loop is violently unstable.) With this loop gain the Table 5.3 gains, set on the real
facility, are unstable on the plain Eq. (4.7) model (gain margin -2.7 dB for SDOF, -1.8 dB
for JDS; a growing oscillation at 4.3 Hz).

The public interface is SI: velocities in m/s and stroke in m come in, volts go out; they
are converted to kine and cm at the input (factor 100).

Loop timing
-----------
At tick ``k`` the compensator gets the command ``v_cmd,k`` and the measurements returned by
the plant at tick ``k-1`` (the velocity ``v_k`` and stroke ``x_k`` at ``t_k``); it outputs
``u_k``; the plant holds ``u_k`` over ``[t_k, t_{k+1})`` and returns ``y_k = v_{k+1}``
(:class:`~hybridlab.plants.shaker.VelocityModeShaker`). The closed-loop shaker test runs
exactly this (:mod:`hybridlab.methods.shaker_characterisation`, and the tuning's
:func:`~hybridlab.analysis.shaker_tuning.closed_loop_simulation` on the executor), and
:func:`closed_loop_response` is the transfer function ``Y(z)/V_cmd(z)`` of it on
``z = exp(j w dt)``::

    K(z)   = 100 K_g1 K_g2 P(z) C(z)                       (V per m/s)
    L(z)   = K(z) H_d(z) z^-1 (1 + K_di dt/2 (z+1)/(z-1))   (loop broken at the voltage)
    H_io   = K(z) H_d(z) P(z) / (1 + L(z))

with ``C(z)`` the discrete PID (:class:`~hybridlab.control.pid.PID`), ``H_d`` the ZOH shaker
``u_k -> v_{k+1}``, ``z^-1`` the one-sample measurement delay and the trapezoid stroke
integrator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.control.filters import chebyshev_bandpass, chebyshev_bandpass_analog
from hybridlab.control.lti import SOSFilter, StateSpaceMatrices, series, sos_step, unit_circle
from hybridlab.control.pid import PID, PIDGains, pid_step
from hybridlab.errors import ConfigError
from hybridlab.plants.shaker import (
    EQ_4_7_DEN,
    EQ_4_7_NUM,
    KINE,
    VelocityModeShaker,
)

CONTROLLER_UNITS_PER_SI: float = 1.0 / KINE
"""Kine per m/s and cm per m (100): the conversion at the compensator input."""

Prefilter = tuple[ArrayLike, float]
"""``(sos, gain)`` of the band-pass used as pre- and post-filter."""

_DC_ZERO_TOL = 1e-5


def resolve_prefilter(prefilter: Prefilter | None, dt: float) -> tuple[NDArray[np.float64], float]:
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
    if prefilter is None:
        return chebyshev_bandpass(1.0 / dt)
    try:
        sos, gain = prefilter
    except (TypeError, ValueError):
        raise ConfigError("prefilter", prefilter, "a tuple (sos, gain)") from None
    return np.asarray(sos, dtype=float), float(gain)


class ShakerCompensator:
    """PID + band-pass shaker compensator of 000 §4.4.2 Fig. 4.20 (SI in, volts out).

    Parameters
    ----------
    gains
        Gain set (floats or ``(B,)`` arrays: a batch of candidate gain sets), in the
        controller units of 000 Table 5.2 (kine, cm, V; see module docstring).
    dt
        Sample interval (s).
    prefilter
        ``(sos, gain)`` of the band-pass ``P`` (sections ``(K, 6)``, gain dimensionless);
        default :func:`~hybridlab.control.filters.chebyshev_bandpass` at ``fs = 1/dt``.
    """

    def __init__(self, gains: PIDGains, dt: float, prefilter: Prefilter | None = None) -> None:
        sos, gain = resolve_prefilter(prefilter, dt)
        self.gains = gains
        self.dt = float(dt)
        self.pre = SOSFilter(sos, dt, gain)
        self.post = SOSFilter(sos, dt, gain)
        self.pid = PID(gains.kp, gains.ki, gains.kd, dt)
        self.reset(gains.batch_size or 1)

    def reset(self, batch: int) -> None:
        """Zero all filter and PID states for ``batch`` copies."""
        self._p = self.parameters(int(batch))
        self._s = np.zeros((int(batch), self.state_size))

    def step(
        self, velocity_command: ArrayLike, measured_velocity: ArrayLike, measured_stroke: ArrayLike
    ) -> NDArray[np.float64]:
        """One tick: command (m/s), measured velocity (m/s) and stroke (m) → voltage (V).

        All arguments and the result have shape ``(B,)``. The measurements are those at the
        start of the tick (returned by the plant at the previous tick). One
        :func:`compensator_step` per member — the step the compiled test loop runs.
        """
        b = self._s.shape[0]
        cmd, vel, stroke = (
            np.broadcast_to(np.asarray(a, dtype=float), (b,))
            for a in (velocity_command, measured_velocity, measured_stroke)
        )
        return np.array(
            [compensator_step(self._p[i], self._s[i], cmd[i], vel[i], stroke[i]) for i in range(b)]
        )

    def parameters(self, batch: int) -> NDArray[np.float64]:
        """Per-member parameter vectors ``(B, P)`` of :func:`compensator_step`."""
        g = self.gains.broadcast(int(batch))
        head = np.stack([g["kg1"], g["kg2"], g["kp"], g["ki"], g["kd"], g["kdi"]], axis=1)
        common = np.concatenate(
            ([self.dt, self.pre.gain, self.pre.n_sections], self.pre.sos.ravel())
        )
        return np.concatenate((head, np.broadcast_to(common, (batch, common.size))), axis=1)

    @property
    def state_size(self) -> int:
        """Length of one member's state in :func:`compensator_step`."""
        return 4 * self.pre.n_sections + 2


@njit(cache=True)
def compensator_step(
    p: NDArray[np.float64],
    s: NDArray[np.float64],
    velocity_command: float,
    measured_velocity: float,
    measured_stroke: float,
) -> float:
    """One tick of :class:`ShakerCompensator`: m/s, m/s, m in; volts out (Fig. 4.20).

    ``e = P(100 v_cmd) − 100 v_meas − K_di · 100 x_meas``, ``u = K_g2 P(K_g1 C(e))``;
    ``p = [K_g1, K_g2, K_p, K_i, K_d, K_di, dt, g, K, sos (K×6)]``, ``s`` the pre- and
    post-filter states and the PID's ``[I, e_prev]``.
    """
    scale = CONTROLLER_UNITS_PER_SI
    n = int(p[8])
    sos = p[9 : 9 + 6 * n]
    pre = sos_step(sos, n, p[7], s[: 2 * n], velocity_command * scale)
    error = pre - measured_velocity * scale - p[5] * (measured_stroke * scale)
    u = pid_step(p[2], p[3], p[4], p[6], s[4 * n : 4 * n + 2], error)
    return p[1] * sos_step(sos, n, p[7], s[2 * n : 4 * n], p[0] * u)


def _gain_columns(gains: PIDGains, ndim: int) -> dict[str, NDArray[np.float64]]:
    """Gains as arrays shaped to broadcast against ``ndim`` frequency axes."""
    out = {}
    for name, value in gains.as_dict().items():
        array = np.asarray(value, dtype=float)
        out[name] = array[(...,) + (None,) * ndim]
    return out


def _responses(
    f_hz: ArrayLike, gains: PIDGains, dt: float, prefilter: Prefilter | None
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]:
    """``(K H_d, L, P)`` on ``f_hz``; see the module docstring."""
    f = np.asarray(f_hz, dtype=float)
    comp = ShakerCompensator(gains, dt, prefilter)
    plant = VelocityModeShaker(dt)
    z = unit_circle(f, dt)
    g = _gain_columns(gains, f.ndim)
    p = comp.pre.frequency_response(f)
    k = CONTROLLER_UNITS_PER_SI * g["kg1"] * g["kg2"] * comp.post.frequency_response(f)
    k = k * comp.pid.frequency_response(f)
    kh = k * plant.frequency_response(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        stroke = 1.0 + g["kdi"] * 0.5 * dt * (z + 1.0) / (z - 1.0)
    return kh, kh / z * stroke, p


def loop_transfer(
    f_hz: ArrayLike, gains: PIDGains, dt: float, prefilter: Prefilter | None = None
) -> NDArray[np.complex128]:
    """Loop transfer ``L(z)`` broken at the command voltage (closed loop: ``1 + L = 0``).

    ``L(z) = 100 K_g1 K_g2 P(z) C(z) H_d(z) z^-1 (1 + K_di dt/2 (z+1)/(z-1))``, dimensionless.

    Parameters
    ----------
    f_hz
        Frequencies (Hz), shape ``S``.
    gains
        Gain set; ``(B,)`` arrays give a result of shape ``(B,) + S``.
    dt
        Sample interval (s).
    prefilter
        ``(sos, gain)`` of ``P``; default the Eq. (4.10) design at ``1/dt``.
    """
    return _responses(f_hz, gains, dt, prefilter)[1]


def closed_loop_response(
    f_hz: ArrayLike, gains: PIDGains, dt: float, prefilter: Prefilter | None = None
) -> NDArray[np.complex128]:
    """Analytic ``H_io`` (000 Eq. (4.8)) of the discrete loop as implemented.

    ``H_io(z) = K(z) H_d(z) P(z) / (1 + L(z))`` from the command ``v_cmd,k`` (m/s) to the
    realised velocity ``y_k = v_{k+1}`` (m/s) returned by the plant at the same tick;
    dimensionless. Shapes as in :func:`loop_transfer`.
    """
    kh, loop, p = _responses(f_hz, gains, dt, prefilter)
    return kh * p / (1.0 + loop)


def tracking_response(
    f_hz: ArrayLike, gains: PIDGains, dt: float, prefilter: Prefilter | None = None
) -> NDArray[np.complex128]:
    """Realised velocity over the *pre-filtered* command, ``H_io / P`` (dimensionless).

    The loop of Fig. 4.20 tracks ``P v_cmd``, the command with its DC and drift removed by
    the band-pass (000 §4.4.3); this is the transfer function of that tracking, the one
    whose gain and phase 000 §5.5.3 quotes at 1 Hz ("approximately -2 dB and 10 degree").
    """
    kh, loop, _ = _responses(f_hz, gains, dt, prefilter)
    return kh / (1.0 + loop)


def continuous_closed_loop_response(
    f_hz: ArrayLike,
    gains: PIDGains,
    prefilter_analog: tuple[ArrayLike, ArrayLike] | None = None,
    num: ArrayLike = EQ_4_7_NUM,
    den: ArrayLike = EQ_4_7_DEN,
) -> NDArray[np.complex128]:
    """000 §4.4.2 Eq. (4.8)-(4.9) at ``s = j 2 pi f``.

    ``H_io = s P G / (s (1 + G) + K_di G)``, ``G = K_g1 K_g2 P (K_p + K_d s + K_i/s) H`` with
    ``H`` = Eq. (4.7) in kine/V and the gains in kine, cm, V; dimensionless.

    Parameters
    ----------
    f_hz
        Frequencies (Hz).
    gains
        Gain set (``(B,)`` arrays broadcast to a leading axis).
    prefilter_analog
        ``(b, a)`` of ``P(s)`` (s in rad/s); default
        :func:`~hybridlab.control.filters.chebyshev_bandpass_analog`.
    num, den
        Shaker transfer function (kine/V), default Eq. (4.7).
    """
    f = np.asarray(f_hz, dtype=float)
    b, a = chebyshev_bandpass_analog() if prefilter_analog is None else prefilter_analog
    s = 2j * np.pi * f
    g = _gain_columns(gains, f.ndim)
    p = np.polyval(np.asarray(b, dtype=float), s) / np.polyval(np.asarray(a, dtype=float), s)
    h = np.polyval(np.asarray(num, dtype=float), s) / np.polyval(np.asarray(den, dtype=float), s)
    big_g = g["kg1"] * g["kg2"] * p * (g["kp"] + g["kd"] * s + g["ki"] / s) * h
    return s * p * big_g / (s * (1.0 + big_g) + g["kdi"] * big_g)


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
    the closed-loop shaker test (module docstring, "Loop timing"; scalar gains only).

    Parameters
    ----------
    gains
        A scalar gain set (kine, cm, V units, see module docstring).
    dt
        Sample interval (s).
    prefilter
        ``(sos, gain)`` of ``P``; default the Eq. (4.10) design at ``1/dt``.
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
