"""PID gains of the IFDL shaker compensation and a discrete PID block.

000 §4.4.2 Fig. 4.20 feeds the velocity error through ``K_p + K_d s + K_i / s``, a polarity
gain ``K_g1``, the band-pass ``P`` and an overall gain ``K_g2``; the stroke is fed back with
``K_di``. The gain sets are those of 000 §5.3 Table 5.2 (numerical initial guess) and
Table 5.3 (set on the test facility for the SDOF and JDS experiments).

Units of the gains: they act on the signals in the units of the controller, velocity in
kine (cm/s) and stroke in cm, with the output in V (see
:mod:`hybridlab.control.shaker_compensation`): ``K_p`` in V/kine, ``K_i`` in V/cm, ``K_d``
in V s/kine, ``K_di`` in 1/s, ``K_g1`` and ``K_g2`` dimensionless.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hybridlab.control.lti import StateSpaceMatrices, unit_circle
from hybridlab.errors import ConfigError

Gain = float | NDArray[np.float64]
"""A gain: a float or a ``(B,)`` array (one value per batch member)."""

_NAMES = ("kg1", "kg2", "kp", "ki", "kd", "kdi")


def _as_gain(value: ArrayLike, key: str) -> Gain:
    array = np.asarray(value, dtype=float)
    if array.ndim > 1 or not np.all(np.isfinite(array)):
        raise ConfigError(key, value, "a finite number or a 1-D array of finite numbers")
    return float(array) if array.ndim == 0 else array.copy()


@dataclass(frozen=True)
class PIDGains:
    """Gain set ``(K_g1, K_g2, K_p, K_i, K_d, K_di)`` of 000 §4.4.2 Eq. (4.9) and Fig. 4.20.

    Each field is a float or a ``(B,)`` array (a batch of candidate gain sets); units as in
    the module docstring (controller units kine, cm, V).

    Attributes
    ----------
    kg1
        Polarity gain ``K_g1`` (-).
    kg2
        Overall magnification ``K_g2`` (-).
    kp
        Proportional gain ``K_p`` (V/kine before ``K_g1 K_g2``).
    ki
        Integral gain ``K_i`` (V/cm).
    kd
        Derivative gain ``K_d`` (V s/kine).
    kdi
        Stroke feedback gain ``K_di`` (1/s; kine per cm of stroke).
    """

    kg1: Gain
    kg2: Gain
    kp: Gain
    ki: Gain
    kd: Gain
    kdi: Gain

    def __post_init__(self) -> None:
        sizes = set()
        for name in _NAMES:
            value = _as_gain(getattr(self, name), name)
            object.__setattr__(self, name, value)
            if isinstance(value, np.ndarray):
                sizes.add(value.size)
        if len(sizes - {1}) > 1:
            raise ConfigError("PIDGains", sizes, "gain arrays of one common length")

    @classmethod
    def table_5_2(cls) -> PIDGains:
        """000 §5.3 Table 5.2 (initial guess by simulation): -1.0, 1.6, 0.012, 0.4, 3.5e-4, 0.8."""
        return cls(kg1=-1.0, kg2=1.6, kp=0.012, ki=0.4, kd=3.5e-4, kdi=0.8)

    @classmethod
    def table_5_3_sdof(cls) -> PIDGains:
        """000 §5.3 Table 5.3, SDOF experiments: -1.0, 1.7, 0.029, 0.48, 3.0e-4, 0.95."""
        return cls(kg1=-1.0, kg2=1.7, kp=0.029, ki=0.48, kd=3.0e-4, kdi=0.95)

    @classmethod
    def table_5_3_jds(cls) -> PIDGains:
        """000 §5.3 Table 5.3, JDS experiments: -1.0, 1.75, 0.025, 0.48, 3.0e-4, 0.84."""
        return cls(kg1=-1.0, kg2=1.75, kp=0.025, ki=0.48, kd=3.0e-4, kdi=0.84)

    @classmethod
    def stack(cls, sets: Sequence[PIDGains]) -> PIDGains:
        """Stack scalar gain sets into one batched set with ``(B,)`` arrays."""
        if not sets:
            raise ConfigError("sets", sets, "at least one PIDGains")
        return cls(**{n: np.array([float(getattr(s, n)) for s in sets]) for n in _NAMES})

    @property
    def batch_size(self) -> int | None:
        """Length of the gain arrays, or ``None`` when every gain is a float."""
        sizes = [v.size for v in self.as_dict().values() if isinstance(v, np.ndarray)]
        return max(sizes) if sizes else None

    def as_dict(self) -> dict[str, Gain]:
        """``{"kg1": ..., ..., "kdi": ...}``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def broadcast(self, batch: int) -> dict[str, NDArray[np.float64]]:
        """Every gain as a ``(batch,)`` array."""
        out = {}
        for name, value in self.as_dict().items():
            array = np.asarray(value, dtype=float)
            if array.ndim == 1 and array.size not in (1, batch):
                raise ConfigError(name, array.size, f"a float or an array of length {batch}")
            out[name] = np.broadcast_to(array.reshape(-1), (batch,)).copy()
        return out

    def select(self, index: int) -> PIDGains:
        """The scalar gain set number ``index`` of a batched set."""
        vals = {}
        for name, value in self.as_dict().items():
            array = np.asarray(value, dtype=float)
            vals[name] = (
                float(array)
                if array.ndim == 0
                else float(array.reshape(-1)[index if array.size > 1 else 0])
            )
        return PIDGains(**vals)


