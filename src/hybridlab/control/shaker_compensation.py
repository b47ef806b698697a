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
:func:`~hybridlab.analysis.shaker_tuning.closed_loop_simulation` on the executor). The loop's
frequency responses are :mod:`hybridlab.analysis.shaker_loop_response`, its poles and margins
:mod:`hybridlab.analysis.shaker_loop_stability`.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.control.filters import chebyshev_bandpass
from hybridlab.control.lti import SOSFilter, sos_step
from hybridlab.control.pid import PID, PIDGains, pid_step
from hybridlab.errors import ConfigError
from hybridlab.plants.shaker import KINE

CONTROLLER_UNITS_PER_SI: float = 1.0 / KINE
"""Kine per m/s and cm per m (100): the conversion at the compensator input."""

Prefilter = tuple[ArrayLike, float]
"""``(sos, gain)`` of the band-pass used as pre- and post-filter."""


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
