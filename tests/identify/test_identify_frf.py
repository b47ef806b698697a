"""Welch H1/H2 FRF estimates against the exact response of a known discrete system."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss

from hybridlab.errors import ConfigError
from hybridlab.identify import FRF, estimate_frf

DT = 0.005  # s


def _resonator() -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretisation of w^2 / (s^2 + 2 z w s + w^2), f = 5 Hz, z = 0.2."""
    wn, z = 2.0 * np.pi * 5.0, 0.2
    b, a, _ = ss.cont2discrete(([wn**2], [1.0, 2.0 * z * wn, wn**2]), DT, method="zoh")
    return np.ravel(b), np.asarray(a)


def _exact(f_hz: np.ndarray) -> np.ndarray:
    b, a = _resonator()
    return ss.freqz(b, a, worN=f_hz, fs=1.0 / DT)[1]


def test_h1_matches_exact_discrete_response_where_coherent() -> None:
    rng = np.random.default_rng(11)
    b, a = _resonator()
    x = rng.standard_normal(2**17)
    y_clean = ss.lfilter(b, a, x)
    y = y_clean + 0.05 * np.std(y_clean) * rng.standard_normal(x.size)
    frf = estimate_frf(x, y, DT, nperseg=1024)
    assert frf.frequency[0] > 0.0
    np.testing.assert_allclose(np.diff(frf.frequency), 1.0 / (1024 * DT))
    h_true = _exact(frf.frequency)
    good = frf.coherence > 0.95
    assert np.count_nonzero(good) > 60
    err_db = frf.magnitude_db()[good] - 20.0 * np.log10(np.abs(h_true[good]))
    err_deg = frf.phase_deg()[good] - np.degrees(np.unwrap(np.angle(h_true)))[good]
    assert np.max(np.abs(err_db)) < 0.3
    assert np.max(np.abs(err_deg)) < 2.0
    # coherence drops where the output noise dominates (high frequencies, |H| small)
    assert frf.coherence[-1] < 0.5


def test_h1_h2_bias_with_output_and_input_noise() -> None:
    """|H1| = coh |H2|; output noise biases H2 high, input noise biases H1 low."""
    rng = np.random.default_rng(3)
    b, a = _resonator()
    n = 2**17
    x = rng.standard_normal(n)
    y = ss.lfilter(b, a, x)
    band = slice(10, 60)  # 1.95 Hz .. 11.5 Hz, |H| of order 1

    # output noise n_y: E[H2] = H (1 + S_nn / (|H|^2 S_xx)); H1 unbiased
    sig_n = 0.3
    y_noisy = y + sig_n * rng.standard_normal(n)
    h1 = estimate_frf(x, y_noisy, DT, nperseg=1024, estimator="H1")
    h2 = estimate_frf(x, y_noisy, DT, nperseg=1024, estimator="H2")
    np.testing.assert_allclose(np.abs(h1.response), h1.coherence * np.abs(h2.response))
    np.testing.assert_allclose(h1.coherence, h2.coherence)
    ht = np.abs(_exact(h1.frequency))[band]
    r1 = np.abs(h1.response[band]) / ht
    r2 = np.abs(h2.response[band]) / ht
    predicted = 1.0 + sig_n**2 / ht**2
    assert abs(np.mean(r1) - 1.0) < 0.01
    assert np.all(r2 > 1.0)
    np.testing.assert_allclose(np.mean(r2 / predicted), 1.0, atol=0.01)

    # input noise on the measured x: E[H1] = H / (1 + S_mm / S_xx); H2 unbiased
    sig_m = 0.5
    x_meas = x + sig_m * rng.standard_normal(n)
    g1 = estimate_frf(x_meas, y, DT, nperseg=1024, estimator="H1")
    g2 = estimate_frf(x_meas, y, DT, nperseg=1024, estimator="H2")
    q1 = np.abs(g1.response[band]) / ht
    q2 = np.abs(g2.response[band]) / ht
    assert np.all(q1 < 1.0)
    np.testing.assert_allclose(np.mean(q1), 1.0 / (1.0 + sig_m**2), atol=0.01)
    assert abs(np.mean(q2) - 1.0) < 0.01


