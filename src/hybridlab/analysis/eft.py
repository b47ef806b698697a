"""Linear analysis of the EFT loop: force tracking, poles, Routh, P-gain range, stability map.

The loop of :mod:`hybridlab.plants.force_actuator` linearised about rest (spool in the
first, linear segment of the flow curve, ``P_L ≪ P_s``), with ``s = jω``::

    K(s) = K_q K_s (G_p + G_d s) / d_v(s),    d_v = s²/ω_v² + 2ζ_v s/ω_v + 1
    F [a₃ s + C_l/A + g K + (A − K D C) s / Z] = g K D F_c

with ``a₃ = V_t/(4βA)``, ``g`` the load-cell gain, ``Z = m s² + c s + k`` the frame,
``D ≈ e^{−sT/2}`` the DSP's sample and hold at ``T`` and ``C`` the compensation's
voltage per unit velocity. Without compensation and at low frequency this is
``F = g K_f/(K_f + C_l/A) F_c − c_nat ẋ`` with ``c_nat = A/(K_f + C_l/A)``: the natural
velocity feedback, an anti-resonance of depth ``c/(c + c_nat)`` at the frame's natural
frequency.

The characteristic polynomial (for poles and Routh's criterion) uses the continuous lead
``(1 + T_ld s)/(1 + α T_ld s)`` and the first-order Padé ``D ≈ (1 − sT/4)/(1 + sT/4)``;
three compensations: ``"none"``; ``"exact"``, the exact inverse of the valve and
controller, ``C = (1 + ε) A d_v/(K_q K_s G_p)``; and ``"003"``, the lead of 003.

**Criteria of an EFT run** (set ``eft``, :func:`eft_criteria`; 003 §4–5 judge a test by
how well the applied force ``F`` follows the effective force ``F_c = −m ẍ_g`` and by the
frame's response against the shake-table test). With ``F`` moved back one sample to the
instants of ``F_c`` (the load cell of sample ``k`` is read at ``t_{k+1}``)::

    NRMS = 100 · rms(F − F_c) / rms(F_c),   peak error = 100 · max|F − F_c| / max|F_c|

(RMS, not mean-removed: both start at rest), the delay of ``F`` behind ``F_c`` by cross
correlation (:func:`hybridlab.analysis.rths.estimate_delay`), the peak frame
displacement, velocity and acceleration. Against the shake-table twin (``--reference``):
:func:`comparison` of the frame displacements. The shake-table twin itself
(``shake_table_frame``) is judged the same way with its effective force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from hybridlab.analysis.criteria import CriteriaSet, finite_length, register
from hybridlab.control.velocity_feedback import VelocityFeedbackCompensation
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError, DataFileError
from hybridlab.plants.force_actuator import ServoHydraulics

COMPENSATION_KINDS = ("none", "exact", "003")


@dataclass(frozen=True)
class EFTLoop:
    """The linearised EFT loop: servo-system, frame and compensation design.

    Parameters
    ----------
    hydraulics
        The servo-system.
    mass, damping, stiffness
        The frame: ``m`` (kg), ``c`` (N·s/m), ``k`` (N/m).
    dt
        The DSP's sample time (s).
    delay, alpha
        ``T_d`` (s) and ``α`` of 003's lead.
    epsilon
        Sustained over-compensation ``ε``.
    """

    hydraulics: ServoHydraulics
    mass: float
    damping: float
    stiffness: float
    dt: float = 5e-4
    delay: float = 5e-3
    alpha: float = 0.1
    epsilon: float = 0.0

    @property
    def natural_frequency(self) -> float:
        """``√(k/m)/2π`` (Hz)."""
        return float(np.sqrt(self.stiffness / self.mass) / (2 * np.pi))

    def compensation(self, kind: str) -> VelocityFeedbackCompensation:
        """The simulated compensation of ``kind`` (``"none"`` or ``"003"``)."""
        mode = {"none": "none", "003": "nonlinear"}[kind]
        return VelocityFeedbackCompensation(
            self.hydraulics, self.dt, mode, self.delay, self.alpha, self.epsilon
        )

    # ------------------------------------------------------------------ frequency domain
    def force_tracking(self, frequency: np.ndarray, kind: str = "none") -> np.ndarray:
        """``F/F_c`` at ``frequency`` (Hz), with the DSP's hold ``e^{−jωT/2}``
        and the discrete lead (module docstring)."""
        _check(kind)
        h = self.hydraulics
        s = 2j * np.pi * np.asarray(frequency, dtype=float)
        wv = 2 * np.pi * h.valve_frequency
        dv = s**2 / wv**2 + 2 * h.valve_damping * s / wv + 1
        k_loop = h.flow_gain * h.valve_gain * (h.p_gain + h.d_gain * s) / dv
        hold = np.exp(-s * self.dt / 2)
        z = self.mass * s**2 + self.damping * s + self.stiffness
        a3 = h.oil_volume / (4 * h.bulk_modulus * h.piston_area)
        g = h.load_cell_gain
        kdc: float | np.ndarray
        if kind == "none":
            kdc = 0.0
        elif kind == "exact":
            kdc = (1 + self.epsilon) * h.piston_area * (h.p_gain + h.d_gain * s) / h.p_gain
        else:
            kdc = k_loop * hold * self.compensation("003").frequency_response(frequency)
        den = a3 * s + h.leakage / h.piston_area + g * k_loop + (h.piston_area - kdc) * s / z
        return g * k_loop * hold / den

    # ------------------------------------------------------------------ polynomials
    def characteristic(self, kind: str = "none") -> np.ndarray:
        """Coefficients (highest power first) of the closed loop's characteristic
        polynomial (module docstring)."""
        _check(kind)
        h = self.hydraulics
        wv = 2 * np.pi * h.valve_frequency
        a = h.piston_area
        dv = np.array([1.0, 2 * h.valve_damping / wv, 1 / wv**2])  # low → high powers
        gc = np.array([h.p_gain, h.d_gain])
        z = np.array([self.stiffness, self.damping, self.mass])
        a3 = h.oil_volume / (4 * h.bulk_modulus * a)
        oil = np.array([h.leakage / a, a3])
        kg = h.flow_gain * h.valve_gain * h.load_cell_gain
        s = np.array([0.0, 1.0])
        eps = 1 + self.epsilon
        if kind == "003":
            t4 = self.dt / 4
            nd, dd = np.array([1.0, -t4]), np.array([1.0, t4])
            tld = self.delay / (1 - self.alpha)
            nl, dl = np.array([1.0, tld]), np.array([1.0, self.alpha * tld])
            den = P.polymul(dd, dl)
            inner = P.polyadd(P.polymul(P.polymul(oil, dv), den), kg * P.polymul(gc, den))
            comp = P.polysub(P.polymul(dv, den), eps / h.p_gain * P.polymul(gc, P.polymul(nd, nl)))
        elif kind == "exact":
            inner = P.polyadd(P.polymul(oil, dv), kg * gc)
            comp = P.polymul(dv, P.polysub(np.array([1.0]), eps / h.p_gain * gc))
        else:
            inner = P.polyadd(P.polymul(oil, dv), kg * gc)
            comp = dv
        poly = P.polyadd(P.polymul(z, inner), a * P.polymul(s, comp))
        return np.trim_zeros(poly[::-1], "f")

    def poles(self, kind: str = "none") -> np.ndarray:
        """Closed-loop poles (rad/s)."""
        return np.roots(self.characteristic(kind))

    def frame_mode(self, kind: str = "none") -> complex:
        """The pole of the frame's mode: the one nearest ``j√(k/m)``."""
        p = self.poles(kind)
        wn = 2 * np.pi * self.natural_frequency
        return complex(p[np.argmin(np.abs(p - 1j * wn))])


