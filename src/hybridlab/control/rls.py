"""Recursive-least-squares adaptive compensator with a Butterworth pre-filter (RoDeAC).

The sample controller of the multi-axial RTHS benchmark (``../shared/benchmarks/marths.md``
"Sample controller"; Condori Uribe, Fermandois et al. 2023): per actuator, an inverse
model of the plant ``u ≈ θᵀ X`` is fitted on line and applied to the targets. Every tick,
with ``F`` a digital Butterworth low-pass of order ``n_f`` (direct form II transposed):

    x_f = F(x_m)                          the filtered measurement
    X = [x_f,k, x_f,k−1, …, x_f,k−n+1]    the last ``n`` filtered measurements, newest first
    T = [d_k, d_k−1, …, d_k−n+1]          the last ``n`` targets
    φ = P X/(1 + Xᵀ P X)
    P ← P − φ Xᵀ P
    θ ← θ + φ (u_f − θᵀ X),   u_f = F(u)  (the same filter on this tick's command)
    u = θᵀ T

(forgetting factor 1). ``u_f`` depends on ``u`` and ``u`` on the updated ``θ``: an
algebraic loop. With the filter's direct-feedthrough ``b₀`` and its state ``z``,
``u_f = b₀ u + z``, so ``u = θᵀT + g (b₀ u + z − θᵀX)`` with ``g = φᵀT``, solved exactly:

    u = (θᵀT + g (z − θᵀX)) / (1 − g b₀).

The package runs the loop in millimetres with a ``P₀`` computed in metres; the signals are
multiplied by ``signal_scale`` (1000 for the benchmark: SI in, mm inside) and the command
divided by it, which keeps that quirk (docs/decisions.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numba import njit

from hybridlab.control.compensator_kind import C_FORM, S_FORM, Compensator, compensator
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets

FIELDS = (
    ("regressors", "1"),
    ("filter_order", "1"),
    ("signal_scale", "1"),
    ("numerator", "1", "filter_order + 1"),
    ("denominator", "1", "filter_order + 1"),
    ("theta0", "1", "regressors"),
    ("covariance", "1", "regressors²"),
)
"""The rls kind's fields: ``n``, ``n_f``, the scale, the filter's ``b`` and ``a``, ``θ₀``
and ``P₀`` (row by row; in the scaled units squared⁻¹)."""
R = offsets(FIELDS, C_FORM)
"""Indices of the fields with a fixed place; the rest follow ``numerator`` in order."""

MARTHS_THETA0 = (
    (5.414703531415922, 1.962806653915435, -1.5048252596678648, -4.957763803987514),
    (6.058172628218169, 2.1998157465448687, -1.6745976342164963, -5.538499858188244),
)
"""``θ₀`` of actuators 1 and 2 (marths.md "Sample controller")."""
MARTHS_P0 = (
    (
        (83906.42815747605, -45046.00810957712, -27999.32600478411, -10761.293403738875),
        (-45046.00810957712, 106712.78321277935, -33590.12199030656, -27999.85520077352),
        (-27999.32600478411, -33590.12199030656, 106712.89471242572, -45046.64880621686),
        (-10761.293403738875, -27999.85520077352, -45046.64880621686, 83907.59945955544),
    ),
    (
        (64773.00944011183, -51448.243763745406, -21629.930497948848, 8337.191457832922),
        (-51448.243763745406, 104560.93549403193, -31474.353558888834, -21630.104009299863),
        (-21629.930497948848, -31474.353558888834, 104561.22622571289, -51448.70807688673),
        (8337.191457832922, -21630.104009299863, -51448.70807688673, 64773.647579071796),
    ),
)
"""``P₀`` of actuators 1 and 2."""


def butterworth(order: int, frequency: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` of the digital Butterworth low-pass (bilinear, pre-warped; MATLAB's
    ``butter(n, f/(fs/2))``), ``a[0] = 1``."""
    fs = 1.0 / dt
    if not 0.0 < frequency < fs / 2:
        raise ConfigError("filter_frequency", frequency, f"a corner in (0, {fs / 2:g}) Hz")
    if order < 1 or order > 8:
        raise ConfigError("filter_order", order, "a Butterworth order of 1 to 8")
    b, a = scipy.signal.butter(order, frequency, fs=fs)
    return np.asarray(b, float), np.asarray(a, float)


def rls_row(
    theta0: Sequence[float],
    covariance: Sequence[Sequence[float]],
    dt: float,
    filter_frequency: float = 20.0,
    filter_order: int = 4,
    signal_scale: float = 1.0,
) -> list[float | np.ndarray]:
    """The rls kind's field values (:data:`FIELDS`), checked.

    Parameters
    ----------
    theta0
        ``θ₀`` (n values, dimensionless).
    covariance
        ``P₀`` (n × n, symmetric positive definite, in the scaled units squared⁻¹).
    dt
        Sample time (s).
    filter_frequency, filter_order
        The Butterworth pre-filter (Hz, order).
    signal_scale
        Factor from SI to the units the loop runs in (1000: mm).
    """
    theta = np.asarray(theta0, dtype=float)
    p0 = np.asarray(covariance, dtype=float)
    n = theta.size
    if n < 1 or theta.ndim != 1:
        raise ConfigError("theta0", list(theta0), "a list of regressor weights")
    if p0.shape != (n, n):
        raise ConfigError("covariance", p0.shape, f"a {n} × {n} matrix (one row per weight)")
    if not np.allclose(p0, p0.T, rtol=1e-12, atol=0.0) or np.any(np.linalg.eigvalsh(p0) <= 0):
        raise ConfigError("covariance", "P0", "a symmetric positive-definite matrix")
    if not signal_scale > 0:
        raise ConfigError("signal_scale", signal_scale, "a positive factor")
    b, a = butterworth(filter_order, filter_frequency, dt)
    return [float(n), float(filter_order), signal_scale, b, a, theta, p0.ravel()]


