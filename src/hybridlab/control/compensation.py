"""Delay and dynamics compensation for actuator RTHS: one compiled block, seven forms.

In displacement control the specimen lags the command: the actuator's dynamics and the
loop's delays act as negative damping on the numerical substructure and may destabilise
the test (Horiuchi et al. 1999). A compensator turns the target ``d`` — the numerical
substructure's displacement at the experimental DOF, with its velocity ``ḋ`` and
acceleration ``d̈`` — and the measured displacement ``x_m`` into the actuator command
``u``. Every tick::

    d'  = AD(d)  if the target passes an A/D (the benchmark's sample controller), else d
    y_p = DA(F(d', ḋ, d̈))                       feed-forward, one of the forms below
    u   = DA(G_c(AD(y_p − x_m)))  with feedback,  else  u = y_p
    G_c(s) = k_p + k_i/s                         (PI, Tustin)

with the converters of the benchmark (``rths_benchmark.md`` "Interface"): A/D saturates to
``±range`` then quantises to ``step``; D/A quantises then saturates (2⁻¹⁸ m and ±3.8 m).
The feed-forward ``F``, each scaled by ``1/gain`` (the plant's DC gain, 1.0075 for the
benchmark) except the adaptive one:

- **identity** ``F = d``;
- **phase lead** ``F(s) = (A s + B)/(s + C)``, Tustin; with lead time ``T`` and ratio
  ``α``, ``(T s + 1)/(α T s + 1)`` (003 "Velocity Feedback Compensation"; the benchmark's
  ``G_T`` is ``A = 50.8316``, ``B = C = 8570.40``);
- **polynomial extrapolation** of order ``n`` = 1–3 (Horiuchi et al. 1999): the
  Lagrange polynomial through ``d`` at ``t, t − Δ, …, t − nΔ`` evaluated at ``t + τ``,
  ``F = Σᵢ cᵢ d(t − iΔ)``, ``cᵢ = Πⱼ≠ᵢ (τ + jΔ)/((j − i)Δ)``
  (:func:`extrapolation_coefficients`);
- **model-based inverse** of a first-order discrete actuator model (Chen & Ricles 2009):
  ``x_{k+1} = x_k + (u_k − x_k)/α`` inverted with the target for ``x_{k+1}``,
  ``F_k = α d_k − (α − 1) d_{k−1}``, ``α = 1 + τ/Δt``;
- **derivative feed-forward**: the Taylor inverse of a delay ``e^{−sτ}``,
  ``F = d + τ ḋ + ½τ² d̈``, with the substructure's own exact ``ḋ`` and ``d̈``
  (no differentiation of a measured signal);
- **adaptive** (the adaptive time-series compensator of Chae, Kazemibidokhti & Ricles
  2013): ``F = a₀ d + a₁ ḋ + a₂ d̈`` with the coefficients re-estimated on line by
  exponentially weighted least squares of the feed-forward output on the measured
  response, ``y_f ≈ a₀ x_f + a₁ ẋ_f + a₂ ẍ_f`` (the inverse of what lies between them:
  the plant, or the plant in its PI loop), where ``y_f`` and ``x_f`` are ``y_p`` and the
  measured displacement through one second-order low-pass whose states give ``ẋ_f``,
  ``ẍ_f`` without differencing; each estimate is clipped to ``[lo, hi]`` per coefficient
  (bounded adaptation) and adaptation starts after a warm-up;
- **rls**: the RLS inverse model with Butterworth pre-filter of the multi-axial benchmark,
  ``u = θᵀ [d_k … d_{k−n+1}]`` with ``θ`` fitted on line, its algebraic loop solved
  exactly (:mod:`hybridlab.control.rls`; not scaled by ``1/gain``: the fit is the inverse).

Each form is a compensator kind that declares itself (:mod:`hybridlab.control.
compensator_kind`): a :class:`Compensator` subclass with its TOML ``type``, its named
fields with units, its state size and its kernels. This module imports the modules that
declare the package's kinds and generates the dispatch over every declared kind
(:meth:`hybridlab.parts.Family.generate`), which :func:`compensator_step` calls; the
static imports below are also what puts those modules in the kernel cache's stamp of
every kernel that calls it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numba import njit

from hybridlab.control.compensator_kind import (
    BENCHMARK_CONVERTER,
    C_FORM,
    COMPENSATORS,
    S_FORM,
    C,
    Compensator,
    S,
    compensator,
)
from hybridlab.control.rls import RLSInverse
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets, width

__all__ = [
    "BENCHMARK_CONVERTER",
    "BENCHMARK_LEAD",
    "BENCHMARK_PI",
    "COMPENSATORS",
    "Adaptive",
    "Compensator",
    "DerivativeFeedforward",
    "Extrapolation",
    "Identity",
    "Inverse",
    "PhaseLead",
    "RLSInverse",
    "ad_convert",
    "compensator_feedforward",
    "compensator_record",
    "compensator_step",
    "da_convert",
    "extrapolation_coefficients",
    "taylor_coefficients",
    "tustin_lead",
]

BENCHMARK_LEAD = (50.83163360273612, 8570.397339444286, 8570.397339444286)
"""``(A, B, C)`` of the benchmark's feed-forward ``G_T(s) = (A s + B)/(s + C)``."""
BENCHMARK_PI = (2.0, 95.0)
"""``(k_p, k_i)`` of the benchmark's ``G_c(s) = 2 + 95/s`` (–, 1/s)."""


