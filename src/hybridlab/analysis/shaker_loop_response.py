"""Frequency responses of the compensated shaker loop of 000 §4.4.2 Fig. 4.20.

The loop is :class:`~hybridlab.control.shaker_compensation.ShakerCompensator` and the shaker
of Eq. (4.7) (:class:`~hybridlab.plants.shaker.VelocityModeShaker`), stepped as
:func:`~hybridlab.analysis.shaker_tuning.closed_loop_simulation` steps them (its loop
timing: the compensator sees the measurements of the previous tick). :func:`closed_loop_response`
is the transfer function ``Y(z)/V_cmd(z)`` of that loop on ``z = exp(j w dt)``::

    K(z)   = 100 K_g1 K_g2 P(z) C(z)                       (V per m/s)
    L(z)   = K(z) H_d(z) z^-1 (1 + K_di dt/2 (z+1)/(z-1))   (loop broken at the voltage)
    H_io   = K(z) H_d(z) P(z) / (1 + L(z))

with ``C(z)`` the discrete PID (:class:`~hybridlab.control.pid.PID`), ``H_d`` the ZOH shaker
``u_k -> v_{k+1}``, ``z^-1`` the one-sample measurement delay and the trapezoid stroke
integrator. :func:`continuous_closed_loop_response` is the continuous 000 Eq. (4.8)-(4.9).
The gains are in the controller units of 000 Table 5.2 (kine, cm, V; see
:mod:`hybridlab.control.shaker_compensation`); the responses are dimensionless.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.control.filters import chebyshev_bandpass_analog
from hybridlab.control.lti import unit_circle
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import (
    CONTROLLER_UNITS_PER_SI,
    Prefilter,
    ShakerCompensator,
)
from hybridlab.plants.shaker import EQ_4_7_DEN, EQ_4_7_NUM, VelocityModeShaker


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
