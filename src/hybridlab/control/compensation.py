"""Delay and dynamics compensation for actuator RTHS: one compiled block, six forms.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numba import njit

from hybridlab.control.rls import rls_row, rls_state_size, rls_step
from hybridlab.errors import ConfigError

IDENTITY, EXTRAPOLATION, PHASE_LEAD, INVERSE, DERIVATIVE, ADAPTIVE, RLS = range(7)
KINDS = {
    "none": IDENTITY,
    "extrapolation": EXTRAPOLATION,
    "phase_lead": PHASE_LEAD,
    "inverse": INVERSE,
    "derivative_feedforward": DERIVATIVE,
    "adaptive": ADAPTIVE,
    "rls": RLS,
}
"""Feed-forward form → kernel code."""

BENCHMARK_LEAD = (50.83163360273612, 8570.397339444286, 8570.397339444286)
"""``(A, B, C)`` of the benchmark's feed-forward ``G_T(s) = (A s + B)/(s + C)``."""
BENCHMARK_PI = (2.0, 95.0)
"""``(k_p, k_i)`` of the benchmark's ``G_c(s) = 2 + 95/s`` (–, 1/s)."""
BENCHMARK_CONVERTER = (3.8, 2.0**-18)
"""A/D and D/A range (±m) and quantisation step (m) of the benchmark."""

C_KIND, C_FEEDBACK, C_KP, C_KI, C_DT, C_TARGET_AD, C_CONV, C_RANGE, C_STEP, C_GAIN = range(10)
C_FORM = 10
"""Index of the first form-specific parameter."""
S_PREV, S_LEAD, S_INT, S_ERR, S_TICK = range(5)
S_FORM = 8
"""Index of the first form-specific state value."""
HEAD = 10
_ADAPTIVE_STATE = 20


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


