"""The benchmark criteria on signals with a mean and a drift: std with the mean removed."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlab.analysis.rths import benchmark_criteria

DT = 1.0 / 4096.0


def signals() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Floors with offsets and a drift, over whole periods of 2 Hz."""
    t = np.arange(8192) * DT
    w = 2.0 * np.pi * 2.0
    y = np.stack([0.01 * np.sin(w * t) + 0.004, 0.02 * np.sin(w * t) - 0.003 + 0.002 * t,
                  0.03 * np.sin(w * t)])  # fmt: skip
    return t, w, y, y.copy()


def test_a_constant_offset_of_the_measurement_is_no_rms_error() -> None:
    """``x_m = y₁ + 3 mm``: the mean-removed J2 is 0 (an RMS would read 42 %); J3 is the
    offset's peak share ``100·3/14`` %."""
    _, _, y, r = signals()
    xm = y[0] + 0.003
    j = benchmark_criteria(xm, y, r, DT)
    assert j["J2"] == pytest.approx(0.0, abs=1e-9)
    assert j["J3"] == pytest.approx(100.0 * 0.003 / np.max(np.abs(y[0])), rel=1e-9)
    assert j["J1"] == 0.0


def test_nrms_is_the_std_of_the_error_over_the_std_of_the_reference() -> None:
    """An error ``ε sin`` plus an offset on each floor against references with a mean and
    a drift: J = 100 std(e)/std(r) with ``N − 1``, by numpy, and ≈ 100 ε/a."""
    t, w, _, r = signals()
    err = np.stack([0.001 * np.sin(w * t) + 0.002, 0.0015 * np.cos(w * t) + 0.001,
                    0.0006 * np.sin(w * t) - 0.004])  # fmt: skip
    y_num = r + err
    xm = r[0] + err[0]
    j = benchmark_criteria(xm, y_num, r, DT)

    def nrms(e: np.ndarray, ref: np.ndarray) -> float:
        return 100.0 * np.std(e - e.mean(), ddof=1) / np.std(ref - ref.mean(), ddof=1)

    assert j["J4"] == pytest.approx(nrms(err[0], r[0]), rel=1e-9)
    assert j["J6"] == pytest.approx(nrms(err[1], r[1]), rel=1e-9)
    assert j["J7"] == pytest.approx(nrms(err[2], r[2]), rel=1e-9)
    assert j["J4"] == pytest.approx(10.0, rel=1e-3)  # ε/a of floor 1: 1 mm of 10 mm
    assert j["J7"] == pytest.approx(2.0, rel=1e-3)
    assert j["J2"] == pytest.approx(0.0, abs=1e-9)  # x_m = y₁ exactly here
    for key, floor in (("J5", 0), ("J8", 1), ("J9", 2)):  # peaks against the reference's
        peak = 100.0 * np.max(np.abs(err[floor])) / np.max(np.abs(r[floor]))
        assert j[key] == pytest.approx(peak, rel=1e-9), key


def test_a_reference_at_rest_leaves_its_criteria_undefined_and_the_others_computed() -> None:
    """The first seconds of a record that starts at rest: the reference floors did not
    move, the numerical ones did (sensor noise through the loop). J4–J9 divide by the
    reference's spread or peak and are NaN, not an error; J1–J3 compare the measurement
    with the numerical floor and are computed as ever (J3 = 100·peak(x_m − y₁)/peak(y₁))."""
    t, w, y, _ = signals()
    r = np.zeros_like(y)
    xm = y[0] + 0.001 * np.sin(w * t)
    j = benchmark_criteria(xm, y, r, DT)
    assert all(np.isnan(j[k]) for k in ("J4", "J5", "J6", "J7", "J8", "J9"))
    assert j["J1"] == 0.0
    assert j["J2"] == pytest.approx(100.0 * 0.001 / 0.01, rel=1e-3)
    assert j["J3"] == pytest.approx(100.0 * 0.001 / np.max(np.abs(y[0])), rel=1e-9)


def test_a_numerical_floor_at_rest_has_no_lag_and_no_tracking_error() -> None:
    """All at rest (a record's leading zeros, no noise): no lag correlates and nothing is
    normalised: J1–J9 are all NaN."""
    z = np.zeros((3, 4096))
    j = benchmark_criteria(z[0], z, z, DT)
    assert all(np.isnan(v) for v in j.values())