def test_batch_input_matches_scipy_per_row() -> None:
    rng = np.random.default_rng(5)
    x = rng.standard_normal((3, 4096))
    y = ss.lfilter([0.2, 0.1], [1.0, -0.6], x, axis=-1) + 0.1 * rng.standard_normal((3, 4096))
    frf = estimate_frf(x, y, DT, nperseg=256, overlap=0.5, estimator="H1")
    assert frf.response.shape == (3, 128)
    assert frf.coherence.shape == (3, 128)
    for i in range(3):
        f, pxy = ss.csd(x[i], y[i], fs=1 / DT, nperseg=256, noverlap=128)
        _, pxx = ss.welch(x[i], fs=1 / DT, nperseg=256, noverlap=128)
        _, pyy = ss.welch(y[i], fs=1 / DT, nperseg=256, noverlap=128)
        np.testing.assert_allclose(frf.frequency, f[1:])
        np.testing.assert_allclose(frf.response[i], (pxy / pxx)[1:], rtol=1e-10)
        np.testing.assert_allclose(
            frf.coherence[i], (np.abs(pxy) ** 2 / (pxx * pyy))[1:], rtol=1e-10
        )


def test_at_and_unwrapped_phase_of_exact_frf() -> None:
    tau = 0.04  # s: phase runs through several turns over 0..40 Hz
    f = np.linspace(0.1, 40.0, 4000)
    s = 2j * np.pi * f
    h = np.exp(-s * tau) * 10.0 / (s + 10.0)
    frf = FRF(frequency=f, response=h)
    np.testing.assert_array_equal(frf.coherence, np.ones(f.size))
    exact_phase = -2 * np.pi * f * tau - np.arctan(2 * np.pi * f / 10.0)
    np.testing.assert_allclose(frf.phase_rad(), exact_phase, atol=1e-12)
    np.testing.assert_allclose(frf.phase_deg(), np.degrees(exact_phase), atol=1e-10)
    q = np.array([0.37, 3.333, 17.01, 39.9])
    sq = 2j * np.pi * q
    exact = np.exp(-sq * tau) * 10.0 / (sq + 10.0)
    np.testing.assert_allclose(frf.at(q), exact, rtol=1e-4)
    exact_q = -2 * np.pi * q * tau - np.arctan(2 * np.pi * q / 10.0)
    np.testing.assert_allclose(frf.phase_at(q), exact_q, atol=1e-4)
    batch = FRF(frequency=f, response=np.stack([h, 2 * h]))
    assert batch.at(q).shape == (2, 4)
    np.testing.assert_allclose(batch.at(q)[1], 2 * exact, rtol=1e-4)
    with pytest.raises(ConfigError):
        frf.at([50.0])


def test_phase_anchor_ignores_incoherent_low_bins() -> None:
    f = np.linspace(0.1, 10.0, 100)
    h = np.exp(-2j * np.pi * f * 0.01)
    h[0] = np.exp(3.1j)  # a garbage bin below the excitation band
    coh = np.ones(f.size)
    coh[0] = 0.01
    frf = FRF(frequency=f, response=h, coherence=coh)
    np.testing.assert_allclose(frf.phase_rad()[1:], -2 * np.pi * f[1:] * 0.01, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0},
        {"nperseg": 4},
        {"nperseg": 10**6},
        {"overlap": 1.0},
        {"estimator": "H3"},
    ],
)
def test_bad_parameters_raise_config_error(kwargs: dict[str, object]) -> None:
    x = np.zeros(512)
    args: dict[str, object] = {"dt": DT}
    args.update(kwargs)
    with pytest.raises(ConfigError):
        estimate_frf(x, x, **args)  # type: ignore[arg-type]
