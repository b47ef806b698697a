"""The band-pass of 000 §4.4.3 Eq. (4.10) and its Chebyshev type II design."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hybridlab.control.filters import (
    EQ_4_10_GAIN,
    EQ_4_10_SOS,
    EQ_4_10_SOS_AS_PRINTED,
    chebyshev_bandpass,
    chebyshev_bandpass_analog,
)
from hybridlab.errors import ConfigError


def _response(sos: np.ndarray, gain: float, f: np.ndarray, fs: float) -> np.ndarray:
    return gain * scipy.signal.sosfreqz(sos, worN=f, fs=fs)[1]


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(h))


def test_design_reproduces_eq_4_10_at_1000_hz() -> None:
    f = np.geomspace(0.1, 200.0, 4000)
    h_eq = _response(EQ_4_10_SOS, EQ_4_10_GAIN, f, 1000.0)
    sos, gain = chebyshev_bandpass(1000.0)
    h = _response(sos, gain, f, 1000.0)
    # Within 0.1 dB and 1 deg wherever |P| > -60 dB (all but narrow bands at the stopband
    # notches, 0.113 Hz and 70.08 Hz); everywhere within 1e-3 absolute.
    keep = np.abs(h_eq) > 1e-3
    assert keep.mean() > 0.99
    assert np.max(np.abs(_db(h[keep]) - _db(h_eq[keep]))) < 0.1
    assert np.max(np.abs(np.angle(h[keep] / h_eq[keep], deg=True))) < 1.0
    assert np.max(np.abs(h - h_eq)) < 1e-3
    # Same form as printed: unit leading numerator coefficients and g = 0.04675...
    assert np.all(sos[:, 0] == 1.0) and np.all(sos[:, 3] == 1.0)
    assert gain == pytest.approx(EQ_4_10_GAIN, rel=1e-11)


def test_eq_4_10_zeros_and_poles_are_those_of_a_type_ii_design() -> None:
    z, p, _ = scipy.signal.sos2zpk(EQ_4_10_SOS)
    np.testing.assert_allclose(np.abs(z), 1.0, atol=1e-6)  # all zeros on the unit circle
    zero_hz = np.sort(np.abs(np.angle(z))) * 1000.0 / (2.0 * np.pi)
    np.testing.assert_allclose(zero_hz, [0.0, 0.1129, 0.1129, 70.081, 70.081, 500.0], atol=2e-3)
    assert np.all(np.abs(p) < 1.0)
    sos, _ = chebyshev_bandpass(1000.0)
    _, p_d, _ = scipy.signal.sos2zpk(sos)
    np.testing.assert_allclose(np.sort_complex(p_d), np.sort_complex(p), atol=2e-6)


def test_printed_h3_denominator_is_a_misprint() -> None:
    """As printed, H3 has a +11 dB resonance at 0.06 Hz; corrected, |P| <= 1 everywhere."""
    f = np.geomspace(0.01, 499.0, 20000)
    printed = _db(_response(EQ_4_10_SOS_AS_PRINTED, EQ_4_10_GAIN, f, 1000.0))
    corrected = _db(_response(EQ_4_10_SOS, EQ_4_10_GAIN, f, 1000.0))
    assert printed.max() > 10.0
    assert 0.04 < f[np.argmax(printed)] < 0.08
    assert corrected.max() < 1e-4
    # Only the two denominator coefficients of H3 differ, by one inserted digit '9'.
    diff = EQ_4_10_SOS != EQ_4_10_SOS_AS_PRINTED
    assert diff.sum() == 2 and diff[2, 4] and diff[2, 5]


@pytest.mark.parametrize("fs", [500.0, 1000.0, 2000.0, 4096.0])
def test_edges_hold_at_every_sampling_frequency(fs: float) -> None:
    sos, gain = chebyshev_bandpass(fs)
    edges = _db(_response(sos, gain, np.array([0.2, 40.0]), fs))
    np.testing.assert_allclose(edges, -3.0, atol=1e-6)
    # 000 §4.4.3: keep 0.4-25 Hz: within 0.15 dB there.
    band = _db(_response(sos, gain, np.geomspace(0.4, 25.0, 400), fs))
    assert band.min() > -0.15 and band.max() < 1e-6
    # Stopband (below the low and above the high stopband edge): at least 20 dB down.
    low = _db(_response(sos, gain, np.geomspace(0.005, 0.13, 400), fs))
    high = _db(_response(sos, gain, np.geomspace(61.5, 0.499 * fs, 400), fs))
    assert low.max() < -19.99 and high.max() < -19.99


def test_analog_counterpart_matches_digital_at_low_frequency() -> None:
    b, a = chebyshev_bandpass_analog()
    _, h_edges = scipy.signal.freqs(b, a, worN=2.0 * np.pi * np.array([0.2, 40.0]))
    np.testing.assert_allclose(_db(h_edges), -3.0, atol=1e-6)
    f = np.array([0.5, 1.0, 2.0, 5.0])
    _, h_a = scipy.signal.freqs(b, a, worN=2.0 * np.pi * f)
    sos, gain = chebyshev_bandpass(1000.0)
    h_d = _response(sos, gain, f, 1000.0)
    np.testing.assert_allclose(h_d, h_a, rtol=5e-3)


def test_bad_design_parameters() -> None:
    with pytest.raises(ConfigError):
        chebyshev_bandpass(60.0)  # 40 Hz above Nyquist
    with pytest.raises(ConfigError):
        chebyshev_bandpass(1000.0, f_low=50.0, f_high=40.0)
    with pytest.raises(ConfigError):
        chebyshev_bandpass(1000.0, stop_atten_db=2.0, edge_atten_db=3.0)