def rls_state_size(n: int, filter_order: int) -> int:
    """State length: two filter states, ``X``, ``T``, ``θ``, ``P``, a started flag and the
    scratches ``P X`` and ``Xᵀ P``."""
    return 2 * filter_order + 5 * n + n * n + 1


@njit(cache=True)
def rls_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """Command ``u`` (m) for the target ``d`` (m) and the measurement ``x_m`` (m), the
    module docstring's update. State from ``S_FORM``: ``[z_x (n_f), z_u (n_f), X (n),
    T (n), θ (n), P (n²), started, P X (n), Xᵀ P (n)]``."""
    n, nf, sc = int(p[R.regressors]), int(p[R.filter_order]), p[R.signal_scale]
    b = p[R.numerator : R.numerator + nf + 1]
    a_f = p[R.numerator + nf + 1 : R.numerator + 2 * nf + 2]
    th0 = R.numerator + 2 * nf + 2
    st = s[S_FORM:]
    zx, zu = st[:nf], st[nf : 2 * nf]
    xs = st[2 * nf : 2 * nf + n]
    ts = st[2 * nf + n : 2 * nf + 2 * n]
    th = st[2 * nf + 2 * n : 2 * nf + 3 * n]
    pm = st[2 * nf + 3 * n : 2 * nf + 3 * n + n * n]
    if st[2 * nf + 3 * n + n * n] == 0.0:  # the first tick: θ₀ and P₀
        th[:] = p[th0 : th0 + n]
        pm[:] = p[th0 + n : th0 + n + n * n]
        st[2 * nf + 3 * n + n * n] = 1.0
    x = xm * sc
    xf = b[0] * x + zx[0]
    for i in range(nf - 1):
        zx[i] = b[i + 1] * x - a_f[i + 1] * xf + zx[i + 1]
    zx[nf - 1] = b[nf] * x - a_f[nf] * xf
    for i in range(n - 1, 0, -1):
        xs[i] = xs[i - 1]
        ts[i] = ts[i - 1]
    xs[0] = xf
    ts[0] = d * sc
    den = 1.0
    flag = 2 * nf + 3 * n + n * n
    px = st[flag + 1 : flag + 1 + n]
    xp = st[flag + 1 + n : flag + 1 + 2 * n]
    for i in range(n):
        total = 0.0
        row = 0.0
        for j in range(n):
            total += pm[i * n + j] * xs[j]
            row += xs[j] * pm[j * n + i]
        px[i] = total
        xp[i] = row
        den += xs[i] * total
    g = 0.0
    th_t = 0.0
    th_x = 0.0
    for i in range(n):
        g += px[i] / den * ts[i]
        th_t += th[i] * ts[i]
        th_x += th[i] * xs[i]
    u = (th_t + g * (zu[0] - th_x)) / (1.0 - g * b[0])  # the algebraic loop, exactly
    uf = b[0] * u + zu[0]
    for i in range(nf - 1):
        zu[i] = b[i + 1] * u - a_f[i + 1] * uf + zu[i + 1]
    zu[nf - 1] = b[nf] * u - a_f[nf] * uf
    err = uf - th_x
    for i in range(n):
        th[i] += px[i] / den * err
    for i in range(n):  # P ← P − φ (Xᵀ P), as written (no symmetry assumed)
        for j in range(n):
            pm[i * n + j] -= px[i] / den * xp[j]
    return u / sc


@compensator(
    "rls",
    FIELDS,
    state_size=lambda c: rls_state_size(len(c.theta0), c.filter_order),
    feedforward=rls_feedforward,
)
@dataclass
class RLSInverse(Compensator):
    """The RLS inverse model with its Butterworth pre-filter (module docstring); not
    scaled by ``1/gain`` (the fit is the inverse).

    Parameters
    ----------
    theta0, covariance
        ``θ₀`` (n weights) and ``P₀`` (n × n).
    filter_frequency, filter_order
        Corner (Hz) and order of the Butterworth pre-filter.
    signal_scale
        Factor from SI to the units the fit runs in (1000: mm).
    """

    theta0: tuple[float, ...] = ()
    covariance: tuple[tuple[float, ...], ...] = ()
    filter_frequency: float = 20.0
    filter_order: int = 4
    signal_scale: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        self.values()

    def values(self) -> list[float | np.ndarray]:
        """:func:`rls_row` of the settings."""
        return rls_row(
            self.theta0,
            self.covariance,
            self.dt,
            self.filter_frequency,
            self.filter_order,
            self.signal_scale,
        )