class PID:
    """Discrete PID ``u = K_p e + K_i int e dt + K_d de/dt`` (000 §4.4.2 Fig. 4.20).

    The integral is the trapezoidal rule and the derivative the backward difference::

        I_k = I_{k-1} + dt/2 (e_k + e_{k-1})
        u_k = K_p e_k + K_i I_k + K_d (e_k - e_{k-1}) / dt

    with ``I_{-1} = e_{-1} = 0``, i.e. the transfer function
    ``C(z) = K_p + K_i dt/2 (z+1)/(z-1) + K_d (z-1)/(z dt)``.

    Parameters
    ----------
    kp, ki, kd
        Gains (floats or ``(B,)`` arrays); units: output per unit of error, per unit of
        error times s, and per unit of error per s.
    dt
        Sample interval (s).
    """

    def __init__(self, kp: ArrayLike, ki: ArrayLike, kd: ArrayLike, dt: float) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError("dt", dt, "a positive sample interval in s such as 0.001")
        self.kp = np.asarray(_as_gain(kp, "kp"), dtype=float)
        self.ki = np.asarray(_as_gain(ki, "ki"), dtype=float)
        self.kd = np.asarray(_as_gain(kd, "kd"), dtype=float)
        self.dt = float(dt)
        self.reset(max(self.kp.size, self.ki.size, self.kd.size))

    def reset(self, batch: int) -> None:
        """Zero the integral and the previous error of ``batch`` copies."""
        if int(batch) != batch or batch < 1:
            raise ConfigError("batch", batch, "a positive integer")
        for name in ("kp", "ki", "kd"):
            g = getattr(self, name)
            if g.ndim == 1 and g.size not in (1, batch):
                raise ConfigError(name, g.size, f"a float or an array of length {batch}")
        self._state = np.zeros((int(batch), 2))  # [I_{k−1}, e_{k−1}] per member
        self._gains = np.stack(
            [np.broadcast_to(g, (int(batch),)) for g in (self.kp, self.ki, self.kd)], axis=1
        )

    @property
    def integral(self) -> NDArray[np.float64]:
        """``I_{k-1}``, the trapezoidal integral of the error up to the last step (B,)."""
        return self._state[:, 0].copy()

    def step(self, e: ArrayLike) -> NDArray[np.float64]:
        """One sample: error ``e_k`` (B,) → ``u_k`` (B,), by :func:`pid_step` per member."""
        e_a = np.asarray(e, dtype=float)
        if e_a.shape != (self._state.shape[0],):
            raise ConfigError("e", e_a.shape, f"shape ({self._state.shape[0]},)")
        g = self._gains
        return np.array(
            [
                pid_step(g[b, 0], g[b, 1], g[b, 2], self.dt, self._state[b], e_a[b])
                for b in range(e_a.size)
            ]
        )

    def frequency_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """``C(z)`` on ``z = exp(j 2 pi f dt)``; shape ``f.shape`` (or ``(B,) + f.shape``)."""
        z = unit_circle(f_hz, self.dt)
        kp, ki, kd = (
            np.asarray(g)[(...,) + (None,) * z.ndim] for g in (self.kp, self.ki, self.kd)
        )
        return kp + ki * 0.5 * self.dt * (z + 1.0) / (z - 1.0) + kd * (z - 1.0) / (z * self.dt)

    def state_space(self) -> StateSpaceMatrices:
        """``(A, B, C, D)`` with state ``(I_{k-1}, e_{k-1})`` (scalar gains only).

        ``A = [[1, dt/2], [0, 0]]``, ``B = [dt/2, 1]^T``,
        ``C = [K_i, K_i dt/2 - K_d/dt]``, ``D = K_p + K_i dt/2 + K_d/dt``.
        """
        if self.kp.ndim or self.ki.ndim or self.kd.ndim:
            raise ConfigError("PID gains", "arrays", "scalar gains for state_space()")
        dt, kp, ki, kd = self.dt, float(self.kp), float(self.ki), float(self.kd)
        return (
            np.array([[1.0, 0.5 * dt], [0.0, 0.0]]),
            np.array([[0.5 * dt], [1.0]]),
            np.array([[ki, 0.5 * ki * dt - kd / dt]]),
            np.array([[kp + 0.5 * ki * dt + kd / dt]]),
        )


@njit(cache=True)
def pid_step(kp: float, ki: float, kd: float, dt: float, state: np.ndarray, e: float) -> float:
    """One sample of the discrete PID of :class:`PID`; ``state = [I_{k−1}, e_{k−1}]``.

    ``I_k = I_{k−1} + dt/2 (e_k + e_{k−1})``, ``u_k = K_p e_k + K_i I_k + K_d (e_k − e_{k−1})/dt``.
    """
    state[0] = state[0] + 0.5 * dt * (e + state[1])
    u = kp * e + ki * state[0] + kd * (e - state[1]) / dt
    state[1] = e
    return u
