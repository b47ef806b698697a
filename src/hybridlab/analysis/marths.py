"""The criteria of the multi-axial RTHS benchmark: J1–J10 and the realisability check.

Exactly as the RoDeAC package computes them (``../shared/benchmarks/marths.md``
"Criteria"; std with the mean removed and ``N − 1``), from ``s_m,i`` the measured stroke
of actuator ``i``, ``s_t,i`` its target, ``d̂`` the trial DOFs (x, θ) estimated from the
measured strokes, ``d`` the numerical substructure's, ``r`` the reference structure's, and
``y``, ``r_y`` the numerical and reference story DOFs (U26, U22, U13, U3):

- per actuator ``i``: J1 = the lag (ms) of the largest correlation of ``s_m,i`` against
  ``s_t,i`` (0 … 49 samples); J2 = ``100 std(s_m − s_t)/std(s_t)``;
  J3 = ``100 max|s_m − s_t|/max|s_t|``; J4 = J1, as the package computes it;
- ``J4_paper`` per trial DOF: what the paper means by J4, the delay of the estimate
  ``d̂`` against the numerical ``d`` (J1 in the DOF space where J5 and J6 measure);
- per trial DOF: J5 = ``100 std(d̂ − d)/std(d)``; J6 = ``100 max|d̂ − d|/max|d|``;
  J7 = ``100 std(d̂ − r)/std(r)``; J9 = ``100 max|d̂ − r|/max|r|``;
- per story DOF: J8 = ``100 std(y − r_y)/std(r_y)``; J10 = ``100 max|y − r_y|/max|r_y|``.

Values are rounded to 0.1 as the package prints them. The recording holds at sample ``k``
the sensor reading at ``t_{k+1}`` (docs/engine.md "The clock"), so the measured strokes
are shifted by one sample (``s_m(t_0) = 0``); the estimates are recorded at the tick that
used them and need no shift.

The realisability check: ``V1``, ``V2`` the peak command voltage of each actuator (V);
``realisable`` is 1 when both stay within 3.8 V, ``realisable_package`` the package's
flag, which fails a run only when *both* exceed it.
"""

from __future__ import annotations

import numpy as np

from hybridlab.analysis.criteria import CriteriaSet, register
from hybridlab.analysis.rths import MAX_LAG, lagged_correlations
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError
from hybridlab.plants.mimo import MARTHS_VOLTAGE_LIMIT

ACTUATORS = (1, 2)
TRIAL = ("x", "theta")
STORIES = ("U26", "U22", "U13", "U3")
UNITS: dict[str, str] = {}
DESCRIPTIONS: dict[str, str] = {}
for _i in ACTUATORS:
    UNITS |= {f"J1_{_i}": "ms", f"J2_{_i}": "%", f"J3_{_i}": "%", f"J4_{_i}": "ms"}
    DESCRIPTIONS |= {
        f"J1_{_i}": f"actuator {_i} tracking delay (lag of the best correlation)",
        f"J2_{_i}": f"actuator {_i} tracking error, 100·std(s_m − s_t)/std(s_t)",
        f"J3_{_i}": f"actuator {_i} peak tracking error, 100·max|s_m − s_t|/max|s_t|",
        f"J4_{_i}": f"J4 as the package computes it: J1 of actuator {_i} again",
    }
for _d in TRIAL:
    UNITS |= {f"J4_paper_{_d}": "ms", **{f"J{j}_{_d}": "%" for j in (5, 6, 7, 9)}}
    DESCRIPTIONS |= {
        f"J4_paper_{_d}": f"delay of the estimated {_d} against the numerical {_d}",
        f"J5_{_d}": f"{_d} estimate vs numerical, 100·std(d̂ − d)/std(d)",
        f"J6_{_d}": f"{_d} estimate vs numerical, peak, 100·max|d̂ − d|/max|d|",
        f"J7_{_d}": f"{_d} estimate vs reference, 100·std(d̂ − r)/std(r)",
        f"J9_{_d}": f"{_d} estimate vs reference, peak, 100·max|d̂ − r|/max|r|",
    }
for _s in STORIES:
    UNITS |= {f"J8_{_s}": "%", f"J10_{_s}": "%"}
    DESCRIPTIONS |= {
        f"J8_{_s}": f"{_s} numerical vs reference, 100·std(y − r)/std(r)",
        f"J10_{_s}": f"{_s} numerical vs reference, peak, 100·max|y − r|/max|r|",
    }
UNITS |= {"V1": "V", "V2": "V", "realisable": "", "realisable_package": ""}
DESCRIPTIONS |= {
    "V1": "peak command voltage of actuator 1",
    "V2": "peak command voltage of actuator 2",
    "realisable": "1 when both peaks stay within 3.8 V",
    "realisable_package": "the package's flag: 0 only when both exceed 3.8 V",
}


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1))


def nrms(x: np.ndarray, ref: np.ndarray) -> float:
    """``100 std(x − ref)/std(ref)`` (%)."""
    return 100.0 * _std(x - ref) / _std(ref)


