"""The frequency-response (FRF) figure of a run: a Bode plot of an estimate, ``hybridlab frf``.

:func:`plot_bode` draws a frequency-response estimate (:func:`hybridlab.identify.estimate_frf`,
Welch-averaged ``H_1``) over the excited band (:func:`excited_band`, or a band given by the
user) with the phase unwrapped in that band, the points of low coherence greyed out, and
optionally a fitted model (:func:`hybridlab.identify.fit_transfer_function`) and the analytic
loop (:func:`analytic_overlay`). The estimation itself stays in :mod:`hybridlab.identify.frf`,
below the layers that use it (``docs/decisions.md``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import scipy.signal as ss
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError
from hybridlab.identify import FRF, FittedTF
from hybridlab.report.figures import _DPI, _GREY, _finite_length, _legend, _plain_log_ticks
from hybridlab.units import parse_quantity


def ratio_unit(output_unit: str, input_unit: str) -> str:
    """Unit of ``output / input``: ``"(m/s)/(m/s)"``, ``"(m/s)/V"``; ``""`` if both unknown."""
    if not output_unit and not input_unit:
        return ""

    def wrap(unit: str) -> str:
        if not unit:
            return "1"
        return f"({unit})" if any(c in unit for c in "/*· ") else unit

    return f"{wrap(output_unit)}/{wrap(input_unit)}"


def parse_band(text: str) -> tuple[float, float]:
    """``"LOW,HIGH"`` (Hz) as ``(low, high)`` with ``0 < low < high``."""
    try:
        low, high = (float(v) for v in text.split(","))
    except ValueError:
        raise HybridlabError(f"--band {text!r}: expected LOW,HIGH in Hz, e.g. 0.2,6") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low < high):
        raise HybridlabError(f"--band {text!r}: expected frequencies 0 < LOW < HIGH in Hz")
    return low, high


def excited_band(
    x: np.ndarray, dt: float, drop_db: float = 20.0, nperseg: int | None = None
) -> tuple[float, float]:
    """The band (Hz) where the input's PSD is within ``drop_db`` of its peak.

    The PSD is the Welch estimate (:func:`scipy.signal.welch`, Hann, half overlap) of the
    finite leading part of ``x``, with segments of ``nperseg`` samples (default a quarter
    of the record, at least 256), without its DC bin; the band runs from the lowest to the
    highest bin at or above ``peak − drop_db``.
    """
    x = np.asarray(x, dtype=float)
    x = x[: _finite_length(x)]
    if x.size < 8:
        raise DataFileError("excited band: the input has fewer than 8 finite samples")
    if nperseg is None:
        nperseg = max(min(x.size, 256), x.size // 4)
    f, p = ss.welch(x, fs=1.0 / dt, nperseg=min(int(nperseg), x.size))
    f, p = f[1:], p[1:]
    if not np.any(p > 0.0):
        raise DataFileError("excited band: the input has no power")
    keep = np.flatnonzero(p >= p.max() * 10.0 ** (-drop_db / 10.0))
    return float(f[keep[0]]), float(f[keep[-1]])


@dataclass(frozen=True)
class Overlay:
    """A model response drawn over a Bode estimate: a legend label and ``H(f_hz)``."""

    label: str
    response: Callable[[np.ndarray], np.ndarray]


_GAIN_NAMES = ("kg1", "kg2", "kp", "ki", "kd", "kdi")
_LOOP_OUTPUTS = ("shaker_relative_velocity", "measured_shaker_relative_velocity")


def analytic_overlay(
    result: Result, input_name: str, output_name: str, b: int = 0
) -> Overlay | None:
    """The analytic ``H_io`` of a closed-loop shaker characterisation, or ``None``.

    For ``shaker_velocity_command`` → ``shaker_relative_velocity`` (or its measured
    signal) of a ``shaker_characterisation`` run in closed loop:
    :func:`hybridlab.analysis.shaker_loop_response.closed_loop_response` with the gains
    and pre-filter of the resolved ``[controller]`` table (member ``b`` of batched gains)
    at the loop's ``[run] dt``. ``None`` for any other result or signal pair.
    """
    from hybridlab.analysis.shaker_loop_response import closed_loop_response
    from hybridlab.control.filters import EQ_4_10_GAIN, EQ_4_10_SOS
    from hybridlab.control.pid import PIDGains

    if result.method != "shaker_characterisation" or result.attributes.get("loop") == "open":
        return None
    if input_name != "shaker_velocity_command" or output_name not in _LOOP_OUTPUTS:
        return None
    try:
        config = tomllib.loads(result.config)
        table = config["controller"]
        values = {}
        for name in _GAIN_NAMES:
            value = table[name]
            if isinstance(value, list):
                value = value[b] if b < len(value) else value[0]
            values[name] = float(value)
        gains = PIDGains(**values)
        dt = parse_quantity(config.get("run", {}).get("dt", f"{result.dt} s"), "time")
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError, HybridlabError):
        return None
    prefilter = (EQ_4_10_SOS, EQ_4_10_GAIN) if table.get("prefilter") == "eq_4_10" else None
    preset = table.get("gains", "")
    which = f"{preset} gains" if preset and preset != "custom" else "[controller] gains"

    def response(f_hz: np.ndarray) -> np.ndarray:
        return np.asarray(closed_loop_response(f_hz, gains, dt, prefilter))

    return Overlay(f"analytic H_io, {which}", response)


def _band_phase(f: np.ndarray, h: np.ndarray, inside: np.ndarray, good: np.ndarray) -> np.ndarray:
    """Phase (rad) unwrapped within the band, its first point in (−π, π].

    The well-coherent in-band points are unwrapped and shifted so that the first of them
    lies in (−π, π]; every other in-band point takes the branch nearest to that curve;
    outside the band the phase is unwrapped outwards from the band's edges.
    """
    wrapped = np.angle(h)
    phase = wrapped.copy()
    if not np.any(inside):
        return np.unwrap(wrapped)
    ref = np.flatnonzero(inside & good)
    if ref.size == 0:
        ref = np.flatnonzero(inside)
    curve = np.unwrap(wrapped[ref])
    curve -= 2.0 * np.pi * np.round(curve[0] / (2.0 * np.pi))
    idx = np.flatnonzero(inside)
    near = np.interp(f[idx], f[ref], curve)
    phase[idx] = wrapped[idx] + 2.0 * np.pi * np.round((near - wrapped[idx]) / (2.0 * np.pi))
    first, last = idx[0], idx[-1]
    if last + 1 < f.size:
        phase[last:] = np.unwrap(np.concatenate(([phase[last]], wrapped[last + 1 :])))
    if first > 0:
        below = np.unwrap(np.concatenate(([phase[first]], wrapped[first - 1 :: -1])))
        phase[: first + 1] = below[::-1]
    return phase


def _aligned_phase(h: np.ndarray, f: np.ndarray, f_ref: float, p_ref: float) -> np.ndarray:
    """Unwrapped phase (rad) of a model, shifted whole turns to be nearest ``p_ref`` at
    ``f_ref``."""
    phase = np.unwrap(np.angle(h))
    at = float(np.interp(f_ref, f, phase))
    return phase + 2.0 * np.pi * np.round((p_ref - at) / (2.0 * np.pi))


def _limits(values: Sequence[np.ndarray], pad: float, min_span: float) -> tuple[float, float]:
    data = np.concatenate([np.ravel(v) for v in values]) if values else np.array([])
    data = data[np.isfinite(data)]
    if data.size == 0:
        return -1.0, 1.0
    lo, hi = float(data.min()), float(data.max())
    if hi - lo < min_span:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
    span = hi - lo
    return lo - pad * span, hi + pad * span


def plot_bode(
    frf: FRF,
    path: Path | None,
    input_name: str,
    output_name: str,
    fit: FittedTF | None = None,
    *,
    input_unit: str = "",
    output_unit: str = "",
    band: tuple[float, float] | None = None,
    band_source: str = "",
    min_coherence: float = 0.8,
    analytic: Overlay | None = None,
) -> Figure:
    """Bode figure (gain in dB, phase in degrees, coherence) of an estimated FRF.

    Parameters
    ----------
    frf
        The estimate (row 0 of a batch).
    path
        PNG to write; ``None`` writes nothing.
    input_name, output_name
        Signal names; the title is ``"output / input (unit)"``.
    fit
        A fitted model, drawn dashed over the band.
    input_unit, output_unit
        SI units of the signals (gain in dB of their ratio).
    band
        ``(low, high)`` (Hz) the axes show and the phase is unwrapped in; default the
        whole estimate. Use :func:`excited_band` for the band the input excites.
    band_source
        How the band was found, for the subtitle.
    min_coherence
        Points of lower coherence are drawn light grey and not joined.
    analytic
        A model (e.g. :func:`analytic_overlay`) drawn over the band.

    Returns
    -------
    matplotlib.figure.Figure
        Axes 0 gain, 1 phase, 2 coherence. The estimate's lines are labelled
        ``"estimate (H1) …"`` (NaN at the greyed points) and ``"coherence < …"`` (the
        greyed points alone).
    """
    f = np.asarray(frf.frequency, dtype=float)
    h = np.atleast_2d(frf.response)[0]
    coh = np.atleast_2d(frf.coherence)[0]
    lo, hi = (float(f[0]), float(f[-1])) if band is None else (float(band[0]), float(band[1]))
    if not lo < hi:
        raise HybridlabError(f"band {lo:g} to {hi:g} Hz: expected low < high")
    inside = (f >= lo) & (f <= hi)
    if not np.any(inside):
        raise HybridlabError(
            f"band {lo:.3g} to {hi:.3g} Hz: the estimate has no frequency there "
            f"(it covers {f[0]:.3g} to {f[-1]:.3g} Hz)"
        )
    if hi / lo < 1.5:  # a narrow band (a sine): show some of its neighbourhood
        centre = np.sqrt(lo * hi)
        x_lo, x_hi = centre / 1.3, centre * 1.3
    else:
        x_lo, x_hi = lo / 1.05, hi * 1.05
    visible = (f >= x_lo) & (f <= x_hi)
    good = coh >= min_coherence
    with np.errstate(divide="ignore"):
        gain = 20.0 * np.log10(np.abs(h))
    phase = np.degrees(_band_phase(f, h, inside, good))
    ratio = ratio_unit(output_unit, input_unit)

    fig, axes = plt.subplots(
        3,
        1,
        figsize=(11, 8.5),
        sharex=True,
        layout="constrained",
        gridspec_kw={"height_ratios": [1.0, 1.0, 0.55]},
    )
    ax_g, ax_p, ax_c = axes
    label = f"estimate (H1), coherence ≥ {min_coherence:g}"
    grey_label = f"coherence < {min_coherence:g} (not reliable)"
    for ax, y in ((ax_g, gain), (ax_p, phase), (ax_c, coh)):
        ax.semilogx(f, np.where(good, y, np.nan), "-o", color="C0", lw=1.2, ms=2.5, label=label)
        ax.semilogx(
            f,
            np.where(good, np.nan, y),
            ls="none",
            marker="o",
            ms=3.0,
            color=_GREY,
            label=grey_label,
        )
    gain_values = [gain[visible & good]] if np.any(visible & good) else [gain[visible]]
    phase_values = [phase[visible & good]] if np.any(visible & good) else [phase[visible]]
    fd = np.geomspace(x_lo, x_hi, 400)
    ref = np.flatnonzero(inside & good)
    i_ref = int(ref[0] if ref.size else np.flatnonzero(inside)[0])
    reliable = f[visible & good] if np.any(visible & good) else f[visible]
    span = (fd >= reliable.min()) & (fd <= reliable.max()) if reliable.size else fd > 0.0
    models = []
    if analytic is not None:
        models.append((analytic.label, analytic.response(fd), "-", "C3"))
    if fit is not None:
        n_num, n_den = np.shape(fit.num)[-1] - 1, np.shape(fit.den)[-1] - 1
        models.append((f"fitted {n_num}/{n_den}", np.atleast_2d(fit.response(fd))[0], "--", "C1"))
    for name, hm, style, colour in models:
        with np.errstate(divide="ignore"):
            gm = 20.0 * np.log10(np.abs(hm))
        pm = np.degrees(_aligned_phase(hm, fd, f[i_ref], np.radians(phase[i_ref])))
        ax_g.semilogx(fd, gm, style, color=colour, lw=1.4, label=name)
        ax_p.semilogx(fd, pm, style, color=colour, lw=1.4, label=name)
        gain_values.append(gm[span])  # the axes follow the reliable part of the estimate
        phase_values.append(pm[span])
    ax_g.set_ylim(*_limits(gain_values, 0.12, 3.0))
    p_lo, p_hi = _limits(phase_values, 0.04, 30.0)
    ax_p.set_ylim(15.0 * np.floor(p_lo / 15.0), 15.0 * np.ceil(p_hi / 15.0))
    ax_p.yaxis.set_major_locator(MultipleLocator(45.0 if p_hi - p_lo <= 300.0 else 90.0))
    ax_c.axhline(min_coherence, color="0.3", ls="--", lw=0.8, label=f"threshold {min_coherence:g}")
    ax_c.set_ylim(0.0, 1.05)
    ax_c.set_xlim(x_lo, x_hi)
    _plain_log_ticks(ax_c)
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    ax_g.set_ylabel(f"gain [dB of {ratio}]" if ratio else "gain [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_c.set_ylabel("coherence [–]")
    ax_c.set_xlabel("frequency [Hz]")
    _legend(ax_g)
    _legend(ax_c)
    how = f": {band_source}" if band_source else ""
    ax_g.set_title(
        f"band {lo:.3g}–{hi:.3g} Hz{how} · grey: coherence < {min_coherence:g}", fontsize=9
    )
    fig.suptitle(f"{output_name} / {input_name}" + (f" ({ratio})" if ratio else ""))
    if path is not None:
        fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return fig
