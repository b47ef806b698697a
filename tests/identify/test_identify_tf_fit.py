"""Rational fit of the shaker FRF, 000 §4.4.1 Eq. (4.7)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss

from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.identify import FRF, estimate_frf, fit_transfer_function, poles_match

# 000 §4.4.1 Eq. (4.7): shaker velocity command -> velocity
NUM = np.array([-4.5632, 551.58, -53913.0, 2.5695e6, -5.7146e7])
DEN = np.array([1.0, 56.674, 5578.1, 1.2798e5, 3.8598e6])
POLES = np.roots(DEN)
DT = 1e-3  # s


def _eq47(f_hz: np.ndarray) -> np.ndarray:
    return ss.freqs(NUM, DEN, worN=2 * np.pi * f_hz)[1]


def test_poles_match_closed_form() -> None:
    true = np.array([-1 + 2j, -1 - 2j, -5.0])
    est = np.array([-5.05, -1 - 2.02j, -1 + 2j])  # permuted, two perturbed
    expected = max(0.05 / 5.0, 0.02 / abs(true[1]))
    assert poles_match(est, true) == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ConfigError):
        poles_match(est[:2], true)


def test_exact_eq47_frf_recovers_poles_and_coefficients() -> None:
    f = np.geomspace(0.5, 20.0, 200)
    fit = fit_transfer_function((f, _eq47(f)), 4, 4)
    assert poles_match(fit.poles, POLES) < 1e-3
    np.testing.assert_allclose(fit.den, DEN, rtol=1e-6)
    np.testing.assert_allclose(fit.num, NUM, rtol=1e-6)
    np.testing.assert_allclose(fit.zeros, np.sort_complex(np.roots(NUM)), rtol=1e-6)
    assert fit.residual < 1e-8
    np.testing.assert_allclose(fit.response(f), _eq47(f), rtol=1e-8)
    polished = fit_transfer_function(FRF(f, _eq47(f)), 4, 4, polish=True)
    assert poles_match(polished.poles, POLES) < 1e-3


def test_batch_fit_matches_each_system() -> None:
    """Row 2 is Eq. (4.7) with the frequency axis scaled, H(s / 1.3): poles x 1.3."""
    f = np.geomspace(0.5, 25.0, 150)
    h = np.stack([_eq47(f), _eq47(f / 1.3)])
    fit = fit_transfer_function((f, h), 4, 4)
    assert fit.poles.shape == (2, 4) and fit.num.shape == (2, 5)
    assert poles_match(fit.poles[0], POLES) < 1e-6
    assert poles_match(fit.poles[1], 1.3 * POLES) < 1e-6
    np.testing.assert_allclose(fit.den[:, 0], 1.0)
    polished = fit_transfer_function((f, h), 4, 4, polish=True)
    assert poles_match(polished.poles[1], 1.3 * POLES) < 1e-6


def _band_limited_noise(rng: np.random.Generator, n: int) -> np.ndarray:
    """White noise band-limited to 0.5-20 Hz by zeroing FFT bins, unit RMS (V)."""
    w = np.fft.rfft(rng.standard_normal(n))
    fr = np.fft.rfftfreq(n, DT)
    w[(fr < 0.5) | (fr > 20.0)] = 0.0
    u = np.fft.irfft(w, n)
    return u / np.std(u)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("noise", [0.01, 0.02])
def test_virtual_white_noise_test_recovers_eq47_poles(seed: int, noise: float) -> None:
    """Open-loop 0.5-20 Hz white-noise test of the ZOH-sampled Eq. (4.7) (000 §4.4.1).

    The sampled-data FRF is fitted as measured (no ZOH correction) over 0.5-20 Hz: the
    ZOH keeps the poles (z = e^{p dt}) and changes mainly the zeros; at 20 Hz the extra
    lag is about 3.6 deg.
    """
    rng = np.random.default_rng(seed)
    bd, ad, _ = ss.cont2discrete((NUM, DEN), DT, method="zoh")
    u = _band_limited_noise(rng, 2**17)
    y = ss.lfilter(np.ravel(bd), ad, u)
    y_meas = y + noise * np.std(y) * rng.standard_normal(y.size)
    frf = estimate_frf(u, y_meas, DT, nperseg=4096, estimator="H1")
    c = frf.coherence
    weights = c / np.maximum(1.0 - c, 1e-6)
    fit = fit_transfer_function(frf, 4, 4, weights=weights, f_range=(0.5, 20.0))
    assert poles_match(fit.poles, POLES) < 0.02
    unweighted = fit_transfer_function(frf, 4, 4, f_range=(0.5, 20.0), polish=True)
    assert poles_match(unweighted.poles, POLES) < 0.02
    band = (frf.frequency >= 0.5) & (frf.frequency <= 20.0)
    f_band = frf.frequency[band]
    rel = np.abs(fit.response(f_band) / _eq47(f_band) - 1.0)
    assert np.max(rel) < 0.15  # includes the ZOH effect near 20 Hz


def test_noise_free_sampled_data_frf_fit() -> None:
    """The exact ZOH discrete FRF fitted continuous 4/4 over 0.5-20 Hz keeps the poles."""
    f = np.geomspace(0.5, 20.0, 200)
    bd, ad, _ = ss.cont2discrete((NUM, DEN), DT, method="zoh")
    hd = ss.freqz(np.ravel(bd), ad, worN=f, fs=1.0 / DT)[1]
    fit = fit_transfer_function((f, hd), 4, 4)
    assert poles_match(fit.poles, POLES) < 1e-3


def test_fit_parameter_errors() -> None:
    f = np.geomspace(0.5, 20.0, 50)
    h = _eq47(f)
    with pytest.raises(ConfigError):
        fit_transfer_function((f, h), -1, 4)
    with pytest.raises(ConfigError):
        fit_transfer_function((f, h), 4, 4, f_range=(5.0, 1.0))
    with pytest.raises(ConfigError):
        fit_transfer_function((f, h), 4, 4, weights=-np.ones(f.size))
    with pytest.raises(HybridlabError):
        fit_transfer_function((f, h), 4, 4, f_range=(1.0, 1.2))