def peak_error(x: np.ndarray, ref: np.ndarray) -> float:
    """``100 max|x − ref|/max|ref|`` (%)."""
    return 100.0 * float(np.max(np.abs(x - ref))) / float(np.max(np.abs(ref)))


def delay_ms(response: np.ndarray, command: np.ndarray, dt: float) -> float:
    """The lag (ms) of the largest correlation of ``response`` against ``command``."""
    return int(np.argmax(lagged_correlations(response, command, MAX_LAG))) * dt * 1e3


def _needed(result: Result) -> list[str]:
    names = [
        *(f"measured_displacement_{i}" for i in ACTUATORS),
        *(f"target_stroke_{i}" for i in ACTUATORS),
        *(f"estimated_displacement_{j}" for j in (1, 2)),
        *(f"trial_displacement_{j}" for j in (1, 2)),
        *(f"reference_trial_displacement_{j}" for j in (1, 2)),
        *(f"response_displacement_{j}" for j in (1, 2, 3, 4)),
        *(f"reference_response_displacement_{j}" for j in (1, 2, 3, 4)),
        *(f"command_voltage_{i}" for i in ACTUATORS),
    ]
    missing = [n for n in names if n not in result.signals]
    if missing:
        raise DataFileError(
            f"the result has no {', '.join(missing[:3])}: the marths criteria need a "
            "multi_axial_rths run of the benchmark (two actuators, x and θ)"
        )
    return names


def member_criteria(data: dict[str, np.ndarray], dt: float) -> dict[str, float]:
    """J1–J10 and the voltage check of one run (module docstring) from its signals."""
    out: dict[str, float] = {}
    for i in ACTUATORS:
        sm = np.concatenate(([0.0], data[f"measured_displacement_{i}"][:-1]))
        st = data[f"target_stroke_{i}"]
        out[f"J1_{i}"] = delay_ms(sm, st, dt)
        out[f"J2_{i}"] = nrms(sm, st)
        out[f"J3_{i}"] = peak_error(sm, st)
        out[f"J4_{i}"] = out[f"J1_{i}"]
    for j, name in enumerate(TRIAL, start=1):
        est = data[f"estimated_displacement_{j}"]
        num = data[f"trial_displacement_{j}"]
        ref = data[f"reference_trial_displacement_{j}"]
        out[f"J4_paper_{name}"] = delay_ms(est, num, dt)
        out[f"J5_{name}"] = nrms(est, num)
        out[f"J6_{name}"] = peak_error(est, num)
        out[f"J7_{name}"] = nrms(est, ref)
        out[f"J9_{name}"] = peak_error(est, ref)
    for j, name in enumerate(STORIES, start=1):
        y = data[f"response_displacement_{j}"]
        r = data[f"reference_response_displacement_{j}"]
        out[f"J8_{name}"] = nrms(y, r)
        out[f"J10_{name}"] = peak_error(y, r)
    out = {k: round(v, 1) for k, v in out.items()}
    v1 = float(np.max(np.abs(data["command_voltage_1"])))
    v2 = float(np.max(np.abs(data["command_voltage_2"])))
    out["V1"], out["V2"] = v1, v2
    out["realisable"] = float(v1 <= MARTHS_VOLTAGE_LIMIT and v2 <= MARTHS_VOLTAGE_LIMIT)
    out["realisable_package"] = float(
        not (v1 > MARTHS_VOLTAGE_LIMIT and v2 > MARTHS_VOLTAGE_LIMIT)
    )
    return out


def marths_criteria(result: Result) -> dict[str, np.ndarray]:
    """The criteria of every batch member, ``{key: (B,) array}``; a member that stopped
    early is evaluated over the samples it ran."""
    names = _needed(result)
    rows: dict[str, list[float]] = {k: [] for k in UNITS}
    for b in range(result.batch):
        stack = np.stack([np.asarray(result[n][b], dtype=float) for n in names])
        finite = np.all(np.isfinite(stack), axis=0)
        end = int(np.argmin(finite)) if not finite.all() else finite.size
        data = {n: stack[i, :end] for i, n in enumerate(names)}
        for k, v in member_criteria(data, result.dt).items():
            rows[k].append(v)
    return {k: np.array(v) for k, v in rows.items()}


register(
    CriteriaSet(
        name="marths",
        title="maRTHS benchmark criteria J1–J10 (Condori Uribe, Fermandois et al. 2023, RoDeAC)",
        compute=marths_criteria,
        units=UNITS,
        descriptions=DESCRIPTIONS,
        methods=("multi_axial_rths",),
        note=(
            "J1/J4 the tracking delay (ms, J4 as the package computes it, J4_paper the "
            "delay of the x, θ estimates); J2, J5, J7, J8 normalised RMS (std, mean "
            "removed), J3, J6, J9, J10 peak errors, in %, rounded to 0.1; V1, V2 the peak "
            "command voltages (V) against 3.8 V. With trials the package reports the mean "
            "of the perturbed ones."
        ),
    )
)
