"""The band-pass filter of the IFDL shaker compensation, 000 §4.4.3 Eq. (4.10).

000 §4.4.3 applies a Chebyshev IIR band-pass ``P`` twice in the shaker loop (pre-filter on
the velocity command and post-filter on the command voltage, Fig. 4.20) to remove the
drift below about 0.4 Hz and noise above about 25 Hz, and prints its second-order sections
for a 1000 Hz sampling rate::

    P(z) = g H1(z) H2(z) H3(z)                                   (4.10)

What the printed coefficients are
---------------------------------
The zeros of Eq. (4.10) lie on the unit circle at DC and Nyquist (``H1``), at 70.08 Hz
(``H2``) and at 0.113 Hz (``H3``): the zero pattern of a Chebyshev type II band-pass of
prototype order 3 (six poles). Fitting ``scipy.signal.cheby2`` to the sections gives a
stopband attenuation of 20.000 dB and stopband edges of 0.1303 Hz and 60.968 Hz. Those edges
are exactly the ones for which the response is **-3.0 dB at 0.2 Hz and at 40 Hz** (the two
-3 dB frequencies of the printed filter are 0.19999 Hz and 39.9988 Hz). The band
0.4-25 Hz named in the text is the flat part of the passband: the loss there is at most
0.034 dB at 0.4 Hz and 0.144 dB at 25 Hz. :func:`chebyshev_bandpass` therefore designs

    ``cheby2(3, 20 dB, stopband edges chosen so that |P| = -3.0 dB at 0.2 Hz and 40 Hz)``

and reproduces Eq. (4.10) at 1000 Hz: the overall gain ``g`` to 13 significant digits, the
response to within 0.002 dB and 0.22 deg wherever ``|P| > -60 dB`` (everywhere except at
the two stopband notches) and to 2e-4 in absolute value everywhere.

One misprint: the denominator of ``H3`` is printed as
``1 - 1.999904804722753 z^-1 + 0.999904946672524 z^-2``, which carries one digit ``9`` too
many in both coefficients (15 decimals instead of 14). As printed the section has poles of
radius 0.999952 at 0.0595 Hz and the filter has a +11 dB resonance at 0.06 Hz; with the
extra digit removed (``1.99904804722753``, ``0.99904946672524``) it is the Chebyshev design
above to seven significant digits. :data:`EQ_4_10_SOS` holds the corrected sections and
:data:`EQ_4_10_SOS_AS_PRINTED` the sections exactly as printed.
"""

from __future__ import annotations

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from hybridlab.errors import ConfigError

EQ_4_10_SOS_AS_PRINTED: NDArray[np.float64] = np.array(
    [
        [1.0, -0.000000426277, -1.0000000426277, 1.0, -1.71627179477815, 0.71654433108907],
        [1.0, -1.80922220206838, 1.0000000000001, 1.0, -1.74767323411886, 0.81082040017573],
        [1.0, -1.99999949254145, 0.99999999573721, 1.0, -1.999904804722753, 0.999904946672524],
    ]
)
"""Second-order sections ``[b0, b1, b2, 1, a1, a2]`` of 000 §4.4.3 Eq. (4.10) as printed
(``H1, H2, H3``; fs = 1000 Hz). The ``H3`` denominator is misprinted (see module notes)."""

EQ_4_10_SOS: NDArray[np.float64] = np.array(
    [
        [1.0, -0.000000426277, -1.0000000426277, 1.0, -1.71627179477815, 0.71654433108907],
        [1.0, -1.80922220206838, 1.0000000000001, 1.0, -1.74767323411886, 0.81082040017573],
        [1.0, -1.99999949254145, 0.99999999573721, 1.0, -1.99904804722753, 0.99904946672524],
    ]
)
"""Second-order sections of 000 §4.4.3 Eq. (4.10) (fs = 1000 Hz) with the misprinted ``H3``
denominator corrected to ``1 - 1.99904804722753 z^-1 + 0.99904946672524 z^-2``."""

EQ_4_10_GAIN: float = 0.04675252691119
"""Overall gain ``g`` of 000 §4.4.3 Eq. (4.10) (dimensionless)."""

EQ_4_10_FS: float = 1000.0
"""Sampling frequency (Hz) for which Eq. (4.10) was designed."""


def _check_positive(value: float, key: str, example: str) -> float:
    if not (np.isfinite(value) and value > 0.0):
        raise ConfigError(key, value, f"a positive number such as {example}")
    return float(value)


def _edge_to_stopband_analog(
    w_low: float, w_high: float, order: int, stop_atten_db: float, edge_atten_db: float
) -> tuple[float, float]:
    """Analog stopband edges (rad/s) of a type II band-pass with given attenuation edges.

    The type II low-pass prototype with stopband edge 1 rad/s has
    ``|H(W)|^2 = 1 / (1 + 1 / (eps^2 T_n(1/W)^2))`` with ``eps^2 = 1/(10^(Rs/10) - 1)``;
    ``|H| = -A dB`` at ``W_A = 1 / cosh(arccosh(x) / n)``,
    ``x = 1 / sqrt(eps^2 (10^(A/10) - 1))``. The band-pass transform
    ``W = (w^2 - w0^2) / (w BW)`` with ``w0^2 = w_low w_high`` and
    ``BW = (w_high - w_low) / W_A`` puts the -A dB points at ``w_low`` and ``w_high``; the
    stopband edges are the roots of ``w^2 -/+ BW w - w0^2 = 0``.
    """
    eps2 = 1.0 / (10.0 ** (stop_atten_db / 10.0) - 1.0)
    x = 1.0 / np.sqrt(eps2 * (10.0 ** (edge_atten_db / 10.0) - 1.0))
    w_a = 1.0 / np.cosh(np.arccosh(x) / order)
    w0_sq = w_low * w_high
    bw = (w_high - w_low) / w_a
    ws_high = 0.5 * (bw + np.sqrt(bw * bw + 4.0 * w0_sq))
    return float(w0_sq / ws_high), float(ws_high)


