"""Time delay between a command and a measured signal.

The shaker of the loading system shows "linear but relatively large phase lag"
(000 §4.4.1, Fig. 4.19), and the delay in force transmission governs the accuracy of the
hybrid test (000 §3.7). Two estimates are provided: the lag of the cross-correlation peak
in the time domain and the phase delay :math:`-\\angle H(f) / (2\\pi f)` of an FRF.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify.frf import FRF

__all__ = ["estimate_delay", "phase_delay"]


def estimate_delay(
    command: ArrayLike, measured: ArrayLike, dt: float, max_lag: float
) -> np.ndarray:
    """Delay of ``measured`` behind ``command`` from the cross-correlation peak.

    .. math::

        R_{cm}[k] = \\sum_n c[n]\\, m[n+k], \\qquad
        \\hat k = \\arg\\max_{|k| \\le K} R_{cm}[k], \\qquad
        \\tau = \\left(\\hat k + \\frac{R[\\hat k-1] - R[\\hat k+1]}
        {2 (R[\\hat k-1] - 2R[\\hat k] + R[\\hat k+1])}\\right) dt,

    i.e. the peak lag refined by the vertex of the parabola through the three correlation
    values about it. Both records have their mean removed; the correlation is computed by
    zero-padded FFT (linear, not circular). The peak of :math:`R` itself (not of
    :math:`|R|`) is taken, so a sign-inverting path must be inverted by the caller.

    ``max_lag`` must cover the delay: a peak at the search limit is reported as an error,
    but a window that misses the main lobe altogether can return a side lobe of the
    correlation. The parabolic refinement is accurate (about 0.01 sample) when the signal
    band is well below the Nyquist frequency, as for the 0.5-20 Hz commands of 000 §4.4.1
    at 1 kHz; for white noise the correlation peak is a sinc and the refinement is biased
    by up to about 0.1-0.2 sample.

    Parameters
    ----------
    command, measured
        Records sampled at ``dt``, shape ``(N,)`` or ``(B, N)`` (any unit each).
    dt
        Sampling interval (s).
    max_lag
        Largest delay searched, in either direction (s); at least ``2 dt``.

    Returns
    -------
    numpy.ndarray
        Delay :math:`\\tau` (s), positive when ``measured`` lags ``command``; shape ``()``
        for 1-D records or ``(B,)``.
    """
    c = np.asarray(command, dtype=float)
    m = np.asarray(measured, dtype=float)
    if c.ndim not in (1, 2) or c.shape != m.shape:
        raise ConfigError("measured", m.shape, f"the shape of command {c.shape}, (N,) or (B, N)")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError("dt", dt, "a positive sampling interval (s)")
    n = c.shape[-1]
    lag = int(np.ceil(max_lag / dt - 1e-9)) if np.isfinite(max_lag) else -1
    if lag < 2 or lag > n - 2:
        raise ConfigError("max_lag", max_lag, f"a lag between {2 * dt:g} and {(n - 2) * dt:g} s")
    cb = np.atleast_2d(c)
    mb = np.atleast_2d(m)
    cb = cb - cb.mean(axis=-1, keepdims=True)
    mb = mb - mb.mean(axis=-1, keepdims=True)
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    r = np.fft.irfft(np.conj(np.fft.rfft(cb, nfft)) * np.fft.rfft(mb, nfft), nfft)
    lags = np.arange(-lag, lag + 1)
    rw = r[:, lags % nfft]  # (B, 2*lag+1), index j <-> lag lags[j]
    j = np.argmax(rw, axis=-1)
    if np.any(j == 0) or np.any(j == rw.shape[-1] - 1):
        raise HybridlabError(
            f"estimate_delay: the correlation peak is at the search limit +-{max_lag:g} s; "
            "increase max_lag"
        )
    rows = np.arange(rw.shape[0])
    r0, r1, r2 = rw[rows, j - 1], rw[rows, j], rw[rows, j + 1]
    curv = r0 - 2.0 * r1 + r2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(curv < 0.0, 0.5 * (r0 - r2) / curv, 0.0)
    tau = (lags[j] + np.clip(off, -0.5, 0.5)) * dt
    return tau[0] if c.ndim == 1 else tau


def phase_delay(frf: FRF, f_hz: ArrayLike) -> np.ndarray:
    """Phase delay :math:`\\tau_p(f) = -\\angle H(f) / (2\\pi f)` of an FRF.

    :math:`\\angle H` is the unwrapped phase of :meth:`FRF.phase_at` (anchored at the first
    well-measured bin). A pure delay :math:`e^{-j 2\\pi f \\tau}` gives
    :math:`\\tau_p = \\tau` at every frequency. A sign-inverting path (negative static gain,
    as 000 §4.4.1 Eq. (4.7), :math:`H(0) = -14.8`) adds :math:`\\pm\\pi` to the phase; pass
    ``-H`` in that case.

    Parameters
    ----------
    frf
        FRF, response ``(F,)`` or ``(B, F)``.
    f_hz
        Frequencies (Hz), positive and within the FRF range, any shape.

    Returns
    -------
    numpy.ndarray
        Phase delay (s), shape of ``f_hz`` (with the leading ``B`` for a batch FRF).
    """
    q = np.asarray(f_hz, dtype=float)
    if np.any(~(q > 0.0)):
        raise ConfigError("f_hz", f_hz, "positive frequencies (Hz)")
    return -frf.phase_at(q) / (2.0 * np.pi * q)
