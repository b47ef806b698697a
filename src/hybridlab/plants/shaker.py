"""The IFDL shaker (servo-motor mass driver) in velocity-control mode, 000 §4.4.1 Eq. (4.7).

000 §4.4.1 identifies the transfer function from the command voltage to the relative
velocity of the shaker mass, measured with band-limited white noise (0.5-20 Hz) and the MR
damper at 0 A::

    H(s) = (-4.5632 s^4 + 551.58 s^3 - 53913 s^2 + 2.5695e6 s - 5.7146e7)
           / (s^4 + 56.674 s^3 + 5578.1 s^2 + 1.2798e5 s + 3.8598e6)          (4.7)

Units
-----
Eq. (4.7) gives kine (cm/s) per volt. Its static gain is -5.7146e7 / 3.8598e6 = -14.81,
and only in kine/V is that a physical shaker: 10 V of command then gives 148 kine, the
150 kine velocity limit of 000 Table 5.1 (14.8 m/s per volt would be absurd). The PID gains
of 000 Tables 5.2 and 5.3 give a stable loop with exactly this loop gain (see
:mod:`hybridlab.control.shaker_compensation`). This module is SI at its boundary:
``velocity (m/s) = 0.01 * H(s) * voltage (V)``; ``output_scale`` is that 0.01.

The poles of Eq. (4.7) are at 5.10 Hz (damping ratio 0.40) and 9.75 Hz (0.25); the
numerator has right-half-plane zeros (non-minimum phase), hence the large phase lag
(-28 deg at 1 Hz, -59 deg at 2 Hz) noted in 000 §4.4.1.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.signal
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import layout, offsets, slot
from hybridlab.units import unit_factor

EQ_4_7_NUM: tuple[float, ...] = (-4.5632, 551.58, -53913.0, 2.5695e6, -5.7146e7)
"""Numerator of 000 §4.4.1 Eq. (4.7), descending powers of s (kine/V, s in rad/s)."""

EQ_4_7_DEN: tuple[float, ...] = (1.0, 56.674, 5578.1, 1.2798e5, 3.8598e6)
"""Denominator of 000 §4.4.1 Eq. (4.7), descending powers of s."""

KINE: float = unit_factor("kine", "velocity")
"""One kine in m/s (0.01): the output unit of Eq. (4.7)."""

SHAKER_FIELDS = (
    ("dt", "s"), ("states", "1"), ("a", "1", "entries"), ("b", "V^-1", "states"),
    ("c", "m/s", "states"), ("d", "(m/s)/V"),
)  # fmt: skip
"""The row of :func:`shaker_step`: the sample, the order ``n`` of the discretised transfer
function and its ``A`` (``n × n`` entries, row-major), ``B``, ``C``, ``D``."""
SHAKER_STATE = (
    ("velocity", "m/s"), ("stroke", "m"), ("acceleration", "m/s^2"),
    ("x", "1", "states"), ("next", "1", "states"),
)  # fmt: skip
"""The state of :func:`shaker_step`: ``v_k``, ``s_k``, the mean acceleration of the last
sample, the discrete state ``x`` and its next value."""
P = offsets(SHAKER_FIELDS)
"""Indices of the fields before ``A`` (``p[P.states]``)."""
ROW = layout(SHAKER_FIELDS, ("states", "entries"))
"""Where the :data:`SHAKER_FIELDS` start for ``(n, n²)``: ``slot(ROW.b, (n, n * n))``."""
S = layout(SHAKER_STATE, ("states",))
"""Where the :data:`SHAKER_STATE` values start for ``(n,)``."""


@functools.lru_cache(maxsize=64)
def _zoh(
    num: tuple[float, ...], den: tuple[float, ...], dt: float
) -> tuple[NDArray[np.float64], ...]:
    """ZOH discretisation of ``num/den`` (controllable canonical form), cached per ``dt``."""
    a, b, c, d = scipy.signal.tf2ss(np.array(num), np.array(den))
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), dt, method="zoh")
    return ad, bd, cd, dd


class VelocityModeShaker:
    """Shaker relative velocity driven by the command voltage, Eq. (4.7) with ZOH.

    The voltage ``u_k`` is held over ``[t_k, t_{k+1})`` (zero-order hold, discretised once
    with ``scipy.signal.cont2discrete``)::

        x_{k+1} = A x_k + B u_k
        v_{k+1} = C x_{k+1} + D u_k          (velocity at the end of the interval)
        s_{k+1} = s_k + dt/2 (v_k + v_{k+1})  (stroke, trapezoid rule)
        a_k     = (v_{k+1} - v_k) / dt        (mean acceleration over the interval)

    with ``x_0 = 0``, ``v_0 = 0``, ``s_0 = 0``.

    Parameters
    ----------
    dt
        Sample interval (s).
    num, den
        Continuous transfer function from voltage (V) to velocity in units of
        ``output_scale`` (default Eq. (4.7), kine/V), descending powers of s (rad/s).
    output_scale
        m/s per output unit of ``num/den`` (default 0.01, kine → m/s).

    The step itself is the compiled :func:`shaker_step`, the same the virtual lab runs.
    """

    def __init__(
        self,
        dt: float,
        num: ArrayLike = EQ_4_7_NUM,
        den: ArrayLike = EQ_4_7_DEN,
        output_scale: float = KINE,
    ) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
        num_a = np.atleast_1d(np.asarray(num, dtype=float))
        den_a = np.atleast_1d(np.asarray(den, dtype=float))
        if (
            not (np.all(np.isfinite(num_a)) and np.all(np.isfinite(den_a)))
            or den_a[0] == 0.0
            or np.trim_zeros(num_a, "f").size > den_a.size
        ):
            raise ConfigError(
                "num, den", (num, den), "finite coefficients of a proper transfer function"
            )
        if not (np.isfinite(output_scale) and output_scale != 0.0):
            raise ConfigError("output_scale", output_scale, "a finite non-zero factor (m/s)")
        ad, bd, cd, dd = (m.copy() for m in _zoh(tuple(num_a), tuple(den_a), float(dt)))
        self.dt = float(dt)
        self.num = num_a
        self.den = den_a
        self.output_scale = float(output_scale)
        self.A = np.asarray(ad, dtype=float)
        self.B = np.asarray(bd, dtype=float)[:, 0]
        self.C = self.output_scale * np.asarray(cd, dtype=float)[0]
        self.D = self.output_scale * float(dd[0, 0])
        self.reset(1)

    @property
    def n_states(self) -> int:
        """Order of the discretised transfer function."""
        return self.A.shape[0]

    def parameters(self) -> NDArray[np.float64]:
        """``[dt, n, A (n×n), B (n), C (n), D]`` for :func:`shaker_step`."""
        n = self.n_states
        return np.concatenate(([self.dt, n], self.A.ravel(), self.B, self.C, [self.D]))

    @property
    def state_size(self) -> int:
        """The length of :data:`SHAKER_STATE`, the state :func:`shaker_step` advances."""
        return slot(S.end, (self.n_states,))

    def reset(self, batch: int) -> None:
        """Shaker at rest: zero state, velocity, stroke and acceleration for ``batch`` copies."""
        if int(batch) != batch or batch < 1:
            raise ConfigError("batch", batch, "a positive integer")
        self._p = self.parameters()
        self._s = np.zeros((int(batch), self.state_size))

    @property
    def velocity(self) -> NDArray[np.float64]:
        """Current relative velocity ``v_k`` (m/s), (B,)."""
        return self._s[:, slot(S.velocity, (self.n_states,))].copy()

    @property
    def stroke(self) -> NDArray[np.float64]:
        """Current stroke ``s_k`` (m), (B,)."""
        return self._s[:, slot(S.stroke, (self.n_states,))].copy()

    @property
    def acceleration(self) -> NDArray[np.float64]:
        """Mean relative acceleration over the last step (m/s^2), (B,)."""
        return self._s[:, slot(S.acceleration, (self.n_states,))].copy()

    def step(self, voltage: ArrayLike) -> NDArray[np.float64]:
        """Hold ``voltage`` (V, shape (B,)) over one sample; return ``v_{k+1}`` (m/s, (B,)).

        One :func:`shaker_step` per member: afterwards :attr:`velocity` is ``v_{k+1}``,
        :attr:`stroke` is ``s_{k+1}`` (m) and :attr:`acceleration` is ``(v_{k+1} − v_k)/dt``.
        """
        u = np.asarray(voltage, dtype=float)
        if u.shape != (self._s.shape[0],):
            raise ConfigError("voltage", u.shape, f"shape ({self._s.shape[0]},)")
        return np.array([shaker_step(self._p, self._s[b], u[b : b + 1]) for b in range(u.size)])

    def frequency_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """Response of the discrete map ``u_k -> v_{k+1}`` ((m/s)/V) at ``f_hz`` (Hz).

        ``H_d(z) = z C (zI - A)^-1 B + D`` on ``z = exp(j 2 pi f dt)`` (the velocity at the end
        of the interval over which ``u_k`` is held).
        """
        z = np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * self.dt)
        zf = z.reshape(-1)
        n = self.A.shape[0]
        lhs = zf[:, None, None] * np.eye(n) - self.A
        rhs = np.broadcast_to(self.B[:, None], (zf.size, n, 1)).astype(complex)
        h = zf * (np.linalg.solve(lhs, rhs)[:, :, 0] @ self.C) + self.D
        return h.reshape(z.shape)

    def continuous_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """Eq. (4.7) itself at ``s = j 2 pi f``, in (m/s)/V."""
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return self.output_scale * np.polyval(self.num, s) / np.polyval(self.den, s)

    def state_space(self) -> tuple[NDArray[np.float64], ...]:
        """``(A, B, C, D)`` of the plant as seen by a controller at the start of a tick.

        State ``(x_k, v_k, s_k)``, input ``u_k`` (V), outputs the measurements available
        before ``u_k`` is applied, ``(v_k, s_k)`` (m/s, m); ``D = 0``. One step of these
        matrices is one :meth:`step`.
        """
        n = self.A.shape[0]
        cy = self.C @ self.A  # v_{k+1} = C A x_k + (C B + D) u_k
        dy = float(self.C @ self.B) + self.D
        a = np.zeros((n + 2, n + 2))
        b = np.zeros((n + 2, 1))
        a[:n, :n] = self.A
        b[:n, 0] = self.B
        a[n, :n] = cy
        b[n, 0] = dy
        a[n + 1, :n] = 0.5 * self.dt * cy
        a[n + 1, n] = 0.5 * self.dt
        a[n + 1, n + 1] = 1.0
        b[n + 1, 0] = 0.5 * self.dt * dy
        c = np.zeros((2, n + 2))
        c[0, n] = 1.0
        c[1, n + 1] = 1.0
        return a, b, c, np.zeros((2, 1))


@njit(cache=True)
def shaker_step(
    p: NDArray[np.float64], s: NDArray[np.float64], voltage: NDArray[np.float64]
) -> float:
    """One sample of the ZOH shaker (class docstring): ``voltage[0]`` (V) held over it.

    ``p``: :data:`SHAKER_FIELDS` (:meth:`VelocityModeShaker.parameters`); ``s``:
    :data:`SHAKER_STATE`, updated in place; returns ``v_{k+1}`` (m/s).
    """
    dt = p[P.dt]
    n = int(p[P.states])
    rows, states = (n, n * n), (n,)
    a0, b0, c0, d = P.a, slot(ROW.b, rows), slot(ROW.c, rows), slot(ROW.d, rows)
    x0 = slot(S.x, states)
    x = s[x0 : x0 + n]
    nxt = s[slot(S.next, states) : slot(S.end, states)]
    linear_map(p[a0:b0], p[b0:c0], x, voltage, nxt)
    u = voltage[0]
    v_new = p[d] * u
    for i in range(n):
        x[i] = nxt[i]
        v_new += nxt[i] * p[c0 + i]
    v, stroke = slot(S.velocity, states), slot(S.stroke, states)
    s[stroke] = s[stroke] + 0.5 * dt * (s[v] + v_new)
    s[slot(S.acceleration, states)] = (v_new - s[v]) / dt
    s[v] = v_new
    return v_new