def _check(kind: str) -> None:
    if kind not in COMPENSATION_KINDS:
        raise ConfigError("compensation", kind, "one of " + ", ".join(COMPENSATION_KINDS))


def routh_array(coefficients: np.ndarray) -> np.ndarray:
    """Routh's array of a polynomial (highest power first); a zero first-column entry is
    replaced by a small ``ε`` (the usual rule)."""
    c = np.asarray(coefficients, dtype=float)
    c = c / c[0]
    n = len(c)
    cols = (n + 1) // 2
    table = np.zeros((n, cols))
    table[0, : len(c[0::2])] = c[0::2]
    table[1, : len(c[1::2])] = c[1::2]
    for i in range(2, n):
        if table[i - 1, 0] == 0.0:
            table[i - 1, 0] = 1e-12
        for j in range(cols - 1):
            table[i, j] = (
                table[i - 1, 0] * table[i - 2, j + 1] - table[i - 2, 0] * table[i - 1, j + 1]
            ) / table[i - 1, 0]
    return table


def routh_unstable_count(coefficients: np.ndarray) -> int:
    """Roots in the right half-plane: sign changes in the first column of Routh's array."""
    first = routh_array(coefficients)[:, 0]
    return int(np.sum(np.signbit(first[1:]) != np.signbit(first[:-1])))


