"""Damping ratio from a free decay (logarithmic decrement) or from an FRF (half power).

The damping ratio of the loading-system slab, 3.86 % at 0.55 Hz (000 §4.2 Table 4.1), was
obtained by the logarithmic decrement of the free decay recorded after the shaker mass
was stopped following resonant excitation (000 §4.2, Fig. 4.1(c)). For a viscously damped
single-degree-of-freedom oscillator the successive positive peaks of the free decay are
one damped period :math:`T_d` apart and their ratio is constant,

.. math::

    \\delta = \\frac{1}{n}\\ln\\frac{x_i}{x_{i+n}} = \\frac{2\\pi\\zeta}{\\sqrt{1-\\zeta^2}},
    \\qquad \\zeta = \\frac{\\delta}{\\sqrt{4\\pi^2 + \\delta^2}}

(Chopra, *Dynamics of Structures*).
"""

from __future__ import annotations

import numpy as np
import scipy.ndimage as ndi
import scipy.signal as ss
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify.frf import FRF

__all__ = ["half_power_damping", "logarithmic_decrement"]


def _compact(mask: np.ndarray, *values: np.ndarray) -> tuple[np.ndarray, ...]:
    """Move the entries where ``mask`` is True to the front of each row.

    Returns ``(count, valid, v1, v2, ...)`` with ``valid[b, k] = k < count[b]``.
    """
    order = np.argsort(~mask, axis=-1, kind="stable")
    count = mask.sum(axis=-1)
    valid = np.arange(mask.shape[-1])[None, :] < count[:, None]
    out = [np.where(valid, np.take_along_axis(v, order, axis=-1), 0.0) for v in values]
    return (count, valid, *out)