def _validate_design(
    f_low: float, f_high: float, order: int, stop_atten_db: float, edge_atten_db: float
) -> None:
    _check_positive(f_low, "f_low", "0.2 (Hz)")
    _check_positive(f_high, "f_high", "40 (Hz)")
    if not f_high > f_low:
        raise ConfigError("f_high", f_high, f"a frequency above f_low = {f_low} Hz")
    if int(order) != order or order < 1:
        raise ConfigError("order", order, "a positive integer (prototype order) such as 3")
    _check_positive(stop_atten_db, "stop_atten_db", "20 (dB)")
    _check_positive(edge_atten_db, "edge_atten_db", "3.0 (dB)")
    if not edge_atten_db < stop_atten_db:
        raise ConfigError(
            "edge_atten_db", edge_atten_db, f"less than stop_atten_db = {stop_atten_db} dB"
        )


def chebyshev_bandpass(
    fs: float,
    f_low: float = 0.2,
    f_high: float = 40.0,
    order: int = 3,
    stop_atten_db: float = 20.0,
    edge_atten_db: float = 3.0,
) -> tuple[NDArray[np.float64], float]:
    """Chebyshev type II band-pass of 000 §4.4.3 Eq. (4.10) for any sampling frequency.

    ``scipy.signal.cheby2(order, stop_atten_db, [f_s1, f_s2], "bandpass", fs=fs)`` with the
    stopband edges ``f_s1, f_s2`` placed so that the response is ``-edge_atten_db`` at
    ``f_low`` and ``f_high`` (bilinear transform with pre-warping, so the edges hold at
    every ``fs``). The defaults reproduce Eq. (4.10) at ``fs = 1000 Hz``; the band
    0.4-25 Hz quoted in 000 §4.4.3 then lies within 0.15 dB of unity gain.

    Parameters
    ----------
    fs
        Sampling frequency (Hz); ``f_high`` must lie below ``fs / 2``.
    f_low, f_high
        Frequencies (Hz) at which the gain is ``-edge_atten_db``.
    order
        Order of the low-pass prototype (the band-pass has ``2 * order`` poles).
    stop_atten_db
        Minimum stopband attenuation (dB).
    edge_atten_db
        Attenuation at ``f_low`` and ``f_high`` (dB).

    Returns
    -------
    sos : numpy.ndarray
        ``(order, 6)`` sections ``[1, b1, b2, 1, a1, a2]`` (numerators normalised to a
        leading 1, as printed in Eq. (4.10)).
    gain : float
        Overall gain ``g`` (dimensionless); the filter is ``g * prod_k H_k(z)``.
    """
    fs = _check_positive(fs, "fs", "1000 (Hz)")
    _validate_design(f_low, f_high, order, stop_atten_db, edge_atten_db)
    if not f_high < 0.5 * fs:
        raise ConfigError("f_high", f_high, f"a frequency below the Nyquist frequency {fs / 2} Hz")
    w_low, w_high = 2.0 * fs * np.tan(np.pi * np.array([f_low, f_high]) / fs)
    ws_low, ws_high = _edge_to_stopband_analog(w_low, w_high, order, stop_atten_db, edge_atten_db)
    f_stop = fs / np.pi * np.arctan(np.array([ws_low, ws_high]) / (2.0 * fs))
    sos = scipy.signal.cheby2(
        int(order), stop_atten_db, f_stop, btype="bandpass", fs=fs, output="sos"
    )
    b0 = sos[:, 0].copy()
    if np.any(b0 == 0.0):
        raise ConfigError("order", order, "a design whose sections have b0 != 0")
    sos[:, :3] /= b0[:, None]
    return sos, float(np.prod(b0))


def chebyshev_bandpass_analog(
    f_low: float = 0.2,
    f_high: float = 40.0,
    order: int = 3,
    stop_atten_db: float = 20.0,
    edge_atten_db: float = 3.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Continuous counterpart ``P(s)`` of :func:`chebyshev_bandpass` (000 Eq. (4.8)-(4.9)).

    Analog type II band-pass with ``|P(j 2 pi f)| = -edge_atten_db`` at ``f_low`` and
    ``f_high`` (no frequency warping).

    Returns
    -------
    b, a : numpy.ndarray
        Numerator and denominator in descending powers of ``s`` (s in rad/s).
    """
    _validate_design(f_low, f_high, order, stop_atten_db, edge_atten_db)
    w_low, w_high = 2.0 * np.pi * f_low, 2.0 * np.pi * f_high
    ws = _edge_to_stopband_analog(w_low, w_high, order, stop_atten_db, edge_atten_db)
    b, a = scipy.signal.cheby2(
        int(order), stop_atten_db, ws, btype="bandpass", analog=True, output="ba"
    )
    return np.asarray(b, dtype=float), np.asarray(a, dtype=float)
