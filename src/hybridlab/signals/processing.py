"""Basic processing of ground-motion records: baseline correction, integration, Arias intensity.

Integrals use the trapezoid rule on the sampling grid ``t_k = k·dt``, starting from zero at
``t_0``. The integrating functions accept a :class:`GroundMotion` or a plain array with its
``dt``; arrays may be ``(N,)`` or batched ``(B, N)`` (time on the last axis).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import cumulative_trapezoid

from hybridlab.errors import ConfigError
from hybridlab.signals.motion import GroundMotion, _check_positive
from hybridlab.units import G_STANDARD


def _signal(motion: GroundMotion | ArrayLike, dt: float | None) -> tuple[np.ndarray, float]:
    """Return ``(samples, dt)`` of a motion, or of an array with an explicit ``dt``."""
    if isinstance(motion, GroundMotion):
        if dt is not None and not math.isclose(float(dt), motion.dt, rel_tol=1e-12):
            raise ConfigError("dt", dt, f"None or the motion's own dt = {motion.dt:g} s")
        return np.asarray(motion.acceleration), motion.dt
    if dt is None:
        raise ConfigError("dt", dt, "a time step > 0 (s) when an array is passed")
    x = np.asarray(motion, dtype=np.float64)
    if x.ndim not in (1, 2) or x.shape[-1] == 0:
        raise ConfigError("motion", f"array of shape {x.shape}", "an array (N,) or (B, N)")
    return x, _check_positive("dt", dt, "s")


def resample(motion: GroundMotion, dt: float) -> GroundMotion:
    """Linear resampling onto ``k·dt``; the same as :meth:`GroundMotion.resampled`."""
    return motion.resampled(dt)


def baseline_correct(motion: GroundMotion, order: int = 1) -> GroundMotion:
    """Remove the least-squares polynomial trend of the acceleration.

    ``a_c(t_k) = a(t_k) − p(t_k)`` where ``p`` is the polynomial of degree ``order`` that
    minimises ``Σ_k (a(t_k) − p(t_k))²`` (``order = 0`` removes the mean, ``1`` a linear
    trend). Fitted on the normalised time ``2 t/t_end − 1`` for conditioning.

    Parameters
    ----------
    motion
        Ground motion (m/s²).
    order
        Polynomial degree, 0 ≤ order < N.

    Returns
    -------
    GroundMotion
        The corrected motion (m/s²), same ``dt`` and name.
    """
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 0:
        raise ConfigError("order", order, "a polynomial degree ≥ 0")
    if order >= motion.n:
        raise ConfigError("order", order, f"a polynomial degree < the sample count {motion.n}")
    acc = np.asarray(motion.acceleration)
    if motion.n == 1:
        return GroundMotion(motion.dt, acc - acc, motion.name)
    x = 2.0 * np.arange(motion.n, dtype=np.float64) / (motion.n - 1) - 1.0
    coef = np.polynomial.polynomial.polyfit(x, acc, int(order))
    trend = np.polynomial.polynomial.polyval(x, coef)
    return GroundMotion(motion.dt, acc - trend, motion.name)


def cumulative_velocity(motion: GroundMotion | ArrayLike, dt: float | None = None) -> np.ndarray:
    """Ground velocity by trapezoid integration of the acceleration.

    ``v_0 = 0``, ``v_{k+1} = v_k + dt (a_k + a_{k+1}) / 2``.

    Parameters
    ----------
    motion
        Ground motion, or an acceleration array (m/s²) ``(N,)`` or ``(B, N)``.
    dt
        Time step (s), only for an array.

    Returns
    -------
    numpy.ndarray
        Velocity (m/s), same shape as the acceleration.
    """
    x, step = _signal(motion, dt)
    return cumulative_trapezoid(x, dx=step, axis=-1, initial=0.0)


def cumulative_displacement(
    motion: GroundMotion | ArrayLike, dt: float | None = None
) -> np.ndarray:
    """Ground displacement by two trapezoid integrations (see :func:`cumulative_velocity`).

    ``d_0 = 0``, ``d_{k+1} = d_k + dt (v_k + v_{k+1}) / 2``.

    Returns
    -------
    numpy.ndarray
        Displacement (m), same shape as the acceleration.
    """
    x, step = _signal(motion, dt)
    velocity = cumulative_trapezoid(x, dx=step, axis=-1, initial=0.0)
    return cumulative_trapezoid(velocity, dx=step, axis=-1, initial=0.0)


def arias_intensity(
    motion: GroundMotion | ArrayLike, dt: float | None = None, cumulative: bool = False
) -> np.ndarray | float:
    """Arias intensity ``I_A = π/(2g) ∫₀^T a(t)² dt`` (Arias 1970), trapezoid rule.

    Parameters
    ----------
    motion
        Ground motion, or an acceleration array (m/s²) ``(N,)`` or ``(B, N)``.
    dt
        Time step (s), only for an array.
    cumulative
        Return the running integral ``I_A(t_k)`` instead of the total.

    Returns
    -------
    float or numpy.ndarray
        Arias intensity (m/s): a float for one ``(N,)`` series, ``(B,)`` for a batch, or
        the running value with the shape of the input when ``cumulative``.
    """
    x, step = _signal(motion, dt)
    factor = math.pi / (2.0 * G_STANDARD)
    running = factor * cumulative_trapezoid(x**2, dx=step, axis=-1, initial=0.0)
    if cumulative:
        return running
    total = running[..., -1]
    return float(total) if np.ndim(total) == 0 else total
