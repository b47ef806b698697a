"""Frequency-response function (FRF) estimation by Welch-averaged spectra.

The slab of the loading system and the shaker are identified from white-noise tests:
the slab by the out/in ratio of a band-limited (DC-10 Hz) velocity-controlled test
(000 §4.2, Fig. 4.1), the shaker by a 0.5-20 Hz band-limited white-noise velocity command
(000 §4.4.1, Fig. 4.19). The estimators here are the standard ones,

.. math::

    H_1(f) = \\frac{G_{xy}(f)}{G_{xx}(f)}, \\qquad
    H_2(f) = \\frac{G_{yy}(f)}{G_{yx}(f)}, \\qquad
    \\gamma^2(f) = \\frac{|G_{xy}(f)|^2}{G_{xx}(f)\\,G_{yy}(f)},

with :math:`G_{xy} = E[X^* Y]` the Welch-averaged cross spectrum (Bendat & Piersol,
*Random Data*). :math:`H_1` is unbiased by noise on the output and biased low by
noise on the input; :math:`H_2` is unbiased by input noise and biased high by output
noise; always :math:`|H_1| = \\gamma^2 |H_2|`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.signal as ss
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError

__all__ = ["FRF", "estimate_frf"]


def _anchored_unwrap(phase: np.ndarray, coherence: np.ndarray) -> np.ndarray:
    """Unwrap ``phase`` (rad) along the last axis, anchored at a well-measured bin.

    The phase is unwrapped with :func:`numpy.unwrap` and then shifted by a whole number of
    turns so that at the anchor bin -- the lowest-frequency bin whose coherence is at least
    0.5, or the first bin if there is none -- it equals its principal value in (-pi, pi].
    This keeps a noisy bin below the excitation band from adding a spurious 2 pi offset.
    """
    unwrapped = np.unwrap(phase, axis=-1)
    good = coherence >= 0.5
    anchor = np.where(good.any(axis=-1), np.argmax(good, axis=-1), 0)
    at_anchor_unwrapped = np.take_along_axis(unwrapped, anchor[..., None], axis=-1)
    at_anchor_principal = np.take_along_axis(phase, anchor[..., None], axis=-1)
    turns = np.round((at_anchor_unwrapped - at_anchor_principal) / (2.0 * np.pi))
    return unwrapped - 2.0 * np.pi * turns


@dataclass(frozen=True, eq=False, init=False)
class FRF:
    """A measured or computed frequency-response function.

    Parameters
    ----------
    frequency
        Frequencies, shape ``(F,)``, strictly increasing (Hz).
    response
        Complex response :math:`H(f)`, shape ``(F,)`` or ``(B, F)`` (output unit per input
        unit, e.g. (m/s)/V).
    coherence
        Ordinary coherence :math:`\\gamma^2(f)` in [0, 1], same shape as ``response``
        (dimensionless). ``None`` means an exact (computed) FRF and is stored as ones.
    """

    frequency: np.ndarray
    response: np.ndarray
    coherence: np.ndarray

    def __init__(
        self, frequency: ArrayLike, response: ArrayLike, coherence: ArrayLike | None = None
    ) -> None:
        freq = np.asarray(frequency, dtype=float)
        resp = np.asarray(response, dtype=complex)
        if freq.ndim != 1 or freq.size < 2:
            raise ConfigError("frf.frequency", freq.shape, "a 1-D array of at least 2 (Hz)")
        if np.any(np.diff(freq) <= 0.0) or not np.all(np.isfinite(freq)):
            raise ConfigError(
                "frf.frequency", "non-increasing values", "strictly increasing finite (Hz)"
            )
        if resp.ndim not in (1, 2) or resp.shape[-1] != freq.size:
            raise ConfigError(
                "frf.response", resp.shape, f"shape ({freq.size},) or (B, {freq.size})"
            )
        if coherence is None:
            coh = np.ones(resp.shape)
        else:
            coh = np.asarray(coherence, dtype=float)
            if coh.shape != resp.shape:
                raise ConfigError("frf.coherence", coh.shape, f"the shape {resp.shape}")
        object.__setattr__(self, "frequency", freq)
        object.__setattr__(self, "response", resp)
        object.__setattr__(self, "coherence", coh)

    def magnitude_db(self) -> np.ndarray:
        """Magnitude :math:`20 \\log_{10}|H(f)|` (dB), same shape as ``response``."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self.response))

    def phase_rad(self) -> np.ndarray:
        """Unwrapped phase :math:`\\angle H(f)` along frequency (rad).

        Unwrapped with :func:`numpy.unwrap` and shifted by whole turns so that the phase at
        the lowest-frequency bin with coherence >= 0.5 lies in (-pi, pi].
        """
        return _anchored_unwrap(np.angle(self.response), self.coherence)

    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase :math:`\\angle H(f)` (degrees); see :meth:`phase_rad`."""
        return np.degrees(self.phase_rad())

    def _interp(self, frequencies: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Magnitude and unwrapped phase (rad) interpolated linearly at ``frequencies``."""
        q = np.asarray(frequencies, dtype=float)
        f = self.frequency
        if np.any(~np.isfinite(q)) or np.any(q < f[0]) or np.any(q > f[-1]):
            raise ConfigError(
                "frequencies", q, f"values within the FRF range [{f[0]:g}, {f[-1]:g}] Hz"
            )
        qi = q.ravel()
        idx = np.clip(np.searchsorted(f, qi, side="right") - 1, 0, f.size - 2)
        t = (qi - f[idx]) / (f[idx + 1] - f[idx])
        mag = np.abs(self.response)
        ph = self.phase_rad()
        m = mag[..., idx] * (1.0 - t) + mag[..., idx + 1] * t
        p = ph[..., idx] * (1.0 - t) + ph[..., idx + 1] * t
        shape = self.response.shape[:-1] + q.shape
        return m.reshape(shape), p.reshape(shape)

    def at(self, frequencies: ArrayLike) -> np.ndarray:
        """Response at arbitrary frequencies by interpolation.

        Magnitude and unwrapped phase (:meth:`phase_rad`) are interpolated linearly in
        frequency and recombined, :math:`H = |H| e^{j\\angle H}`; this follows resonances
        and delays better than interpolating real and imaginary parts.

        Parameters
        ----------
        frequencies
            Query frequencies (Hz), any shape, inside ``[frequency[0], frequency[-1]]``.

        Returns
        -------
        numpy.ndarray
            Complex response, shape ``q.shape`` for a 1-D FRF or ``(B,) + q.shape``.
        """
        m, p = self._interp(frequencies)
        return m * np.exp(1j * p)

    def phase_at(self, frequencies: ArrayLike) -> np.ndarray:
        """Unwrapped phase (rad) interpolated at ``frequencies`` (Hz); shapes as :meth:`at`."""
        return self._interp(frequencies)[1]