@dataclass
class Compensator:
    """A compensator of the module docstring, with per-member parameters.

    Parameters
    ----------
    form
        Feed-forward form: ``"none"``, ``"phase_lead"``, ``"extrapolation"``,
        ``"inverse"``, ``"derivative_feedforward"``, ``"adaptive"``.
    dt
        Sample time (s).
    gain
        Plant DC gain the feed-forward divides by (–).
    feedback
        Close the PI loop on ``y_p − x_m``.
    kp, ki
        PI gains (–, 1/s).
    converters
        Apply the A/D and D/A of the module docstring.
    target_ad
        Pass the target through the A/D too (the benchmark's sample controller).
    converter_range, converter_step
        ± range and quantisation step of the converters (m).
    delay
        ``τ`` (s) of the extrapolation, inverse and derivative forms (and the adaptive
        form's start).
    order, node_spacing
        Extrapolation order (1–3) and node spacing (s, rounded to whole samples).
    lead
        ``(A, B, C)`` of the phase lead.
    bounds
        Adaptive form: ``((lo₀, hi₀), (lo₁, hi₁), (lo₂, hi₂))`` of ``a₀`` (–), ``a₁`` (s),
        ``a₂`` (s²); default a factor 2 about the start values.
    forgetting
        Adaptive form: forgetting factor ``λ`` per sample (memory ``1/(1 − λ)`` samples).
    filter_frequency
        Adaptive form: corner of the 2nd-order Butterworth low-pass (Hz).
    warmup
        Adaptive form: samples before the first update.
    theta0, covariance
        RLS form: ``θ₀`` (n weights) and ``P₀`` (n × n).
    filter_order
        RLS form: order of its Butterworth pre-filter (corner ``filter_frequency``).
    signal_scale
        RLS form: factor from SI to the units the fit runs in (1000: mm).
    """

    form: str
    dt: float
    gain: float = 1.0
    feedback: bool = False
    kp: float = 0.0
    ki: float = 0.0
    converters: bool = True
    target_ad: bool = False
    converter_range: float = BENCHMARK_CONVERTER[0]
    converter_step: float = BENCHMARK_CONVERTER[1]
    delay: float = 0.0
    order: int = 3
    node_spacing: float = 0.0
    lead: tuple[float, float, float] = BENCHMARK_LEAD
    bounds: tuple[tuple[float, float], ...] | None = None
    forgetting: float = 0.9995
    filter_frequency: float = 20.0
    warmup: int = 2048
    theta0: tuple[float, ...] = ()
    covariance: tuple[tuple[float, ...], ...] = ()
    filter_order: int = 4
    signal_scale: float = 1.0
    spacing_samples: int = field(init=False, default=1)

    def __post_init__(self) -> None:
        if self.form not in KINDS:
            raise ConfigError("type", self.form, "one of " + ", ".join(KINDS))
        if not self.gain > 0:
            raise ConfigError("gain", self.gain, "a positive plant gain")
        if not self.delay >= 0:
            raise ConfigError("delay", self.delay, "a delay of 0 s or more")
        if self.form == "extrapolation":
            spacing = self.node_spacing if self.node_spacing > 0 else self.dt
            self.spacing_samples = max(1, round(spacing / self.dt))
            extrapolation_coefficients(self.order, self.delay, self.spacing_samples * self.dt)
        if self.form == "rls":
            self._rls_row()
        if self.form == "adaptive" and not 0.0 < self.forgetting <= 1.0:
            raise ConfigError("forgetting", self.forgetting, "a factor in (0, 1]")

    @classmethod
    def benchmark(cls, dt: float) -> Compensator:
        """The benchmark's sample controller: ``G_T`` phase lead, then PI ``2 + 95/s``,
        the target through the A/D (``rths_benchmark.md`` "Sample controller")."""
        kp, ki = BENCHMARK_PI
        return cls("phase_lead", dt, feedback=True, kp=kp, ki=ki, target_ad=True)

    @property
    def start(self) -> tuple[float, float, float]:
        """``(a₀, a₁, a₂)`` of the derivative form: ``(1, τ, τ²/2)/gain``."""
        return 1.0 / self.gain, self.delay / self.gain, 0.5 * self.delay**2 / self.gain

    @property
    def state_size(self) -> int:
        """State length: the common head and the form's own."""
        if self.form == "extrapolation":
            return S_FORM + self.order * self.spacing_samples + 1
        if self.form == "adaptive":
            return S_FORM + _ADAPTIVE_STATE
        if self.form == "rls":
            return S_FORM + rls_state_size(len(self.theta0), self.filter_order)
        return S_FORM

    def row(self) -> np.ndarray:
        """The packed parameter row of :func:`compensator_step`."""
        head = [
            float(KINDS[self.form]),
            float(self.feedback),
            self.kp,
            self.ki,
            self.dt,
            float(self.target_ad),
            float(self.converters),
            self.converter_range,
            self.converter_step,
            1.0 / self.gain,
        ]
        if self.form == "phase_lead":
            form = list(tustin_lead(*self.lead, self.dt))
        elif self.form == "extrapolation":
            m = self.spacing_samples
            c = extrapolation_coefficients(self.order, self.delay, m * self.dt)
            form = [float(self.order), float(m), *c, *np.zeros(3 - self.order)]
        elif self.form == "inverse":
            form = [1.0 + self.delay / self.dt]
        elif self.form == "derivative_feedforward":
            form = [1.0, self.delay, 0.5 * self.delay**2]
        elif self.form == "adaptive":
            form = self._adaptive_row()
        elif self.form == "rls":
            form = list(self._rls_row())
        else:
            form = []
        return np.array(head + form, dtype=float)

    def _rls_row(self) -> np.ndarray:
        return rls_row(
            self.theta0,
            self.covariance,
            self.dt,
            self.filter_frequency,
            self.filter_order,
            self.signal_scale,
        )

    def _adaptive_row(self) -> list[float]:
        a = self.start
        bounds = self.bounds or tuple(sorted((0.5 * v, 2.0 * v)) for v in a)
        wc = 2.0 * math.pi * self.filter_frequency
        zeta = math.sqrt(0.5)
        # ZOH map of ÿ = ωc²(x − y) − 2ζωc ẏ on [y, ẏ]
        a_c = np.array([[0.0, 1.0], [-(wc**2), -2.0 * zeta * wc]])
        b_c = np.array([[0.0], [wc**2]])
        m = scipy.linalg.expm(np.block([[a_c, b_c], [np.zeros((1, 3))]]) * self.dt)
        phi, gam = m[:2, :2], m[:2, 2]
        tau0 = max(self.delay, self.dt)
        return [
            *a,
            *(v for pair in bounds for v in pair),
            self.forgetting,
            tau0,
            phi[0, 0],
            phi[0, 1],
            phi[1, 0],
            phi[1, 1],
            gam[0],
            gam[1],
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
def _adaptive(p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float) -> float:
    """The adaptive form (module docstring). State from ``S_FORM``: filter states of the
    feed-forward output ``[y_f, ẏ_f]`` and of the measurement ``[x_f, ẋ_f]``, ``R`` (6), ``r`` (3),
    ``a`` (3), the last feed-forward output, a solve scratch (3)."""
    q = p[C_FORM:]
    st = s[S_FORM:]
    lam, tau0 = q[9], q[10]
    f00, f01, f10, f11, g0, g1, wc, zeta = q[11], q[12], q[13], q[14], q[15], q[16], q[17], q[18]
    coef = st[13:16]
    if s[S_TICK] == 0.0:
        coef[0], coef[1], coef[2] = q[0], q[1], q[2]
    # the same low-pass on the last command and on the measurement it produced
    u_last = st[16]
    uf, duf = st[0], st[1]
    st[0] = f00 * uf + f01 * duf + g0 * u_last
    st[1] = f10 * uf + f11 * duf + g1 * u_last
    xf, dxf = st[2], st[3]
    st[2] = f00 * xf + f01 * dxf + g0 * xm
    st[3] = f10 * xf + f11 * dxf + g1 * xm
    ddxf = wc * wc * (xm - st[2]) - 2.0 * zeta * wc * st[3]
    phi0, phi1, phi2 = st[2], tau0 * st[3], tau0 * tau0 * ddxf
    r, b = st[4:10], st[10:13]
    r[0] = lam * r[0] + phi0 * phi0
    r[1] = lam * r[1] + phi0 * phi1
    r[2] = lam * r[2] + phi0 * phi2
    r[3] = lam * r[3] + phi1 * phi1
    r[4] = lam * r[4] + phi1 * phi2
    r[5] = lam * r[5] + phi2 * phi2
    b[0] = lam * b[0] + phi0 * st[0]
    b[1] = lam * b[1] + phi1 * st[0]
    b[2] = lam * b[2] + phi2 * st[0]
    if s[S_TICK] >= q[19]:
        sol = st[17:20]
        if _solve3(r, b, sol):
            scale = 1.0
            for i in range(3):
                value = sol[i] * scale  # a_i = b_i τ0^i
                coef[i] = min(max(value, q[3 + 2 * i]), q[4 + 2 * i])
                scale *= tau0
    return coef[0] * d + coef[1] * v + coef[2] * a


@njit(cache=True)
def compensator_step(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:
    """Command ``u`` (m) for the target ``d`` (m), ``ḋ`` (m/s), ``d̈`` (m/s²) and the
    measured displacement ``x_m`` (m); the module docstring's equations. State: the common
    head (previous target, lead output, PI integral and error, tick count) and the form's.
    """
    kind = int(p[C_KIND])
    conv = p[C_CONV] > 0.0
    rng, step = p[C_RANGE], p[C_STEP]
    target = ad_convert(d, rng, step) if p[C_TARGET_AD] > 0.0 else d
    q = p[C_FORM:]
    if kind == PHASE_LEAD:
        y = q[0] * target + q[1] * s[S_PREV] - q[2] * s[S_LEAD]
        s[S_LEAD] = y
        y *= p[C_GAIN]
    elif kind == EXTRAPOLATION:
        order, m = int(q[0]), int(q[1])
        ring = s[S_FORM:]
        size = order * m + 1
        k = int(s[S_TICK])
        ring[k % size] = target
        y = 0.0
        for i in range(order + 1):
            j = k - i * m
            y += q[2 + i] * (ring[j % size] if j >= 0 else 0.0)
        y *= p[C_GAIN]
    elif kind == INVERSE:
        y = (q[0] * target - (q[0] - 1.0) * s[S_PREV]) * p[C_GAIN]
    elif kind == DERIVATIVE:
        y = (q[0] * target + q[1] * v + q[2] * a) * p[C_GAIN]
    elif kind == ADAPTIVE:
        y = _adaptive(p, s, target, v, a, xm)
    elif kind == RLS:
        y = rls_step(q, s[S_FORM:], target, xm)
    else:
        y = target * p[C_GAIN]
    s[S_PREV] = target
    if conv:
        y = da_convert(y, rng, step)
    if p[C_FEEDBACK] > 0.0:
        e = y - xm
        if conv:
            e = ad_convert(e, rng, step)
        s[S_INT] += 0.5 * p[C_KI] * p[C_DT] * (e + s[S_ERR])
        s[S_ERR] = e
        u = p[C_KP] * e + s[S_INT]
        if conv:
            u = da_convert(u, rng, step)
    else:
        u = y
    if kind == ADAPTIVE:  # the feed-forward output is what the fit inverts
        s[S_FORM + 16] = y
    s[S_TICK] += 1.0
    return u
