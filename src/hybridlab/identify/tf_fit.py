"""Continuous-time rational transfer-function fit to a measured FRF.

The shaker of the loading system is described by a 4/4 continuous transfer function
fitted to its measured FRF (000 §4.4.1 Eq. (4.7)):

.. math::

    H(s) = \\frac{-4.5632 s^4 + 551.58 s^3 - 53913 s^2 + 2.5695\\times 10^6 s
    - 5.7146\\times 10^7}{s^4 + 56.674 s^3 + 5578.1 s^2 + 1.2798\\times 10^5 s
    + 3.8598\\times 10^6}.

The fit here is the classical chain: Levy's linearised least squares
(E. C. Levy, IRE Trans. Autom. Control AC-4, 1959), refined by Sanathanan-Koerner
iterations (IEEE Trans. Autom. Control AC-8, 1963), optionally followed by a nonlinear
least-squares polish of the complex-logarithm error (log magnitude and phase).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize as so
import scipy.sparse as sp
from numpy.typing import ArrayLike

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify.frf import FRF

__all__ = ["FittedTF", "fit_transfer_function", "poles_match"]


def _polyval_desc(coeffs: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate polynomials with descending coefficients ``(..., k+1)`` at ``s`` ``(F,)``."""
    out = np.zeros(coeffs.shape[:-1] + s.shape, dtype=complex)
    for k in range(coeffs.shape[-1]):
        out = out * s + coeffs[..., k, None]
    return out


def _roots_desc(coeffs: np.ndarray) -> np.ndarray:
    """Roots of polynomials with descending coefficients ``(..., k+1)``, batched.

    Eigenvalues of the companion matrix; a zero leading coefficient gives ``nan`` roots.
    """
    k = coeffs.shape[-1] - 1
    if k == 0:
        return np.zeros((*coeffs.shape[:-1], 0), dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        monic = coeffs[..., 1:] / coeffs[..., :1]
    comp = np.zeros((*coeffs.shape[:-1], k, k))
    comp[..., 0, :] = -monic
    comp[..., np.arange(1, k), np.arange(k - 1)] = 1.0
    bad = ~np.all(np.isfinite(comp), axis=(-2, -1))
    comp[bad] = 0.0
    r = np.sort_complex(np.linalg.eigvals(comp).astype(complex))
    r[bad] = np.nan
    return r


@dataclass(frozen=True, eq=False)
class FittedTF:
    """A fitted continuous transfer function :math:`H(s) = N(s)/D(s)`.

    Attributes
    ----------
    num
        Numerator coefficients in descending powers of ``s``, shape ``(n_num+1,)`` or
        ``(B, n_num+1)`` (unit of H times s^k).
    den
        Denominator coefficients in descending powers, monic (``den[..., 0] == 1``), shape
        ``(n_den+1,)`` or ``(B, n_den+1)``.
    poles
        Roots of ``den`` (rad/s), shape ``(n_den,)`` or ``(B, n_den)``, sorted.
    zeros
        Roots of ``num`` (rad/s), shape ``(n_num,)`` or ``(B, n_num)``, sorted.
    residual
        Weighted relative RMS error of the fit over the fitted band (dimensionless),
        :math:`\\sqrt{\\sum w^2 |H - \\hat H|^2 / \\sum w^2 |H|^2}`, shape ``()`` or ``(B,)``.
    """

    num: np.ndarray
    den: np.ndarray
    poles: np.ndarray
    zeros: np.ndarray
    residual: np.ndarray

    def response(self, frequency_hz: ArrayLike) -> np.ndarray:
        """Frequency response :math:`N(j\\omega)/D(j\\omega)` at ``frequency_hz`` (Hz).

        Returns shape ``(F,)`` or ``(B, F)`` for ``frequency_hz`` of shape ``(F,)``.
        """
        s = 2j * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        return _polyval_desc(self.num, s) / _polyval_desc(self.den, s)


def poles_match(p_est: ArrayLike, p_true: ArrayLike) -> float:
    """Largest relative error between two pole sets after matching nearest poles.

    The sets are paired by an optimal assignment (Hungarian method,
    :func:`scipy.optimize.linear_sum_assignment`) on :math:`|p_i - q_j|`; the error of a
    pair is :math:`|p_i - q_j| / |q_j|`.

    Parameters
    ----------
    p_est, p_true
        Estimated and reference poles (rad/s), 1-D complex arrays of equal length.

    Returns
    -------
    float
        :math:`\\max_j |p_{\\sigma(j)} - q_j| / |q_j|` (dimensionless).
    """
    pe = np.atleast_1d(np.asarray(p_est, dtype=complex))
    pt = np.atleast_1d(np.asarray(p_true, dtype=complex))
    if pe.ndim != 1 or pt.ndim != 1 or pe.size != pt.size or pt.size == 0:
        raise ConfigError(
            "p_est", pe.shape, f"a 1-D array of the same length as p_true {pt.shape}"
        )
    if np.any(pt == 0.0):
        raise ConfigError("p_true", pt, "non-zero reference poles (relative error)")
    cost = np.abs(pe[:, None] - pt[None, :])
    rows, cols = so.linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.abs(pt[cols])))


