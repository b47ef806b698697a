"""Actuator tracking and interface energy of an actuator RTHS.

Three measures of how well the actuator imposed the target displacement ``d`` on the
specimen (``x_m`` the measured displacement, ``f`` the measured specimen force, both moved
back one sample to the instants of ``d``, as in :mod:`hybridlab.analysis.rths`):

**Tracking indicator** (Mercan & Ricles 2007). With the running areas under the
synchronisation subspace plot (``x_m`` against ``d``)::

    A_i  = A_{i−1}  + ½ (d_i + d_{i−1}) (x_{m,i} − x_{m,i−1})
    TA_i = TA_{i−1} + ½ (x_{m,i} + x_{m,i−1}) (d_i − d_{i−1})
    TI_i = ½ (A_i − TA_i)

``TI`` is the area the loop encloses: positive when the actuator lags, negative when it
leads, zero for perfect tracking (or a pure amplitude error). A sine ``d = X sin ωt``
followed with a delay ``τ`` adds ``π X² sin ωτ`` every cycle.

**Frequency evaluation index** (Guo, Chen, Xu & Sanchez 2014). With ``D(f)``, ``X_m(f)``
the discrete Fourier transforms of the mean-removed signals, weighted by the command's
power ``|D|²``::

    FEI  = Σ X_m(f_j) D*(f_j) / Σ |D(f_j)|²   (= Σ (X_m/D) |D|² / Σ |D|²)
    f_eq = Σ f_j |D(f_j)|² / Σ |D(f_j)|²
    A₀ = |FEI|,   δ = −∠FEI / (2π f_eq)

``A₀`` is the amplitude ratio and ``δ`` the delay at the dominant (equivalent) frequency
``f_eq``: a sine followed as ``A d(t − τ)`` gives ``A₀ = A`` and ``δ = τ``.

**Interface energy.** The energy the specimen received, ``E_m = ∫ f dx_m``, against the
energy the numerical substructure accounts for, ``E_d = ∫ f dd`` (trapezoid rule). The
error ``ΔE = E_m − E_d = ∫ f d(x_m − d)`` is the energy the tracking error adds to the
hybrid system (a delayed spring ``k`` under a sine: ``+π k X² sin ωτ`` per cycle, the
negative damping of a delay); it is also given in % of ``∫ |f dx_m|``.
"""

from __future__ import annotations

import numpy as np

from hybridlab.analysis.criteria import CriteriaSet, finite_length, register
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

TRACKING_UNITS = {
    "TI": "mm^2",
    "FEI_A": "1",
    "FEI_delay": "ms",
    "FEI_f": "Hz",
    "E_specimen": "J",
    "E_error": "J",
    "E_error_pct": "%",
}
TRACKING_DESCRIPTIONS = {
    "TI": "tracking indicator: area enclosed by x_m against d (Mercan & Ricles 2007)",
    "FEI_A": "FEI amplitude ratio |FEI| at the equivalent frequency (Guo et al. 2014)",
    "FEI_delay": "FEI delay −∠FEI/(2π f_eq) (Guo et al. 2014)",
    "FEI_f": "FEI equivalent frequency f_eq, the power-weighted mean of d (Guo et al. 2014)",
    "E_specimen": "energy into the specimen ∫ f dx_m",
    "E_error": "interface energy error ∫ f d(x_m − d)",
    "E_error_pct": "interface energy error in % of ∫|f dx_m|",
}


def _increments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Trapezoid terms ``½ (a_i + a_{i−1}) (b_i − b_{i−1})`` of ``∫ a db``."""
    return 0.5 * (a[1:] + a[:-1]) * np.diff(b)


def tracking_indicator(command: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """The tracking indicator ``TI_i`` of every sample (module docstring), in the square
    of the signals' unit; ``TI_0 = 0``."""
    d = np.asarray(command, dtype=float)
    x = np.asarray(measured, dtype=float)
    area = np.cumsum(_increments(d, x))
    tracked = np.cumsum(_increments(x, d))
    return np.concatenate(([0.0], 0.5 * (area - tracked)))