def estimate_frf(
    x: ArrayLike,
    y: ArrayLike,
    dt: float,
    nperseg: int | None = None,
    window: str = "hann",
    overlap: float = 0.5,
    estimator: Literal["H1", "H2"] = "H1",
) -> FRF:
    """Estimate the FRF from input ``x`` to output ``y`` by Welch averaging.

    .. math::

        H_1 = G_{xy}/G_{xx}, \\quad H_2 = G_{yy}/G_{yx}, \\quad
        \\gamma^2 = |G_{xy}|^2/(G_{xx} G_{yy})

    (Bendat & Piersol, *Random Data*), used for the white-noise tests of
    000 §4.2 (slab) and 000 §4.4.1 (shaker, Fig. 4.19). Spectra are computed with
    :func:`scipy.signal.csd` / :func:`scipy.signal.welch` (segment mean removed). The DC
    bin is dropped: after the mean is removed it carries no information.

    Parameters
    ----------
    x, y
        Input and output records sampled at ``dt``, shape ``(N,)`` or ``(B, N)`` (any unit;
        the FRF has unit ``y``/``x``). ``x`` and ``y`` must broadcast to one shape.
    dt
        Sampling interval (s).
    nperseg
        Samples per Welch segment; default ``min(N, 1024)``. Frequency resolution is
        ``1/(nperseg*dt)`` (Hz).
    window
        Window name accepted by :func:`scipy.signal.get_window`.
    overlap
        Segment overlap as a fraction of ``nperseg`` in [0, 1).
    estimator
        ``"H1"`` (noise on the output) or ``"H2"`` (noise on the input).

    Returns
    -------
    FRF
        Frequencies (Hz) ``(F,)`` with ``F = nperseg//2``, response and coherence ``(F,)``
        for 1-D input or ``(B, F)`` for batch input.
    """
    xa = np.asarray(x, dtype=float)
    ya = np.asarray(y, dtype=float)
    try:
        xa, ya = np.broadcast_arrays(xa, ya)
    except ValueError:
        raise ConfigError("y", ya.shape, f"a shape that broadcasts with x {xa.shape}") from None
    if xa.ndim not in (1, 2):
        raise ConfigError("x", xa.shape, "a record of shape (N,) or (B, N)")
    n = xa.shape[-1]
    if not (np.isfinite(dt) and dt > 0.0):
        raise ConfigError("dt", dt, "a positive sampling interval (s)")
    if nperseg is None:
        nperseg = min(n, 1024)
    if int(nperseg) != nperseg or not (8 <= nperseg <= n):
        raise ConfigError("nperseg", nperseg, f"an integer between 8 and the record length {n}")
    nperseg = int(nperseg)
    if not (0.0 <= overlap < 1.0):
        raise ConfigError("overlap", overlap, "a fraction in [0, 1)")
    if estimator not in ("H1", "H2"):
        raise ConfigError("estimator", estimator, "'H1' or 'H2'")
    noverlap = round(overlap * nperseg)
    fs = 1.0 / dt
    kw = {"fs": fs, "window": window, "nperseg": nperseg, "noverlap": noverlap, "axis": -1}
    f, gxy = ss.csd(xa, ya, **kw)
    _, gxx = ss.welch(xa, **kw)
    _, gyy = ss.welch(ya, **kw)
    keep = f > 0.0
    f, gxy, gxx, gyy = f[keep], gxy[..., keep], gxx[..., keep], gyy[..., keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        if estimator == "H1":
            h = gxy / gxx
        else:
            h = gyy / np.conj(gxy)  # G_yx = conj(G_xy)
        coh = np.clip(np.abs(gxy) ** 2 / (gxx * gyy), 0.0, 1.0)
    coh = np.nan_to_num(coh, nan=0.0)
    return FRF(frequency=f, response=h, coherence=coh)