def extrapolation_coefficients(order: int, delay: float, spacing: float) -> np.ndarray:
    """Weights ``cᵢ`` of the order-``n`` Lagrange extrapolation (Horiuchi et al. 1999).

    ``d(t + τ) ≈ Σᵢ₌₀ⁿ cᵢ d(t − iΔ)``, ``cᵢ = Πⱼ≠ᵢ (τ + jΔ)/((j − i)Δ)``.

    For ``d = e^{jωt}`` the error of the prediction is, to leading order,
    ``ωⁿ⁺¹ Πⱼ₌₀ⁿ (τ + jΔ)/(n + 1)!`` (the Lagrange remainder; for ``n = 3``
    ``ω⁴ τ(τ+Δ)(τ+2Δ)(τ+3Δ)/4!``). White noise of standard deviation ``σ`` on ``d`` comes
    out with standard deviation ``σ √Σcᵢ²`` — the noise gain, which grows quickly as
    ``Δ`` shrinks below ``τ``.

    Parameters
    ----------
    order
        ``n``, 1 to 3.
    delay
        ``τ`` (s), the time ahead.
    spacing
        ``Δ`` (s), the node spacing (a whole number of samples in a test).

    Returns
    -------
    numpy.ndarray
        ``(n + 1,)`` weights (dimensionless), summing to 1.
    """
    if order not in (1, 2, 3):
        raise ConfigError("order", order, "an extrapolation order of 1, 2 or 3")
    if not spacing > 0:
        raise ConfigError("node_spacing", spacing, "a positive node spacing")
    c = np.ones(order + 1)
    for i in range(order + 1):
        for j in range(order + 1):
            if j != i:
                c[i] *= (delay + j * spacing) / ((j - i) * spacing)
    return c


def tustin_lead(a: float, b: float, c: float, dt: float) -> tuple[float, float, float]:
    """``(b0, b1, a1)`` of ``(A s + B)/(s + C)`` by Tustin, ``s = (2/Δt)(z − 1)/(z + 1)``:
    ``y_k = b0 x_k + b1 x_{k−1} − a1 y_{k−1}``."""
    k = 2.0 / dt
    return (a * k + b) / (k + c), (b - a * k) / (k + c), (c - k) / (k + c)


def taylor_coefficients(delay: float, gain: float = 1.0) -> tuple[float, float, float]:
    """``(a₀, a₁, a₂) = (1, τ, τ²/2)/gain`` (–, s, s²): the Taylor inverse of the delay
    ``e^{−sτ}`` divided by the plant gain, the derivative form's and the adaptive form's
    start."""
    return 1.0 / gain, delay / gain, 0.5 * delay**2 / gain


def _check_delay(delay: float) -> None:
    if not delay >= 0:
        raise ConfigError("delay", delay, "a delay of 0 s or more")