def frequency_evaluation_index(
    command: np.ndarray, measured: np.ndarray, dt: float
) -> tuple[float, float, float]:
    """``(A₀, δ, f_eq)`` of the frequency evaluation index (module docstring).

    Parameters
    ----------
    command, measured
        ``(N,)`` target and measured displacement (any one unit).
    dt
        Sample time (s).

    Returns
    -------
    tuple
        Amplitude ratio ``A₀`` (–), delay ``δ`` (s), equivalent frequency ``f_eq`` (Hz).
    """
    d = np.asarray(command, dtype=float)
    x = np.asarray(measured, dtype=float)
    spec_d = np.fft.rfft(d - d.mean())[1:]
    spec_x = np.fft.rfft(x - x.mean())[1:]
    freq = np.fft.rfftfreq(d.size, dt)[1:]
    power = np.abs(spec_d) ** 2
    total = float(power.sum())
    if total <= 0.0:
        raise DataFileError("frequency evaluation index: the target displacement is constant")
    fei = complex(np.sum(spec_x * np.conj(spec_d)) / total)
    f_eq = float(np.sum(freq * power) / total)
    return abs(fei), -float(np.angle(fei)) / (2.0 * np.pi * f_eq), f_eq


def interface_energy(
    command: np.ndarray, measured: np.ndarray, force: np.ndarray
) -> tuple[float, float, float]:
    """``(E_m, ΔE, ∫|f dx_m|)`` of the module docstring, in force × displacement units."""
    d, x, f = (np.asarray(a, dtype=float) for a in (command, measured, force))
    into = _increments(f, x)
    return (
        float(into.sum()),
        float(into.sum() - _increments(f, d).sum()),
        float(np.abs(into).sum()),
    )


def _aligned(result: Result, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``d``, ``x_m`` and ``f`` of member ``b`` at the instants of ``d`` (m, m, N), cut at
    the first non-finite sample; ``None`` for a member stopped within 4 samples."""
    disp = "measured_actuator_displacement"
    if disp not in result.signals:
        disp = "actuator_displacement"
    force = "measured_specimen_force"
    if force not in result.signals:
        force = "specimen_force"
    d = result["target_displacement_1"][b]
    x = np.concatenate(([0.0], result[disp][b][:-1]))
    f = np.concatenate(([0.0], result[force][b][:-1]))
    n = finite_length(d, x, f)
    return (d[:n], x[:n], f[:n]) if n >= 4 else None


def rths_tracking_criteria(result: Result) -> dict[str, np.ndarray]:
    """TI, FEI and the interface energy of every batch member (module docstring), in the
    units of :data:`TRACKING_UNITS`, ``{key: (B,) array}``; NaN for a member stopped
    within 4 samples."""
    out: dict[str, list[float]] = {k: [] for k in TRACKING_UNITS}
    for b in range(result.batch):
        aligned = _aligned(result, b)
        if aligned is None:
            for values in out.values():
                values.append(float("nan"))
            continue
        d, x, f = aligned
        out["TI"].append(float(tracking_indicator(d * 1e3, x * 1e3)[-1]))
        amplitude, delay, f_eq = frequency_evaluation_index(d, x, result.dt)
        out["FEI_A"].append(amplitude)
        out["FEI_delay"].append(delay * 1e3)
        out["FEI_f"].append(f_eq)
        e_m, e_err, e_abs = interface_energy(d, x, f)
        out["E_specimen"].append(e_m)
        out["E_error"].append(e_err)
        out["E_error_pct"].append(100.0 * e_err / e_abs if e_abs > 0.0 else float("nan"))
    return {k: np.array(v) for k, v in out.items()}


register(
    CriteriaSet(
        name="rths-tracking",
        title="Actuator tracking: TI (Mercan & Ricles 2007), FEI (Guo et al. 2014), "
        "interface energy",
        compute=rths_tracking_criteria,
        units=TRACKING_UNITS,
        descriptions=TRACKING_DESCRIPTIONS,
        methods=("rths", "nonlinear_rths"),
        note=(
            "Of device 1: TI the area enclosed by the measured against the target "
            "displacement (positive: lag); FEI amplitude and delay at the power-weighted "
            "frequency of the mean-removed target; the energy error of the interface."
        ),
    )
)
