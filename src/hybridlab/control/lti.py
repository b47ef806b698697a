"""Discrete linear time-invariant blocks with a batch axis.

Two blocks are provided:

- :class:`DiscreteStateSpace` — ``y_k = C x_k + D u_k``, ``x_{k+1} = A x_k + B u_k``, built
  directly or from a continuous transfer function discretised once with zero-order hold or
  Tustin (``scipy.signal.cont2discrete``);
- :class:`SOSFilter` — a cascade of second-order sections stepped in transposed direct
  form II, sample for sample the recursion of ``scipy.signal.sosfilt``.

Both carry a leading batch axis ``B`` in their state and signals and expose their state-space
matrices (:meth:`DiscreteStateSpace.matrices`, :meth:`SOSFilter.state_space`) so that loops
built from them can be analysed exactly (:func:`series`). The units of the signals are those
of the caller; the blocks are unit-agnostic.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.signal
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError

StateSpaceMatrices = tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]
]
"""``(A, B, C, D)`` of a discrete system, shapes ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)``."""


def _as_matrix(value: ArrayLike, key: str) -> NDArray[np.float64]:
    array = np.atleast_2d(np.asarray(value, dtype=float))
    if array.ndim != 2 or not np.all(np.isfinite(array)):
        raise ConfigError(key, value, "a finite 2-D array")
    return array


def unit_circle(f_hz: ArrayLike, dt: float) -> NDArray[np.complex128]:
    """``z = exp(j 2 pi f dt)`` for frequencies ``f_hz`` (Hz) and sample interval ``dt`` (s)."""
    return np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * dt)


def series(*systems: StateSpaceMatrices) -> StateSpaceMatrices:
    """State-space matrices of a cascade: the output of each system feeds the next.

    Parameters
    ----------
    *systems
        ``(A, B, C, D)`` tuples in signal order; the number of outputs of each must equal
        the number of inputs of the next.

    Returns
    -------
    tuple
        ``(A, B, C, D)`` of the cascade; its state is the concatenation of the states in the
        order given.
    """
    if not systems:
        raise ConfigError("systems", systems, "at least one (A, B, C, D) tuple")
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in systems[0])
    for nxt in systems[1:]:
        a2, b2, c2, d2 = (np.atleast_2d(np.asarray(m, dtype=float)) for m in nxt)
        if b2.shape[1] != c.shape[0]:
            raise ConfigError(
                "systems", f"{c.shape[0]} outputs into {b2.shape[1]} inputs", "matching sizes"
            )
        n1, n2 = a.shape[0], a2.shape[0]
        a = np.block([[a, np.zeros((n1, n2))], [b2 @ c, a2]])
        b = np.vstack([b, b2 @ d])
        c = np.hstack([d2 @ c, c2])
        d = d2 @ d
    return a, b, c, d


class DiscreteStateSpace:
    """Discrete state-space block ``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k``.

    Parameters
    ----------
    A, B, C, D
        System matrices, shapes ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)`` (units of the
        caller's signals).
    dt
        Sample interval (s).

    Notes
    -----
    The state is ``(B, n)`` for a batch of ``B`` independent copies of the same system.
    :meth:`step` returns ``(B,)`` when the system has one output and ``(B, p)`` otherwise.
    """

    def __init__(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, dt: float) -> None:
        a = _as_matrix(A, "A")
        b = _as_matrix(B, "B")
        c = _as_matrix(C, "C")
        d = _as_matrix(D, "D")
        n = a.shape[0]
        if a.shape != (n, n):
            raise ConfigError("A", a.shape, "a square matrix")
        if n == 0:
            # A static gain: keep empty matrices with consistent shapes.
            b = b.reshape(0, d.shape[1])
            c = c.reshape(d.shape[0], 0)
        if b.shape[0] != n or c.shape[1] != n or d.shape != (c.shape[0], b.shape[1]):
            raise ConfigError(
                "A, B, C, D",
                (a.shape, b.shape, c.shape, d.shape),
                "shapes (n, n), (n, m), (p, n), (p, m)",
            )
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
        self.A, self.B, self.C, self.D = a, b, c, d
        self.dt = float(dt)
        self._x = np.zeros((1, n))

    @classmethod
    def from_transfer_function(
        cls,
        num: ArrayLike,
        den: ArrayLike,
        dt: float,
        method: Literal["zoh", "bilinear"] = "zoh",
    ) -> DiscreteStateSpace:
        """Discretise a continuous SISO transfer function ``num(s)/den(s)``.

        Parameters
        ----------
        num, den
            Polynomial coefficients in descending powers of ``s`` (s in rad/s); ``den`` must be
            at least the degree of ``num`` (proper).
        dt
            Sample interval (s).
        method
            ``"zoh"`` (input held constant over each sample) or ``"bilinear"`` (Tustin,
            ``s = 2/dt (z-1)/(z+1)``), both through ``scipy.signal.cont2discrete``.

        Returns
        -------
        DiscreteStateSpace
            One input, one output.
        """
        if method not in ("zoh", "bilinear"):
            raise ConfigError("method", method, "'zoh' or 'bilinear'")
        num_a = np.atleast_1d(np.asarray(num, dtype=float))
        den_a = np.atleast_1d(np.asarray(den, dtype=float))
        if not (np.all(np.isfinite(num_a)) and np.all(np.isfinite(den_a))) or den_a[0] == 0.0:
            raise ConfigError("num, den", (num, den), "finite coefficients with den[0] != 0")
        if np.trim_zeros(num_a, "f").size > den_a.size:
            raise ConfigError("num", num, "a proper transfer function (deg num <= deg den)")
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
        a, b, c, d = scipy.signal.tf2ss(num_a, den_a)
        ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), dt, method=method)
        return cls(ad, bd, cd, dd, dt)

    @property
    def n_states(self) -> int:
        """Number of states ``n``."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``m``."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs ``p``."""
        return self.C.shape[0]

    @property
    def state(self) -> NDArray[np.float64]:
        """Current state ``x_k``, shape ``(B, n)`` (a copy)."""
        return self._x.copy()

    def matrices(self) -> StateSpaceMatrices:
        """``(A, B, C, D)`` of this block (copies)."""
        return self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy()

    def reset(self, batch: int) -> None:
        """Set the state of ``batch`` copies to zero."""
        if int(batch) != batch or batch < 1:
            raise ConfigError("batch", batch, "a positive integer")
        self._x = np.zeros((int(batch), self.n_states))

    def step(self, u: ArrayLike) -> NDArray[np.float64]:
        """Advance one sample.

        Parameters
        ----------
        u
            Input ``u_k``: ``(B,)`` for a one-input system or ``(B, m)``.

        Returns
        -------
        numpy.ndarray
            ``y_k = C x_k + D u_k``: ``(B,)`` for one output, else ``(B, p)``. The state then
            becomes ``x_{k+1} = A x_k + B u_k``.
        """
        u_a = np.asarray(u, dtype=float)
        if u_a.ndim == 1:
            u_a = u_a[:, None]
        if u_a.shape != (self._x.shape[0], self.n_inputs):
            raise ConfigError(
                "u",
                u_a.shape,
                f"shape ({self._x.shape[0]},) or ({self._x.shape[0]}, {self.n_inputs})",
            )
        y = self._x @ self.C.T + u_a @ self.D.T
        self._x = self._x @ self.A.T + u_a @ self.B.T
        return y[:, 0] if self.n_outputs == 1 else y

    def frequency_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response ``C (zI - A)^-1 B + D`` on ``z = exp(j 2 pi f dt)``.

        Parameters
        ----------
        f_hz
            Frequencies (Hz), any shape ``S``.

        Returns
        -------
        numpy.ndarray
            Complex, shape ``S`` for a SISO system, else ``S + (p, m)``.
        """
        z = unit_circle(f_hz, self.dt)
        n = self.n_states
        zf = z.reshape(-1)
        if n:
            lhs = zf[:, None, None] * np.eye(n) - self.A
            rhs = np.broadcast_to(self.B, (zf.size, *self.B.shape)).astype(np.complex128)
            solved = self.C @ np.linalg.solve(lhs, rhs) + self.D
            h = solved.astype(np.complex128, copy=False)
        else:
            h = np.broadcast_to(self.D, (zf.size, *self.D.shape)).astype(np.complex128)
        if self.n_inputs == 1 and self.n_outputs == 1:
            return h[:, 0, 0].reshape(z.shape)
        return h.reshape(*z.shape, self.n_outputs, self.n_inputs)


class SOSFilter:
    """Cascade of second-order sections in transposed direct form II, with a batch axis.

    For each section ``(b0, b1, b2, 1, a1, a2)`` and input ``x``::

        y  = b0 x + s0
        s0 = b1 x - a1 y + s1
        s1 = b2 x - a2 y

    the output of one section being the input of the next; the last output is multiplied by
    ``gain``. This is the recursion of ``scipy.signal.sosfilt``, so
    ``gain * sosfilt(sos, x)`` is reproduced sample for sample.

    Parameters
    ----------
    sos
        Sections, shape ``(K, 6)``, each ``[b0, b1, b2, 1, a1, a2]`` (coefficients of
        ``z^0, z^-1, z^-2``).
    dt
        Sample interval (s).
    gain
        Overall gain applied to the output (e.g. ``g`` of 000 §4.4.3 Eq. (4.10)).
    """

    def __init__(self, sos: ArrayLike, dt: float, gain: float = 1.0) -> None:
        s = np.atleast_2d(np.asarray(sos, dtype=float))
        if s.ndim != 2 or s.shape[1] != 6 or s.shape[0] < 1 or not np.all(np.isfinite(s)):
            raise ConfigError("sos", sos, "a finite (K, 6) array of second-order sections")
        if not np.all(s[:, 3] == 1.0):
            raise ConfigError("sos", sos, "sections with a leading denominator coefficient of 1")
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
        if not np.isfinite(gain):
            raise ConfigError("gain", gain, "a finite number")
        self.sos = s
        self.dt = float(dt)
        self.gain = float(gain)
        self._rows = [tuple(float(v) for v in row) for row in s]
        self._flat = np.ascontiguousarray(s.ravel())
        self.reset(1)

    @property
    def n_sections(self) -> int:
        """Number of second-order sections ``K``."""
        return self.sos.shape[0]

    @property
    def state(self) -> NDArray[np.float64]:
        """Current section states ``(B, K, 2)``, ``[:, k] = (s0, s1)`` of section k (a copy)."""
        return self._state.reshape(self._batch, -1, 2).copy()

    def reset(self, batch: int) -> None:
        """Set the state of ``batch`` copies to zero."""
        if int(batch) != batch or batch < 1:
            raise ConfigError("batch", batch, "a positive integer")
        self._batch = int(batch)
        self._state = np.zeros((self._batch, 2 * len(self._rows)))

    def step(self, x: ArrayLike) -> NDArray[np.float64]:
        """Filter one sample ``x_k`` of shape ``(B,)``; return ``y_k``, shape ``(B,)``."""
        cur = np.asarray(x, dtype=float)
        if cur.shape != (self._batch,):
            raise ConfigError("x", cur.shape, f"shape ({self._batch},)")
        flat = self._flat
        n = len(self._rows)
        return np.array(
            [sos_step(flat, n, self.gain, self._state[b], cur[b]) for b in range(cur.size)]
        )

    def frequency_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """``gain * prod_k (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`` on the unit circle.

        Parameters
        ----------
        f_hz
            Frequencies (Hz), any shape.

        Returns
        -------
        numpy.ndarray
            Complex response, same shape as ``f_hz``.
        """
        zi = 1.0 / unit_circle(f_hz, self.dt)
        h = np.full(zi.shape, self.gain, dtype=complex)
        for b0, b1, b2, a0, a1, a2 in self._rows:
            h *= (b0 + zi * (b1 + zi * b2)) / (a0 + zi * (a1 + zi * a2))
        return h

    def state_space(self) -> StateSpaceMatrices:
        """``(A, B, C, D)`` whose state is exactly :attr:`state` flattened section by section.

        Section ``k`` contributes ``A_k = [[-a1, 1], [-a2, 0]]``,
        ``B_k = [b1 - a1 b0, b2 - a2 b0]^T``, ``C_k = [1, 0]``, ``D_k = b0``; the sections are
        cascaded with :func:`series` and the output scaled by ``gain``.
        """
        blocks = []
        for b0, b1, b2, _a0, a1, a2 in self._rows:
            blocks.append(
                (
                    np.array([[-a1, 1.0], [-a2, 0.0]]),
                    np.array([[b1 - a1 * b0], [b2 - a2 * b0]]),
                    np.array([[1.0, 0.0]]),
                    np.array([[b0]]),
                )
            )
        a, b, c, d = series(*blocks)
        return a, b, self.gain * c, self.gain * d


@njit(cache=True)
def sos_step(sos: np.ndarray, n_sections: int, gain: float, state: np.ndarray, x: float) -> float:
    """One sample of a cascade of second-order sections (transposed direct form II).

    ``sos`` holds ``n_sections`` rows ``[b0, b1, b2, 1, a1, a2]`` flattened; ``state`` the
    ``(s0, s1)`` pair of each section, updated in place. Per section
    ``y = b0 x + s0;  s0 = b1 x − a1 y + s1;  s1 = b2 x − a2 y``; returns ``gain · y`` of the
    last section — the recursion of ``scipy.signal.sosfilt``, sample for sample.
    """
    cur = x
    for k in range(n_sections):
        b0, b1, b2 = sos[6 * k], sos[6 * k + 1], sos[6 * k + 2]
        a1, a2 = sos[6 * k + 4], sos[6 * k + 5]
        y = b0 * cur + state[2 * k]
        state[2 * k] = b1 * cur - a1 * y + state[2 * k + 1]
        state[2 * k + 1] = b2 * cur - a2 * y
        cur = y
    return gain * cur