def batched_roots(coefficients: np.ndarray) -> np.ndarray:
    """Roots of many polynomials of one degree at once, ``(N, n+1)`` → ``(N, n)``: the
    eigenvalues of their companion matrices in one batched ``eigvals``."""
    c = np.asarray(coefficients, dtype=float)
    c = c / c[:, :1]
    n = c.shape[1] - 1
    comp = np.zeros((c.shape[0], n, n))
    comp[:, 0, :] = -c[:, 1:]
    comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    return np.linalg.eigvals(comp)


@dataclass(frozen=True)
class GainRange:
    """The stable range of the controller's P gain for one compensation."""

    gain_min: float
    gain_max: float
    frequency_at_max: float
    """Frequency (Hz) of the pole pair that crosses into the right half-plane at ``gain_max``."""


def gain_range(loop: EFTLoop, kind: str, low: float = 1e-3, high: float = 1e2) -> GainRange:
    """The interval of ``G_p`` (the first stable one above ``low``) in which every
    closed-loop pole is in the left half-plane, by a scan refined by bisection;
    ``gain_min = 0`` when the loop is stable down to ``low``, NaN when never stable.

    The compensation is redesigned at each gain (it divides by ``G_p``, 003).
    """
    gains = np.geomspace(low, high, 241)
    stable = np.array([_stable(loop, kind, g) for g in gains])
    if not stable.any():
        return GainRange(float("nan"), float("nan"), float("nan"))
    i0 = int(np.argmax(stable))
    i1 = i0
    while i1 + 1 < len(gains) and stable[i1 + 1]:
        i1 += 1
    g_min = 0.0 if i0 == 0 else _bisect(loop, kind, gains[i0 - 1], gains[i0], rising=True)
    if i1 == len(gains) - 1:
        return GainRange(g_min, float("inf"), float("nan"))
    g_max = _bisect(loop, kind, gains[i1], gains[i1 + 1], rising=False)
    poles = _with_gain(loop, g_max * (1 + 1e-6)).poles(kind)
    worst = poles[np.argmax(poles.real)]
    return GainRange(g_min, g_max, abs(worst.imag) / (2 * np.pi))


def _with_gain(loop: EFTLoop, gain: float) -> EFTLoop:
    return EFTLoop(
        loop.hydraulics.with_(p_gain=float(gain)), loop.mass, loop.damping, loop.stiffness,
        loop.dt, loop.delay, loop.alpha, loop.epsilon,
    )  # fmt: skip


def _stable(loop: EFTLoop, kind: str, gain: float) -> bool:
    return bool(np.all(_with_gain(loop, gain).poles(kind).real < 0))


def _bisect(loop: EFTLoop, kind: str, a: float, b: float, rising: bool) -> float:
    """The gain between ``a`` and ``b`` where stability changes (geometric bisection)."""
    for _ in range(50):
        m = np.sqrt(a * b)
        if _stable(loop, kind, m) == rising:
            b = m
        else:
            a = m
    return float(np.sqrt(a * b))