# ----------------------------------------------------------------------------- none


@njit(cache=True)
def identity_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``F = d/gain`` (m)."""
    return d * p[C.inverse_gain]


@compensator("none", (), feedforward=identity_feedforward)
@dataclass
class Identity(Compensator):
    """No feed-forward, ``F = d/gain``: the converters and the PI loop alone."""

    def values(self) -> list[float]:
        """No fields of its own."""
        return []


# ----------------------------------------------------------------------------- phase lead

LEAD = (("b0", "1"), ("b1", "1"), ("a1", "1"))
"""Fields of the phase lead: its Tustin coefficients (:func:`tustin_lead`)."""
L = offsets(LEAD, C_FORM)
LEAD_STATE = (("output", "m"),)
"""State of the phase lead: its last output."""
LS = offsets(LEAD_STATE, S_FORM)


@njit(cache=True)
def phase_lead_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``y_k = b0 d_k + b1 d_{k−1} − a1 y_{k−1}``, then ``F = y/gain`` (m)."""
    y = p[L.b0] * d + p[L.b1] * s[S.previous_target] - p[L.a1] * s[LS.output]
    s[LS.output] = y
    return y * p[C.inverse_gain]


@compensator("phase_lead", LEAD, state_size=width(LEAD_STATE), feedforward=phase_lead_feedforward)
@dataclass
class PhaseLead(Compensator):
    """Phase lead ``F(s) = (A s + B)/(s + C)`` by Tustin (module docstring).

    Parameters
    ----------
    lead
        ``(A, B, C)`` (–, 1/s, 1/s); the benchmark's ``G_T`` by default.
    """

    lead: tuple[float, float, float] = BENCHMARK_LEAD

    @classmethod
    def benchmark(cls, dt: float) -> PhaseLead:
        """The benchmark's sample controller: ``G_T`` phase lead, then PI ``2 + 95/s``,
        the target through the A/D (``rths_benchmark.md`` "Sample controller")."""
        kp, ki = BENCHMARK_PI
        return cls(dt, feedback=True, kp=kp, ki=ki, target_ad=True)

    def values(self) -> list[float]:
        """``(b0, b1, a1)`` of :func:`tustin_lead`."""
        return list(tustin_lead(*self.lead, self.dt))


# ----------------------------------------------------------------------------- extrapolation

EXTRAPOLATION = (("order", "1"), ("spacing", "1"), ("weights", "1", 4))
"""Fields of the extrapolation: ``n``, the node spacing in samples, ``c₀ … c₃`` (zero past
``cₙ``)."""
X = offsets(EXTRAPOLATION, C_FORM)