def logarithmic_decrement(
    signal: ArrayLike,
    dt: float,
    n_cycles: int | None = None,
    threshold: float = 0.05,
) -> tuple[np.ndarray, np.ndarray]:
    """Damping ratio and natural frequency from a free-decay record.

    Successive positive peaks :math:`x_0, x_1, \\dots` (one per damped period) are located
    and the logarithmic decrement is formed (000 §4.2; Chopra, *Dynamics of Structures*),

    .. math::

        \\delta = \\frac{1}{n}\\ln\\frac{x_i}{x_{i+n}}, \\qquad
        \\zeta = \\frac{\\delta}{\\sqrt{4\\pi^2+\\delta^2}}, \\qquad
        f_n = \\frac{1}{T_d\\sqrt{1-\\zeta^2}}.

    With ``n_cycles = n`` the decrement is the mean of :math:`\\ln(x_i/x_{i+n})/n` over all
    available ``i``, and :math:`T_d` the mean of :math:`(t_{i+n}-t_i)/n`, both weighted by
    :math:`(x_i^{-2} + x_{i+n}^{-2})^{-1}` (inverse variance under additive noise). With
    ``n_cycles=None`` all peaks are used: :math:`\\delta` and :math:`T_d` are the
    least-squares slopes of :math:`-\\ln x_k` and :math:`t_k` against the peak number
    :math:`k`, weighted by :math:`x_k^2` (the inverse variance of :math:`\\ln x_k` under
    additive noise).

    Peak picking: the dominant frequency is taken from the FFT of the record; the record
    is smoothed by a quadratic Savitzky-Golay filter over about 1/4 of the shortest
    period of the batch (a linear time-invariant filter, so the smoothed decay has the
    same :math:`\\zeta` and :math:`T_d`); a peak is a sample that is the maximum of the
    smoothed record within +-1/4 period, positive, at least ``threshold`` times the largest
    peak of its row and away from the record ends; its time and height are refined by a
    parabola through the three samples about it.

    Parameters
    ----------
    signal
        Free-decay record about zero (any unit: displacement, velocity or acceleration),
        shape ``(N,)`` or ``(B, N)``.
    dt
        Sampling interval (s).
    n_cycles
        Number of cycles ``n`` between the peaks that are compared, or ``None`` for the
        least-squares fit over all peaks.
    threshold
        Smallest peak that is used, as a fraction of the largest peak of the row, in
        (0, 1); excludes the noise-dominated tail of the decay.

    Returns
    -------
    damping_ratio, frequency_hz
        :math:`\\zeta` (dimensionless) and the undamped natural frequency :math:`f_n` (Hz),
        each of shape ``()`` for a 1-D record or ``(B,)``.
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim not in (1, 2) or x.shape[-1] < 16:
        raise ConfigError("signal", x.shape, "a record of shape (N,) or (B, N), N >= 16")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError("dt", dt, "a positive sampling interval (s)")
    if n_cycles is not None and (int(n_cycles) != n_cycles or n_cycles < 1):
        raise ConfigError("n_cycles", n_cycles, "a positive integer or None")
    if not (0.0 < threshold < 1.0):
        raise ConfigError("threshold", threshold, "a fraction in (0, 1)")
    single = x.ndim == 1
    xb = np.atleast_2d(x)
    n = xb.shape[-1]

    # dominant frequency from the zero-padded spectrum
    nfft = 4 * n
    spec = np.abs(np.fft.rfft(xb - xb.mean(axis=-1, keepdims=True), nfft, axis=-1))
    spec[:, 0] = 0.0
    f_dom = np.argmax(spec, axis=-1) / (nfft * dt)
    if np.any(f_dom <= 0.0):
        raise HybridlabError("logarithmic_decrement: no oscillation found in the record")
    period = 1.0 / np.max(f_dom)  # shortest period of the batch (s)
    samples_per_period = period / dt
    if samples_per_period < 8:
        raise HybridlabError(
            f"logarithmic_decrement: {samples_per_period:.1f} samples per period, need >= 8"
        )

    win = int(samples_per_period / 4.0) | 1
    smooth = ss.savgol_filter(xb, win, 2, axis=-1) if win >= 5 else xb
    size = int(samples_per_period / 2.0) | 1
    local_max = ndi.maximum_filter1d(smooth, size=size, axis=-1, mode="nearest")
    idx = np.arange(n)
    edge = max(win, size // 2 + 1)
    inner = (idx >= edge) & (idx < n - edge)
    cand = (smooth == local_max) & (smooth > 0.0) & inner[None, :]
    peak_max = np.max(np.where(cand, smooth, 0.0), axis=-1, keepdims=True)
    cand &= smooth >= threshold * peak_max

    # parabolic refinement about every sample (used only where cand is True)
    left = np.roll(smooth, 1, axis=-1)
    right = np.roll(smooth, -1, axis=-1)
    curv = left - 2.0 * smooth + right
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(curv < 0.0, 0.5 * (left - right) / curv, 0.0)
    off = np.clip(off, -0.5, 0.5)
    height = smooth - 0.25 * (left - right) * off
    t_peak = (idx[None, :] + off) * dt

    count, valid, amp, tk = _compact(cand, height, t_peak)
    need = 2 if n_cycles is None else int(n_cycles) + 1
    if np.any(count < need):
        raise HybridlabError(
            f"logarithmic_decrement: found {int(count.min())} usable peaks, need {need}; "
            "use a longer record, a lower threshold or fewer cycles"
        )
    ln_amp = np.log(np.where(valid, amp, 1.0))
    k = np.arange(amp.shape[-1], dtype=float)[None, :]
    if n_cycles is None:
        wv = np.where(valid, amp, 0.0) ** 2  # var(ln x_k) ~ (sigma / x_k)^2
        s1 = wv.sum(axis=-1)
        sk = (wv * k).sum(axis=-1)
        skk = (wv * k * k).sum(axis=-1)
        den = s1 * skk - sk**2

        def slope(yv: np.ndarray) -> np.ndarray:
            sy = (wv * yv).sum(axis=-1)
            sky = (wv * k * yv).sum(axis=-1)
            return (s1 * sky - sk * sy) / den

        delta = -slope(ln_amp)
        t_d = slope(tk)
    else:
        m = int(n_cycles)
        pair = valid[:, m:]
        a0 = np.where(pair, amp[:, :-m], 1.0)
        a1 = np.where(pair, amp[:, m:], 1.0)
        wp = np.where(pair, 1.0 / (a0**-2 + a1**-2), 0.0)  # 1 / var(ln(x_i / x_{i+n}))
        dl = ln_amp[:, :-m] - ln_amp[:, m:]
        dtk = tk[:, m:] - tk[:, :-m]
        delta = (wp * dl).sum(axis=-1) / (wp.sum(axis=-1) * m)
        t_d = (wp * dtk).sum(axis=-1) / (wp.sum(axis=-1) * m)
    zeta = delta / np.sqrt(4.0 * np.pi**2 + delta**2)
    f_n = 1.0 / (t_d * np.sqrt(1.0 - zeta**2))
    if single:
        return zeta[0], f_n[0]
    return zeta, f_n


def half_power_damping(
    frf: FRF, f_range: tuple[float, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Damping ratio by the half-power (-3 dB) bandwidth of a resonance peak.

    .. math::

        \\zeta = \\frac{f_2 - f_1}{2 f_p}, \\qquad |H(f_1)| = |H(f_2)| = |H(f_p)|/\\sqrt{2}

    (Chopra, *Dynamics of Structures*). The peak :math:`f_p` is the largest
    :math:`|H|` in the band, refined by a parabola through the three bins about it; the
    half-power frequencies are found by linear interpolation of :math:`|H|` between bins.
    The relation is exact for a velocity/force (mobility) FRF of a single-degree-of-freedom
    oscillator (as the slab velocity FRF of 000 §4.2) and correct to first order in
    :math:`\\zeta` for displacement or acceleration FRFs.

    Parameters
    ----------
    frf
        FRF with response of shape ``(F,)`` or ``(B, F)``.
    f_range
        ``(fmin, fmax)`` band that contains the peak and both half-power points (Hz);
        default the whole FRF.

    Returns
    -------
    damping_ratio, peak_frequency_hz
        :math:`\\zeta` (dimensionless) and :math:`f_p` (Hz), shape ``()`` or ``(B,)``.
    """
    f = frf.frequency
    if f_range is None:
        sel = np.ones(f.size, dtype=bool)
    else:
        fmin, fmax = (float(v) for v in f_range)
        if not fmin < fmax:
            raise ConfigError("f_range", f_range, "(fmin, fmax) with fmin < fmax (Hz)")
        sel = (f >= fmin) & (f <= fmax)
    if np.count_nonzero(sel) < 3:
        raise ConfigError("f_range", f_range, "a band containing at least 3 FRF frequencies")
    fs = f[sel]
    mag = np.atleast_2d(np.abs(frf.response))[:, sel]
    nb, nf = mag.shape
    rows = np.arange(nb)
    p = np.argmax(mag, axis=-1)
    # vertex of the parabola through the three bins about the peak (non-uniform spacing)
    pc = np.clip(p, 1, nf - 2)
    xa, xb, xc = fs[pc - 1], fs[pc], fs[pc + 1]
    ya, yb, yc = mag[rows, pc - 1], mag[rows, pc], mag[rows, pc + 1]
    num = (xb - xa) ** 2 * (yb - yc) - (xb - xc) ** 2 * (yb - ya)
    den = (xb - xa) * (yb - yc) - (xb - xc) * (yb - ya)
    with np.errstate(divide="ignore", invalid="ignore"):
        fp = np.where(den != 0.0, xb - 0.5 * num / den, xb)
    fp = np.clip(fp, xa, xc)
    peak = (
        ya * (fp - xb) * (fp - xc) / ((xa - xb) * (xa - xc))
        + yb * (fp - xa) * (fp - xc) / ((xb - xa) * (xb - xc))
        + yc * (fp - xa) * (fp - xb) / ((xc - xa) * (xc - xb))
    )
    thr = np.maximum(peak, mag[rows, p]) / np.sqrt(2.0)
    idx = np.arange(nf)[None, :]
    below = mag < thr[:, None]
    i_left = np.max(np.where(below & (idx < p[:, None]), idx, -1), axis=-1)
    i_right = np.min(np.where(below & (idx > p[:, None]), idx, nf), axis=-1)
    if np.any(i_left < 0) or np.any(i_right >= nf):
        raise HybridlabError(
            "half_power_damping: the half-power points of the peak are outside the band; "
            "widen f_range or use a longer-record FRF"
        )

    def cross(i0: np.ndarray, i1: np.ndarray) -> np.ndarray:
        m0, m1 = mag[rows, i0], mag[rows, i1]
        return fs[i0] + (thr - m0) / (m1 - m0) * (fs[i1] - fs[i0])

    f1 = cross(i_left, i_left + 1)
    f2 = cross(i_right - 1, i_right)
    zeta = (f2 - f1) / (2.0 * fp)
    if frf.response.ndim == 1:
        return zeta[0], fp[0]
    return zeta, fp