@dataclass(frozen=True)
class StabilityMap:
    """The frame mode's damping ratio over structural damping and over-compensation."""

    damping_ratios: np.ndarray
    """Structural damping ratios ``ζ`` of the grid, ``(Z,)``."""
    epsilons: np.ndarray
    """Over-compensations ``ε`` of the grid, ``(E,)``."""
    mode_damping: np.ndarray
    """Damping ratio of the closed loop's frame mode, ``(E, Z)``; negative is unstable."""
    boundary: np.ndarray
    """The structural damping ratio at which the frame mode is neutral, per ``ε``, ``(E,)``."""


def stability_map(
    loop: EFTLoop, damping_ratios: np.ndarray, epsilons: np.ndarray, kind: str = "003"
) -> StabilityMap:
    """The frame mode over the grid ``ε × ζ`` as one batched root computation, and its
    boundary ``ζ(ε)`` by batched bisection (``loop.damping`` and ``loop.epsilon`` are
    replaced by the grid's values)."""
    zetas = np.asarray(damping_ratios, dtype=float)
    eps = np.asarray(epsilons, dtype=float)
    ee, zz = np.meshgrid(eps, zetas, indexing="ij")
    modes = _frame_modes(loop, ee.ravel(), zz.ravel(), kind).reshape(ee.shape)
    lo, hi = np.full(eps.shape, 0.0), np.full(eps.shape, 0.5)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        stable = _frame_modes(loop, eps, mid, kind).real < 0
        hi = np.where(stable, mid, hi)
        lo = np.where(stable, lo, mid)
    return StabilityMap(zetas, eps, -modes.real / np.abs(modes), 0.5 * (lo + hi))


def _frame_modes(loop: EFTLoop, eps: np.ndarray, zetas: np.ndarray, kind: str) -> np.ndarray:
    """The frame pole of each ``(ε, ζ)`` pair (batched companion eigenvalues)."""
    c_crit = 2 * np.sqrt(loop.stiffness * loop.mass)
    polys = np.array(
        [
            EFTLoop(
                loop.hydraulics, loop.mass, z * c_crit, loop.stiffness, loop.dt,
                loop.delay, loop.alpha, e,
            ).characteristic(kind)
            for e, z in zip(eps, zetas, strict=True)
        ]
    )  # fmt: skip
    roots = batched_roots(polys)
    wn = 2 * np.pi * loop.natural_frequency
    pick = np.argmin(np.abs(roots - 1j * wn), axis=1)
    return roots[np.arange(len(roots)), pick]


def simulated_force_tracking(
    force_command: np.ndarray, applied_force: np.ndarray, dt: float, nperseg: int = 8192
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``F/F_c`` from a run: frequencies (Hz), response, coherence (H1 by Welch).

    The recorded command of sample ``k`` is applied from ``t_k``; the recorded force of
    sample ``k`` is read at ``t_{k+1}`` (DESIGN "Time and the clock"), so the force is
    moved back by one sample to pair both at ``t_k``.
    """
    from hybridlab.identify.frf import estimate_frf

    frf = estimate_frf(force_command[1:], applied_force[:-1], dt, nperseg=nperseg)
    return frf.frequency, frf.response, frf.coherence


def comparison(eft: np.ndarray, table: np.ndarray) -> dict[str, float]:
    """EFT against the shake table, two response histories of one length: correlation,
    peak ratio ``max|x_EFT| / max|x_table|`` and the RMS of the difference normalised by
    the table's RMS."""
    n = min(len(eft), len(table))
    a, b = np.asarray(eft[:n], dtype=float), np.asarray(table[:n], dtype=float)
    return {
        "correlation": float(np.corrcoef(a, b)[0, 1]),
        "peak_ratio": float(np.max(np.abs(a)) / np.max(np.abs(b))),
        "normalised_rms_error": float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2))),
    }


