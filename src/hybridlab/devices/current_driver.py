"""Power-supply (current driver) dynamics of a current-controlled MR damper.

000 §6.5.2 Eq. (6.18) identifies the transfer function from the command current to the
current realised in the damper coil as a unit-gain first-order lag,

.. math:: H(s) = \\frac{p}{s + p}, \\qquad p = 11.36\\ \\text{rad/s},

i.e. a time constant of 1/11.36 = 88 ms (about 0.5 s to settle, 000 Fig. 6.16).

The module also holds the small parameter checks shared by :mod:`hybridlab.devices`.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError, HybridlabError

Param: TypeAlias = float | NDArray[np.float64]
"""A device parameter: a plain float or a ``(B,)`` array that broadcasts over the batch."""

POLE_EQ_6_18 = 11.36
"""Pole of the power-supply module, 000 §6.5.2 Eq. (6.18) (rad/s)."""


def as_parameter(
    value: ArrayLike, key: str, *, positive: bool = False, nonnegative: bool = False
) -> Param:
    """Check a device parameter and return it as a float or a 1-D float array.

    Parameters
    ----------
    value
        A number or a ``(B,)`` array-like, in SI units.
    key
        Parameter name, used in the error message.
    positive, nonnegative
        Require every element to be > 0 (or >= 0).

    Returns
    -------
    float or numpy.ndarray
        ``float`` for a scalar, a read-only ``(B,)`` float64 array otherwise.

    Raises
    ------
    ConfigError
        When the value is not numeric, not finite, has more than one axis, or has the
        wrong sign.
    """
    what = "a positive" if positive else ("a non-negative" if nonnegative else "a finite")
    expected = f"{what} number or a (B,) array of such numbers (SI units)"
    if isinstance(value, bool):
        raise ConfigError(key, value, expected)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(key, value, expected) from None
    if arr.ndim > 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ConfigError(key, value, expected)
    if positive and not np.all(arr > 0.0):
        raise ConfigError(key, value, expected)
    if nonnegative and not np.all(arr >= 0.0):
        raise ConfigError(key, value, expected)
    if arr.ndim == 0:
        return float(arr)
    arr.setflags(write=False)
    return arr


def check_dt(dt: object, key: str = "dt") -> float:
    """Return the sample time ``dt`` (s) as a positive finite float or raise ConfigError."""
    expected = "a positive sample time in seconds such as 0.001"
    if isinstance(dt, bool) or not isinstance(dt, int | float | np.floating | np.integer):
        raise ConfigError(key, dt, expected)
    value = float(dt)
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(key, dt, expected)
    return value


def check_batch(params: dict[str, Param], batch: int, owner: str) -> None:
    """Check that every ``(B,)`` parameter has length 1 or ``batch``.

    Raises
    ------
    ConfigError
        When ``batch`` is not a positive integer or a parameter has another length.
    """
    if isinstance(batch, bool) or not isinstance(batch, int | np.integer) or batch < 1:
        raise ConfigError(f"{owner}.batch", batch, "a positive integer batch size")
    for name, value in params.items():
        if isinstance(value, np.ndarray) and value.shape[0] not in (1, batch):
            raise ConfigError(
                f"{owner}.{name}",
                f"array of length {value.shape[0]}",
                f"a float or an array of length 1 or {batch} (the batch size)",
            )


class FirstOrderCurrentDriver:
    """Unit-gain first-order lag from command current to realised current.

    Continuous model, 000 §6.5.2 Eq. (6.18):

    .. math:: \\frac{I(s)}{I_c(s)} = \\frac{p}{s + p}, \\qquad p = 11.36\\ \\text{rad/s}.

    Discretised exactly for a command held constant over each sample (ZOH):

    .. math:: y_{k+1} = a\\,y_k + (1 - a)\\,u_k, \\qquad a = e^{-p\\,\\Delta t}.

    :meth:`step` returns the realised current at the present sample :math:`t_k` (which
    depends on commands up to :math:`t_{k-1}`; the lag has no direct feed-through) and
    advances the state to :math:`t_{k+1}`. A command step applied at :math:`t_0 = 0`
    therefore gives exactly :math:`1 - e^{-p\\,k\\,\\Delta t}` at the k-th call.

    Parameters
    ----------
    dt
        Sample time of the run (s).
    pole
        Pole :math:`p` (rad/s); float or ``(B,)`` array. Default 11.36 rad/s
        (000 Eq. (6.18)).
    time_constant
        Alternatively the time constant :math:`\\tau = 1/p` (s). Give ``pole`` or
        ``time_constant``, not both.
    """

    def __init__(
        self,
        dt: float,
        pole: ArrayLike | None = None,
        *,
        time_constant: ArrayLike | None = None,
    ) -> None:
        self.dt = check_dt(dt)
        if pole is not None and time_constant is not None:
            raise ConfigError(
                "FirstOrderCurrentDriver.time_constant",
                time_constant,
                "either pole or time_constant, not both",
            )
        if time_constant is not None:
            tau = as_parameter(time_constant, "time_constant", positive=True)
            self.pole: Param = as_parameter(1.0 / np.asarray(tau), "pole", positive=True)
        else:
            self.pole = as_parameter(POLE_EQ_6_18 if pole is None else pole, "pole", positive=True)
        self._a = np.exp(-np.asarray(self.pole) * self.dt)
        self._b = 1.0 - self._a
        self._y: NDArray[np.float64] | None = None
        self._tmp: NDArray[np.float64] | None = None

    @classmethod
    def eq_6_18(cls, dt: float) -> FirstOrderCurrentDriver:
        """The power-supply module of 000 §6.5.2 Eq. (6.18), :math:`p = 11.36` rad/s."""
        return cls(dt, POLE_EQ_6_18)

    @property
    def time_constant(self) -> Param:
        """Time constant :math:`1/p` (s)."""
        tau = 1.0 / np.asarray(self.pole)
        return float(tau) if tau.ndim == 0 else tau

    def reset(self, batch: int, initial_current: ArrayLike = 0.0) -> None:
        """Set the realised current of all ``batch`` runs to ``initial_current`` (A)."""
        check_batch({"pole": self.pole}, batch, "FirstOrderCurrentDriver")
        init = np.asarray(initial_current, dtype=np.float64)
        self._y = np.array(np.broadcast_to(init, (batch,)), dtype=np.float64)
        self._tmp = np.empty(batch, dtype=np.float64)

    def step(self, current_command: ArrayLike) -> NDArray[np.float64]:
        """Advance one sample.

        Parameters
        ----------
        current_command
            Command current :math:`u_k` (A), ``(B,)`` or a scalar; held over
            :math:`[t_k, t_{k+1})`.

        Returns
        -------
        numpy.ndarray
            Realised current :math:`y_k` at the present sample (A), ``(B,)``.
        """
        if self._y is None or self._tmp is None:
            raise HybridlabError("FirstOrderCurrentDriver: call reset(batch) before step()")
        out = self._y.copy()
        np.multiply(self._b, current_command, out=self._tmp)
        self._y *= self._a
        self._y += self._tmp
        return out

    def frequency_response(self, f_hz: ArrayLike, *, discrete: bool = False) -> NDArray:
        """Complex frequency response (A/A).

        Parameters
        ----------
        f_hz
            Frequencies (Hz). Broadcast against the parameters: with ``(B,)`` parameters
            pass ``f[:, None]`` to get ``(n, B)``.
        discrete
            ``False``: the continuous :math:`H(j\\omega) = p/(j\\omega + p)`
            (000 Eq. (6.18)); ``True``: the ZOH model used by :meth:`step`,
            :math:`H(z) = (1-a)/(z-a)` at :math:`z = e^{j\\omega\\Delta t}`.

        Returns
        -------
        numpy.ndarray
            Complex gain (dimensionless).
        """
        w = 2.0 * np.pi * np.asarray(f_hz, dtype=np.float64)
        if discrete:
            z = np.exp(1j * w * self.dt)
            return self._b / (z - self._a)
        p = np.asarray(self.pole)
        return p / (1j * w + p)