def _solve_lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched real least squares ``a x = b`` with column scaling, ``a`` ``(B, M, P)``."""
    scale = np.linalg.norm(a, axis=-2, keepdims=True)
    scale = np.where(scale > 0.0, scale, 1.0)
    an = a / scale
    u, sv, vh = np.linalg.svd(an, full_matrices=False)
    tol = sv[..., :1] * max(an.shape[-2:]) * np.finfo(float).eps
    inv = np.where(sv > tol, 1.0 / np.where(sv > 0.0, sv, 1.0), 0.0)
    utb = np.einsum("bmp,bm->bp", u, b)
    x = np.einsum("bpq,bp->bq", vh, inv * utb)
    return x / scale[:, 0, :]


def fit_transfer_function(
    frf: FRF | tuple[ArrayLike, ArrayLike],
    n_num: int,
    n_den: int,
    weights: ArrayLike | None = None,
    f_range: tuple[float, float] | None = None,
    iterations: int = 30,
    polish: bool = False,
    tol: float = 1e-10,
) -> FittedTF:
    """Fit :math:`H(s) = \\sum_{k=0}^{m} b_k s^k / (s^n + \\sum_{k<n} a_k s^k)` to an FRF.

    Used to obtain the shaker model of 000 §4.4.1 Eq. (4.7) (``n_num = n_den = 4``) from
    its white-noise FRF. The steps are:

    1. **Scaling.** ``s`` is replaced by :math:`\\tilde s = s/\\omega_0` with
       :math:`\\omega_0 = 2\\pi\\sqrt{f_{min} f_{max}}` of the fitted band, and the columns of
       every least-squares matrix are normalised, for conditioning.
    2. **Levy** (linearised least squares): minimise
       :math:`\\sum_i w_i^2 |N(j\\omega_i) - H_i D(j\\omega_i)|^2`, linear in the
       coefficients.
    3. **Sanathanan-Koerner** iterations: the same problem with weights
       :math:`w_i / |D^{(k-1)}(j\\omega_i)|`, which converges towards the output-error
       fit :math:`\\sum w_i^2 |H_i - N/D|^2`; stops after ``iterations`` or when the
       relative coefficient change is below ``tol``.
    4. Optional **polish** (``polish=True``): :func:`scipy.optimize.least_squares` on
       :math:`w_i\\,[\\mathrm{Re}, \\mathrm{Im}]\\,\\ln(\\hat H_i / H_i)`, i.e. the
       log-magnitude and (wrapped) phase errors.

    A sampled-data FRF (input through a zero-order hold, output sampled at ``dt``) has, for
    the strictly proper part of the plant, an extra phase lag of about
    :math:`\\omega\\,dt/2`; well below the Nyquist frequency (20 Hz at dt = 1 ms: 3.6 deg)
    this is small and is absorbed by the fit. Restrict ``f_range`` accordingly. The
    ZOH maps the poles exactly (:math:`z = e^{p\\,dt}`) and alters mainly the zeros, so
    the fitted poles are hardly affected. Multiplying the whole FRF by
    :math:`e^{j\\omega dt/2}` before fitting is *not* a correction for a biproper plant such
    as Eq. (4.7): its direct feedthrough passes the ZOH without delay.

    Parameters
    ----------
    frf
        An :class:`~hybridlab.identify.frf.FRF` (its ``coherence`` is not used unless passed
        in ``weights``) or a tuple ``(frequency_hz, H)`` with ``H`` of shape ``(F,)`` or
        ``(B, F)``.
    n_num, n_den
        Numerator and denominator orders, ``0 <= n_num`` and ``1 <= n_den``.
    weights
        Non-negative weights :math:`w_i`, shape ``(F,)`` or that of ``H``
        (dimensionless; e.g. ``coherence / (1 - coherence)`` for a measured H1).
        Default ones.
    f_range
        ``(fmin, fmax)`` band of the fit (Hz); default all frequencies > 0.
    iterations
        Maximum number of Sanathanan-Koerner iterations after Levy's step (>= 0).
    polish
        Run the nonlinear log-error polish after the linear iterations.
    tol
        Relative coefficient change that stops the iterations.

    Returns
    -------
    FittedTF
        Coefficients (descending powers, monic denominator), poles and zeros (rad/s) and the
        weighted relative RMS residual; leading batch axis as in ``H``.
    """
    if isinstance(frf, FRF):
        freq = frf.frequency
        h = frf.response
    else:
        try:
            freq_in, h_in = frf
        except (TypeError, ValueError):
            raise ConfigError("frf", type(frf).__name__, "an FRF or (frequency_hz, H)") from None
        tmp = FRF(frequency=np.asarray(freq_in), response=np.asarray(h_in))
        freq, h = tmp.frequency, tmp.response
    for key, val, lo in (("n_num", n_num, 0), ("n_den", n_den, 1), ("iterations", iterations, 0)):
        if int(val) != val or val < lo:
            raise ConfigError(key, val, f"an integer >= {lo}")
    n_num, n_den, iterations = int(n_num), int(n_den), int(iterations)
    batch = h.ndim == 2
    hb = np.atleast_2d(h)
    nb = hb.shape[0]
    if weights is None:
        wb = np.ones(hb.shape)
    else:
        w_arr = np.asarray(weights, dtype=float)
        try:
            wb = np.broadcast_to(w_arr, hb.shape).copy()
        except ValueError:
            raise ConfigError(
                "weights", w_arr.shape, f"shape ({freq.size},) or {h.shape}"
            ) from None
        if np.any(~np.isfinite(wb)) or np.any(wb < 0.0):
            raise ConfigError("weights", "negative or non-finite", "finite weights >= 0")
    if f_range is None:
        sel = freq > 0.0
    else:
        fmin, fmax = (float(v) for v in f_range)
        if not (0.0 <= fmin < fmax):
            raise ConfigError("f_range", f_range, "(fmin, fmax) with 0 <= fmin < fmax (Hz)")
        sel = (freq >= fmin) & (freq <= fmax) & (freq > 0.0)
    sel &= np.all(np.isfinite(hb), axis=0)
    n_par = n_num + 1 + n_den
    if np.count_nonzero(sel) * 2 < n_par:
        raise HybridlabError(
            f"fit_transfer_function: {np.count_nonzero(sel)} usable frequencies in the band, "
            f"need at least {(n_par + 1) // 2} for a {n_num}/{n_den} fit"
        )
    f = freq[sel]
    hf = hb[:, sel]
    wf = wb[:, sel]
    w0 = 2.0 * np.pi * np.sqrt(f[0] * f[-1])
    st = 2j * np.pi * f / w0  # scaled s, (F,)
    pw_num = st[None, :] ** np.arange(n_num + 1)[:, None]  # (m+1, F), ascending
    pw_den = st[None, :] ** np.arange(n_den + 1)[:, None]  # (n+1, F)

    def den_asc(a_low: np.ndarray) -> np.ndarray:
        return np.concatenate([a_low, np.ones((a_low.shape[0], 1))], axis=-1)

    # complex design matrix (B, F, P) and right-hand side (B, F): N - H*D_low = H*s^n
    amat = np.concatenate(
        [
            np.broadcast_to(pw_num.T[None], (nb, f.size, n_num + 1)),
            -hf[:, :, None] * pw_den[:n_den].T[None],
        ],
        axis=-1,
    )
    rhs = hf * pw_den[n_den][None, :]
    scale_d = np.ones(hf.shape)
    coef = np.zeros((nb, n_par))
    for it in range(iterations + 1):
        rw = wf / scale_d
        a_c = amat * rw[:, :, None]
        b_c = rhs * rw
        a_r = np.concatenate([a_c.real, a_c.imag], axis=1)
        b_r = np.concatenate([b_c.real, b_c.imag], axis=1)
        new = _solve_lstsq(a_r, b_r)
        change = np.linalg.norm(new - coef, axis=-1) / np.maximum(
            np.linalg.norm(new, axis=-1), np.finfo(float).tiny
        )
        coef = new
        d_val = den_asc(coef[:, n_num + 1 :]) @ pw_den
        scale_d = np.maximum(np.abs(d_val), np.finfo(float).tiny)
        if it > 0 and np.all(change < tol):
            break

    def model(c: np.ndarray) -> np.ndarray:
        nval = c[:, : n_num + 1] @ pw_num
        dval = den_asc(c[:, n_num + 1 :]) @ pw_den
        return nval / dval

    if polish:

        def fun(x: np.ndarray) -> np.ndarray:
            c = x.reshape(nb, n_par)
            with np.errstate(divide="ignore", invalid="ignore"):
                e = np.log(model(c) / hf) * wf
            e = np.nan_to_num(e, nan=1e6, posinf=1e6, neginf=-1e6)
            return np.concatenate([e.real, e.imag], axis=1).ravel()

        block = np.ones((2 * f.size, n_par))
        sparsity = sp.block_diag([block] * nb) if nb > 1 else None
        res = so.least_squares(
            fun,
            coef.ravel(),
            jac_sparsity=sparsity,
            method="trf",
            x_scale="jac",
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=200 * n_par,
        )
        coef = res.x.reshape(nb, n_par)

    # undo the frequency scaling: b_k s~^k = (b_k / w0^k) s^k; make the denominator monic
    b_asc = coef[:, : n_num + 1] / w0 ** np.arange(n_num + 1)
    a_asc = den_asc(coef[:, n_num + 1 :]) / w0 ** np.arange(n_den + 1)
    lead = a_asc[:, -1:]
    num = (b_asc / lead)[:, ::-1]
    den = (a_asc / lead)[:, ::-1]
    err = hf - model(coef)
    residual = np.sqrt(
        np.sum((wf * np.abs(err)) ** 2, axis=-1) / np.sum((wf * np.abs(hf)) ** 2, axis=-1)
    )
    poles = _roots_desc(den)
    zeros = _roots_desc(num)
    if not batch:
        num, den, poles, zeros, residual = num[0], den[0], poles[0], zeros[0], residual[0]
    return FittedTF(
        num=np.ascontiguousarray(num),
        den=np.ascontiguousarray(den),
        poles=poles,
        zeros=zeros,
        residual=np.asarray(residual),
    )