EFT_UNITS = {
    "F_nrms": "%",
    "F_peak_error": "%",
    "F_delay": "ms",
    "F_peak": "kN",
    "x_peak": "mm",
    "v_peak": "m/s",
    "a_peak": "m/s^2",
    "rho": "1",
    "peak_ratio": "1",
    "x_nrms": "%",
}
EFT_DESCRIPTIONS = {
    "F_nrms": "force tracking error 100·rms(F − F_c)/rms(F_c)",
    "F_peak_error": "peak force tracking error 100·max|F − F_c|/max|F_c|",
    "F_delay": "delay of the applied force behind the command (cross correlation)",
    "F_peak": "peak applied force max|F|",
    "x_peak": "peak frame displacement",
    "v_peak": "peak frame velocity",
    "a_peak": "peak frame acceleration",
    "rho": "correlation of the frame displacement with the shake-table twin",
    "peak_ratio": "peak frame displacement over the shake-table twin's",
    "x_nrms": "100·rms(x − x_twin)/rms(x_twin) of the frame displacement",
}
_MAX_DELAY = 0.1
"""Longest force delay searched (s)."""


def eft_criteria(result: Result) -> dict[str, np.ndarray]:
    """Force tracking and peak responses of every batch member (module docstring), in
    :data:`EFT_UNITS`; NaN for a member stopped at once."""
    from hybridlab.analysis.rths import estimate_delay

    achieved = "applied_force" if "applied_force" in result.signals else "effective_force"
    out: dict[str, list[float]] = {
        k: [] for k in ("F_nrms", "F_peak_error", "F_delay", "F_peak", "x_peak", "v_peak")
    }
    out["a_peak"] = []
    for b in range(result.batch):
        fc = result["effective_force_command"][b]
        f = np.concatenate(([0.0], result[achieved][b][:-1]))  # F at t_k (at rest at t_0)
        n = finite_length(fc, f)
        if n < 3:  # stopped at once
            for values in out.values():
                values.append(float("nan"))
            continue
        fc, f = fc[:n], f[:n]
        if not np.any(fc):
            raise DataFileError(f"batch member {b}: the effective force command is zero")
        err = f - fc
        out["F_nrms"].append(100.0 * float(np.sqrt(np.mean(err**2) / np.mean(fc**2))))
        out["F_peak_error"].append(100.0 * float(np.max(np.abs(err)) / np.max(np.abs(fc))))
        lag = max(1, min(n - 2, round(_MAX_DELAY / result.dt)))
        out["F_delay"].append(1e3 * estimate_delay(fc, f, result.dt, lag))
        out["F_peak"].append(1e-3 * float(np.max(np.abs(f))))
        for key, name, scale in (
            ("x_peak", "frame_displacement", 1e3),
            ("v_peak", "frame_velocity", 1.0),
            ("a_peak", "frame_acceleration", 1.0),
        ):
            y = result[name][b]
            out[key].append(scale * float(np.max(np.abs(y[: finite_length(y)]))))
    return {k: np.array(v) for k, v in out.items()}


def eft_twin_criteria(result: Result, twin: Result) -> dict[str, np.ndarray]:
    """:func:`comparison` of the frame displacement of every member with the twin's
    (its member 0 when it has one only): ``rho``, ``peak_ratio``, ``x_nrms`` (%)."""
    if not np.isclose(result.dt, twin.dt, rtol=1e-9):
        raise DataFileError(f"the twin is sampled at {twin.dt} s, the result at {result.dt} s")
    out: dict[str, list[float]] = {"rho": [], "peak_ratio": [], "x_nrms": []}
    for b in range(result.batch):
        x = result["frame_displacement"][b]
        xt = twin["frame_displacement"][min(b, twin.batch - 1)]
        n = min(finite_length(x), finite_length(xt))
        c = comparison(x[:n], xt[:n])
        out["rho"].append(c["correlation"])
        out["peak_ratio"].append(c["peak_ratio"])
        out["x_nrms"].append(100.0 * c["normalised_rms_error"])
    return {k: np.array(v) for k, v in out.items()}


register(
    CriteriaSet(
        name="eft",
        title="Effective force test criteria (003 §4–5)",
        compute=eft_criteria,
        units=EFT_UNITS,
        descriptions=EFT_DESCRIPTIONS,
        methods=("eft", "shake_table_frame"),
        note=(
            "Force tracking of the applied force against the effective force command "
            "(RMS and peak errors, delay), peak frame responses; with the shake-table "
            "twin (--reference) the correlation, peak ratio and NRMS of the displacement."
        ),
        twin=eft_twin_criteria,
    )
)