@njit(cache=True)
def extrapolation_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``F = Σᵢ cᵢ d(t − iΔ)/gain`` (m) over the targets kept in a ring of
    ``n × spacing + 1`` samples (the kind's state); targets before the start are 0."""
    order, m = int(p[X.order]), int(p[X.spacing])
    ring = s[S_FORM:]
    size = order * m + 1
    k = int(s[S.tick])
    ring[k % size] = d
    y = 0.0
    for i in range(order + 1):
        j = k - i * m
        y += p[X.weights + i] * (ring[j % size] if j >= 0 else 0.0)
    return y * p[C.inverse_gain]


@compensator(
    "extrapolation",
    EXTRAPOLATION,
    state_size=lambda c: c.order * c.spacing_samples + 1,
    feedforward=extrapolation_feedforward,
)
@dataclass
class Extrapolation(Compensator):
    """Polynomial extrapolation (Horiuchi et al. 1999; module docstring).

    Parameters
    ----------
    delay
        ``τ`` (s), the time ahead.
    order, node_spacing
        Order (1–3) and node spacing (s, rounded to whole samples; 0: one sample).
    """

    delay: float = 0.0
    order: int = 3
    node_spacing: float = 0.0
    spacing_samples: int = field(init=False, default=1)

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_delay(self.delay)
        spacing = self.node_spacing if self.node_spacing > 0 else self.dt
        self.spacing_samples = max(1, round(spacing / self.dt))
        extrapolation_coefficients(self.order, self.delay, self.spacing_samples * self.dt)

    def values(self) -> list[float | np.ndarray]:
        """``n``, the spacing in samples and the weights padded to 4."""
        m = self.spacing_samples
        c = extrapolation_coefficients(self.order, self.delay, m * self.dt)
        return [float(self.order), float(m), np.concatenate((c, np.zeros(3 - self.order)))]


# ----------------------------------------------------------------------------- inverse

INVERSE = (("alpha", "1"),)
"""Field of the model-based inverse: ``α = 1 + τ/Δt``."""
I_ = offsets(INVERSE, C_FORM)


@njit(cache=True)
def inverse_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``F_k = (α d_k − (α − 1) d_{k−1})/gain`` (m)."""
    alpha = p[I_.alpha]
    return (alpha * d - (alpha - 1.0) * s[S.previous_target]) * p[C.inverse_gain]


@compensator("inverse", INVERSE, feedforward=inverse_feedforward)
@dataclass
class Inverse(Compensator):
    """Model-based inverse of a first-order actuator (Chen & Ricles 2009).

    Parameters
    ----------
    delay
        ``τ`` (s) of the actuator model.
    """

    delay: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_delay(self.delay)

    def values(self) -> list[float]:
        """``α = 1 + τ/Δt``."""
        return [1.0 + self.delay / self.dt]


# ----------------------------------------------------------------------------- derivative

DERIVATIVE = (("a0", "1"), ("a1", "s"), ("a2", "s^2"))
"""Fields of the derivative feed-forward: ``(1, τ, τ²/2)``."""
D = offsets(DERIVATIVE, C_FORM)


@njit(cache=True)
def derivative_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """``F = (d + τ ḋ + ½τ² d̈)/gain`` (m)."""
    return (p[D.a0] * d + p[D.a1] * v + p[D.a2] * a) * p[C.inverse_gain]


@compensator("derivative_feedforward", DERIVATIVE, feedforward=derivative_feedforward)
@dataclass
class DerivativeFeedforward(Compensator):
    """Derivative feed-forward, the Taylor inverse of a delay (module docstring).

    Parameters
    ----------
    delay
        ``τ`` (s).
    """

    delay: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_delay(self.delay)

    def values(self) -> list[float]:
        """``(1, τ, τ²/2)``."""
        return [1.0, self.delay, 0.5 * self.delay**2]


# ----------------------------------------------------------------------------- adaptive

ADAPTIVE = (
    ("a0", "1"),
    ("a1", "s"),
    ("a2", "s^2"),
    ("bounds", "1, s, s^2", 6),
    ("forgetting", "1"),
    ("tau0", "s"),
    ("phi", "1", 4),
    ("gamma", "1", 2),
    ("corner", "rad/s"),
    ("zeta", "1"),
    ("warmup", "1"),
)
"""Fields of the adaptive form: the start ``a₀, a₁, a₂``, ``(lo, hi)`` of each, ``λ``, the
regressor scale ``τ₀ = max(τ, Δt)``, the low-pass's ZOH map ``Φ`` (row by row) and ``Γ``,
its corner ``ω_c`` and damping ``ζ``, the warm-up in samples."""
A = offsets(ADAPTIVE, C_FORM)
ADAPTIVE_STATE = (
    ("command_filter", "m, m/s", 2),
    ("measurement_filter", "m, m/s", 2),
    ("normal", "1", 6),
    ("moment", "1", 3),
    ("coefficients", "1, s, s^2", 3),
    ("last_output", "m"),
    ("scratch", "1", 3),
)
"""State of the adaptive form: the low-pass states ``[y_f, ẏ_f]`` of the feed-forward
output and ``[x_f, ẋ_f]`` of the measurement, ``R`` (upper triangle), ``r``, ``a``, the
last feed-forward output, a solve scratch."""
AS = offsets(ADAPTIVE_STATE, S_FORM)


@njit(cache=True)
def _solve3(r: np.ndarray, b: np.ndarray, out: np.ndarray) -> bool:
    """Solve the symmetric 3×3 system ``R a = b`` (``r`` = upper triangle, row-wise) by
    Cramer's rule; ``False`` when it is singular to working precision."""
    r00, r01, r02, r11, r12, r22 = r[0], r[1], r[2], r[3], r[4], r[5]
    c00 = r11 * r22 - r12 * r12
    c01 = r02 * r12 - r01 * r22
    c02 = r01 * r12 - r02 * r11
    det = r00 * c00 + r01 * c01 + r02 * c02
    scale = r00 * r11 * r22
    if not (scale > 0.0) or abs(det) <= 1e-12 * scale:
        return False
    c11 = r00 * r22 - r02 * r02
    c12 = r01 * r02 - r00 * r12
    c22 = r00 * r11 - r01 * r01
    out[0] = (c00 * b[0] + c01 * b[1] + c02 * b[2]) / det
    out[1] = (c01 * b[0] + c11 * b[1] + c12 * b[2]) / det
    out[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det
    return True


@njit(cache=True)
def adaptive_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    """The adaptive form (module docstring): ``F = a₀ d + a₁ ḋ + a₂ d̈`` (m) with ``a``
    re-fitted on the filtered last output and measurement."""
    lam, tau0 = p[A.forgetting], p[A.tau0]
    f00, f01, f10, f11 = p[A.phi], p[A.phi + 1], p[A.phi + 2], p[A.phi + 3]
    g0, g1, wc, zeta = p[A.gamma], p[A.gamma + 1], p[A.corner], p[A.zeta]
    coef = s[AS.coefficients : AS.coefficients + 3]
    if s[S.tick] == 0.0:
        coef[0], coef[1], coef[2] = p[A.a0], p[A.a1], p[A.a2]
    # the same low-pass on the last output and on the measurement it produced
    u_last = s[AS.last_output]
    yf = s[AS.command_filter : AS.command_filter + 2]
    uf, duf = yf[0], yf[1]
    yf[0] = f00 * uf + f01 * duf + g0 * u_last
    yf[1] = f10 * uf + f11 * duf + g1 * u_last
    mf = s[AS.measurement_filter : AS.measurement_filter + 2]
    xf, dxf = mf[0], mf[1]
    mf[0] = f00 * xf + f01 * dxf + g0 * xm
    mf[1] = f10 * xf + f11 * dxf + g1 * xm
    ddxf = wc * wc * (xm - mf[0]) - 2.0 * zeta * wc * mf[1]
    phi0, phi1, phi2 = mf[0], tau0 * mf[1], tau0 * tau0 * ddxf
    r, b = s[AS.normal : AS.normal + 6], s[AS.moment : AS.moment + 3]
    r[0] = lam * r[0] + phi0 * phi0
    r[1] = lam * r[1] + phi0 * phi1
    r[2] = lam * r[2] + phi0 * phi2
    r[3] = lam * r[3] + phi1 * phi1
    r[4] = lam * r[4] + phi1 * phi2
    r[5] = lam * r[5] + phi2 * phi2
    b[0] = lam * b[0] + phi0 * yf[0]
    b[1] = lam * b[1] + phi1 * yf[0]
    b[2] = lam * b[2] + phi2 * yf[0]
    if s[S.tick] >= p[A.warmup]:
        sol = s[AS.scratch : AS.scratch + 3]
        if _solve3(r, b, sol):
            scale = 1.0
            for i in range(3):
                value = sol[i] * scale  # a_i = b_i τ0^i
                coef[i] = min(max(value, p[A.bounds + 2 * i]), p[A.bounds + 2 * i + 1])
                scale *= tau0
    return coef[0] * d + coef[1] * v + coef[2] * a


@njit(cache=True)
def adaptive_record(p: np.ndarray, s: np.ndarray, y: float) -> None:
    """Keep the feed-forward output after the D/A: what the fit inverts."""
    s[AS.last_output] = y


@compensator(
    "adaptive",
    ADAPTIVE,
    state_size=width(ADAPTIVE_STATE),
    feedforward=adaptive_feedforward,
    record=adaptive_record,
)
@dataclass
class Adaptive(Compensator):
    """The adaptive time-series compensator (Chae et al. 2013; module docstring).

    Parameters
    ----------
    delay
        ``τ`` (s) of the start ``(1, τ, τ²/2)/gain``.
    bounds
        ``((lo₀, hi₀), (lo₁, hi₁), (lo₂, hi₂))`` of ``a₀`` (–), ``a₁`` (s), ``a₂`` (s²);
        default a factor 2 about the start values.
    forgetting
        Forgetting factor ``λ`` per sample (memory ``1/(1 − λ)`` samples).
    filter_frequency
        Corner of the 2nd-order Butterworth low-pass (Hz).
    warmup
        Samples before the first update.
    """

    delay: float = 0.0
    bounds: tuple[tuple[float, float], ...] | None = None
    forgetting: float = 0.9995
    filter_frequency: float = 20.0
    warmup: int = 2048

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_delay(self.delay)
        if not 0.0 < self.forgetting <= 1.0:
            raise ConfigError("forgetting", self.forgetting, "a factor in (0, 1]")

    @property
    def start(self) -> tuple[float, float, float]:
        """``(a₀, a₁, a₂)`` at the start: :func:`taylor_coefficients` of ``τ`` and gain."""
        return taylor_coefficients(self.delay, self.gain)

    def values(self) -> list[float | list[float]]:
        """The fields of :data:`ADAPTIVE`."""
        a = self.start
        bounds = self.bounds or tuple((min(0.5 * v, 2.0 * v), max(0.5 * v, 2.0 * v)) for v in a)
        wc = 2.0 * math.pi * self.filter_frequency
        zeta = math.sqrt(0.5)
        # ZOH map of ÿ = ωc²(x − y) − 2ζωc ẏ on [y, ẏ]
        a_c = np.array([[0.0, 1.0], [-(wc**2), -2.0 * zeta * wc]])
        b_c = np.array([[0.0], [wc**2]])
        m = scipy.linalg.expm(np.block([[a_c, b_c], [np.zeros((1, 3))]]) * self.dt)
        phi, gam = m[:2, :2], m[:2, 2]
        return [
            *a,
            [v for pair in bounds for v in pair],
            self.forgetting,
            max(self.delay, self.dt),
            [phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1]],
            [gam[0], gam[1]],
            wc,
            zeta,
            float(self.warmup),
        ]


@njit(cache=True)
def ad_convert(value: float, full_range: float, step: float) -> float:
    """A/D of the benchmark: saturate to ``±range``, then quantise to ``step`` (m)."""
    v = min(max(value, -full_range), full_range)
    return step * np.round(v / step)


@njit(cache=True)
def da_convert(value: float, full_range: float, step: float) -> float:
    """D/A of the benchmark: quantise to ``step``, then saturate to ``±range`` (m)."""
    v = step * np.round(value / step)
    return min(max(v, -full_range), full_range)


_dispatch = COMPENSATORS.generate(__file__)
compensator_feedforward = _dispatch.compensator_feedforward
compensator_record = _dispatch.compensator_record


@njit(cache=True)
def compensator_step(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:
    """Command ``u`` (m) for the target ``d`` (m), ``ḋ`` (m/s), ``d̈`` (m/s²) and the
    measured displacement ``x_m`` (m); the module docstring's equations: the common head
    (the converters and the PI loop) around the kind's feed-forward, reached through the
    generated dispatch. State: the head's (previous target, PI integral and error, tick
    count) and the kind's."""
    kind = int(p[C.kind])
    conv = p[C.converters] > 0.0
    rng, step = p[C.converter_range], p[C.converter_step]
    target = ad_convert(d, rng, step) if p[C.target_ad] > 0.0 else d
    y = compensator_feedforward(kind, p, s, target, v, a, xm)
    s[S.previous_target] = target
    if conv:
        y = da_convert(y, rng, step)
    if p[C.feedback] > 0.0:
        e = y - xm
        if conv:
            e = ad_convert(e, rng, step)
        s[S.integral] += 0.5 * p[C.ki] * p[C.dt] * (e + s[S.error])
        s[S.error] = e
        u = p[C.kp] * e + s[S.integral]
        if conv:
            u = da_convert(u, rng, step)
    else:
        u = y
    compensator_record(kind, p, s, y)
    s[S.tick] += 1.0
    return u
