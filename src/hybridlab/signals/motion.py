"""Uniformly sampled ground acceleration.

A :class:`GroundMotion` is one horizontal ground-acceleration history ``a_g`` in m/s²,
sampled at ``t_k = k·dt`` (k = 0 … N−1). It is immutable: every operation returns a new
motion. The time of the last sample, ``(N−1)·dt``, is called its *duration*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError, HybridlabError

_GRID_TOL = 1e-9
"""Relative slack (in samples) when a duration is rounded down to the sampling grid."""


def _check_positive(key: str, value: object, unit: str) -> float:
    """Return ``value`` as a float if it is a finite number > 0, else raise ConfigError."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ConfigError(key, value, f"a finite number > 0 ({unit})")
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise ConfigError(key, value, f"a finite number > 0 ({unit})")
    return number


def grid_count(duration: float, dt: float) -> int:
    """Number of samples ``floor(duration/dt) + 1`` on the grid ``k·dt`` within ``[0, duration]``.

    Parameters
    ----------
    duration
        End time (s), ≥ 0.
    dt
        Time step (s), > 0.

    Returns
    -------
    int
        Sample count; a duration that is a multiple of ``dt`` up to rounding keeps its end
        sample.
    """
    return math.floor(duration / dt + _GRID_TOL) + 1


@dataclass(frozen=True, eq=False)
class GroundMotion:
    """A ground-acceleration history sampled every ``dt`` seconds.

    Parameters
    ----------
    dt
        Time step (s), finite and > 0.
    acceleration
        Ground acceleration ``a_g(t_k)`` (m/s²), shape ``(N,)`` with N ≥ 1, finite.
        Stored as a read-only float64 copy.
    name
        Label for reports, e.g. ``"El Centro NS"``.

    Raises
    ------
    ConfigError
        When ``dt`` is not finite and positive, or ``acceleration`` is not a non-empty
        finite 1-D array.
    """

    dt: float
    acceleration: np.ndarray = field(repr=False)
    name: str = ""

    def __post_init__(self) -> None:
        dt = _check_positive("dt", self.dt, "s")
        try:
            acc = np.array(self.acceleration, dtype=np.float64, copy=True)
        except (TypeError, ValueError):
            raise ConfigError(
                "acceleration", type(self.acceleration).__name__, "a 1-D array of numbers (m/s²)"
            ) from None
        if acc.ndim != 1 or acc.size == 0:
            raise ConfigError(
                "acceleration", f"array of shape {acc.shape}", "a non-empty 1-D array (N,) (m/s²)"
            )
        if not np.all(np.isfinite(acc)):
            bad = int(np.flatnonzero(~np.isfinite(acc))[0])
            raise ConfigError(
                "acceleration", f"non-finite value at sample {bad}", "finite values (m/s²)"
            )
        acc.flags.writeable = False
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "acceleration", acc)
        object.__setattr__(self, "name", str(self.name))

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of samples N."""
        return int(self.acceleration.size)

    @property
    def duration(self) -> float:
        """Time of the last sample, ``(N−1)·dt`` (s)."""
        return (self.n - 1) * self.dt

    @property
    def time(self) -> np.ndarray:
        """Sample times ``t_k = k·dt`` (s), shape ``(N,)``."""
        return np.arange(self.n, dtype=np.float64) * self.dt

    @property
    def peak(self) -> float:
        """Peak ground acceleration ``max_k |a_g(t_k)|`` (m/s²)."""
        return float(np.max(np.abs(self.acceleration)))

    @property
    def time_of_peak(self) -> float:
        """Time of the first sample where ``|a_g|`` reaches :attr:`peak` (s)."""
        return float(np.argmax(np.abs(self.acceleration))) * self.dt

    # ------------------------------------------------------------------ operations
    def _with(self, acceleration: ArrayLike, dt: float | None = None) -> GroundMotion:
        return GroundMotion(self.dt if dt is None else dt, np.asarray(acceleration), self.name)

    def scaled(self, factor: float) -> GroundMotion:
        """Return the motion multiplied by ``factor`` (dimensionless, finite)."""
        if isinstance(factor, bool) or not isinstance(
            factor, int | float | np.floating | np.integer
        ):
            raise ConfigError("factor", factor, "a finite number")
        if not math.isfinite(float(factor)):
            raise ConfigError("factor", factor, "a finite number")
        return self._with(self.acceleration * float(factor))

    def scaled_to_peak(self, peak: float) -> GroundMotion:
        """Return the motion scaled so that ``max |a_g| = peak``.

        Parameters
        ----------
        peak
            Target peak ground acceleration (m/s²), finite and > 0.

        Raises
        ------
        ConfigError
            When ``peak`` is not finite and positive.
        HybridlabError
            When the motion is identically zero and cannot be scaled.
        """
        target = _check_positive("peak", peak, "m/s²")
        current = self.peak
        if current == 0.0:
            raise HybridlabError(
                f"ground motion {self.name or '(unnamed)'} is identically zero; "
                "expected a motion with a non-zero peak to scale"
            )
        return self._with(self.acceleration * (target / current))

    def resampled(self, dt: float) -> GroundMotion:
        """Return the motion linearly interpolated onto the grid ``k·dt``.

        The new grid runs from 0 to the old end time ``(N−1)·dt_old`` rounded down to a
        multiple of the new ``dt``; values between old samples are linear interpolants
        (``numpy.interp``).

        Parameters
        ----------
        dt
            New time step (s), finite and > 0.
        """
        new_dt = _check_positive("dt", dt, "s")
        n_new = grid_count(self.duration, new_dt)
        t_new = np.minimum(np.arange(n_new, dtype=np.float64) * new_dt, self.duration)
        return self._with(np.interp(t_new, self.time, self.acceleration), new_dt)

    def truncated(self, duration: float) -> GroundMotion:
        """Return the samples with ``t_k ≤ duration``.

        Parameters
        ----------
        duration
            Kept length (s), finite and > 0. A duration at or beyond :attr:`duration`
            returns an unchanged copy.
        """
        length = _check_positive("duration", duration, "s")
        n_keep = min(self.n, grid_count(length, self.dt))
        return self._with(self.acceleration[:n_keep])

    def padded(self, duration: float) -> GroundMotion:
        """Return the motion extended with zeros to a total duration.

        The result has samples up to ``t = duration`` (rounded down to the grid); the added
        samples are zero (free vibration after the record).

        Parameters
        ----------
        duration
            Total duration of the result (s), finite and ≥ :attr:`duration`. To append
            ``T`` seconds of zeros call ``motion.padded(motion.duration + T)``.

        Raises
        ------
        ConfigError
            When ``duration`` is shorter than the motion itself.
        """
        length = _check_positive("duration", duration, "s")
        n_total = grid_count(length, self.dt)
        if n_total < self.n:
            raise ConfigError(
                "duration",
                duration,
                f"a total duration ≥ {self.duration:g} s (padded() extends to a total length; "
                "use truncated() to shorten)",
            )
        out = np.zeros(n_total)
        out[: self.n] = self.acceleration
        return self._with(out)

    def renamed(self, name: str) -> GroundMotion:
        """Return the same samples under another label."""
        return GroundMotion(self.dt, self.acceleration, name)

    def __repr__(self) -> str:
        return (
            f"GroundMotion(name={self.name!r}, dt={self.dt:g}, n={self.n}, "
            f"peak={self.peak:.6g} m/s²)"
        )
