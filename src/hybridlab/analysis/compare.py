"""Comparison of two runs signal by signal: correlation, peak and RMS (001 Table 3).

001 compares the shaking-table test, the RTHS and the simulation by the correlation
coefficient of each response history (Table 3)::

    ρ = Σ (a − ā)(b − b̄) / √(Σ (a − ā)² Σ (b − b̄)²)

:func:`compare_results` gives, for every signal the two results have in common (the same
name, sampled at the same ``dt``, over their common length), ``ρ``, the peaks
``max|a|``, ``max|b|`` and the RMS values with their relative differences. A pure
delay lowers ``ρ`` as the signal's content lags: the comparison sees delay.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError


@dataclass(frozen=True)
class SignalComparison:
    """The comparison of one signal of two runs (member ``member`` of each)."""

    name: str
    unit: str
    correlation: float
    peak_a: float
    peak_b: float
    rms_a: float
    rms_b: float

    @property
    def peak_difference(self) -> float:
        """``(max|b| − max|a|)/max|a|`` (–); NaN when ``a`` is zero."""
        return (self.peak_b - self.peak_a) / self.peak_a if self.peak_a > 0 else float("nan")

    @property
    def rms_difference(self) -> float:
        """``(rms b − rms a)/rms a`` (–); NaN when ``a`` is zero."""
        return (self.rms_b - self.rms_a) / self.rms_a if self.rms_a > 0 else float("nan")

    def as_dict(self) -> dict[str, float | str]:
        """Plain values, with the relative differences (for JSON)."""
        out: dict[str, float | str] = dict(asdict(self))
        out["peak_difference"] = self.peak_difference
        out["rms_difference"] = self.rms_difference
        return out


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation coefficient of two equally long series (NaN if one is constant)."""
    a = np.asarray(a, dtype=float) - np.mean(a)
    b = np.asarray(b, dtype=float) - np.mean(b)
    den = np.sqrt(np.dot(a, a) * np.dot(b, b))
    return float(np.dot(a, b) / den) if den > 0 else float("nan")


def compare_signals(
    name: str, unit: str, a: np.ndarray, b: np.ndarray
) -> SignalComparison:  # fmt: skip
    """:class:`SignalComparison` of two ``(N,)`` series (cut to the shorter one, NaN
    samples of a stopped run left out)."""
    n = min(a.size, b.size)
    a, b = np.asarray(a[:n], dtype=float), np.asarray(b[:n], dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if a.size < 2:
        raise DataFileError(f"signal {name!r}: fewer than two common finite samples")
    return SignalComparison(
        name,
        unit,
        correlation(a, b),
        float(np.max(np.abs(a))),
        float(np.max(np.abs(b))),
        float(np.sqrt(np.mean(a * a))),
        float(np.sqrt(np.mean(b * b))),
    )


def compare_results(a: Result, b: Result, member: int = 0) -> list[SignalComparison]:
    """Every common signal of two :class:`~hybridlab.engine.result.Result`s, by name.

    Raises
    ------
    DataFileError
        When the sample times differ, a result has no member ``member``, or the two have
        no signal in common.
    """
    if not np.isclose(a.dt, b.dt, rtol=1e-9):
        raise DataFileError(f"the results are sampled differently (dt {a.dt} s and {b.dt} s)")
    for r, label in ((a, "first"), (b, "second")):
        if not 0 <= member < r.batch:
            raise DataFileError(f"the {label} result has no batch member {member}")
    common = [k for k in a.signals if k in b.signals]
    if not common:
        raise DataFileError("the two results have no signal in common")
    return [
        compare_signals(k, a.units.get(k, ""), a[k][member], b[k][member])
        for k in common
        if np.any(np.isfinite(a[k][member])) and np.ptp(np.nan_to_num(a[k][member])) > 0
    ]
