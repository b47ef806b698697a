"""Evaluation indices of the IFDL hybrid tests, 000 §5.4 Table 5.4.

Each index is a peak ``max|·|`` or a norm ``∫₀ᵀ |·| dt`` of one recorded signal, reported in
the units of Table 5.4 (cm, cm·s, kine, kine·s, kN, kN·s, kJ). The damper stroke is the
slab displacement (the specimen sits between the slab and the reaction wall, 000 §2.3).

=========  =================================  ==========
index      definition                         unit
=========  =================================  ==========
E_s        max|x_s|                           cm
Nr_s       ∫|x_s| dt                          cm·s
E_sv       max|ẋ_s|                           kine
Nr_sv      ∫|ẋ_s| dt                          kine·s
E_f        max|f_D|                           kN
Nr_f       ∫|f_D| dt                          kN·s
E_ev       max|ẋ_e|                           kine
Nr_ev      ∫|ẋ_e| dt                          kine·s
E_ef       max|f|                             kN
Nr_ef      ∫|f| dt                            kN·s
E_de       ∫ f_D ẋ_s dt                       kJ
E_3R       max|ẋ_33| (JDS: 3-story top)        kine
Nr_3R      ∫|ẋ_33| dt                         kine·s
E_5R       max|ẋ_55| (JDS: 5-story top)        kine
Nr_5R      ∫|ẋ_55| dt                         kine·s
=========  =================================  ==========

Integrals use the trapezoid rule on the samples.
"""

from __future__ import annotations

import numpy as np

from hybridlab.analysis.criteria import CriteriaSet, register
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

INDEX_UNITS: dict[str, str] = {
    "E_s": "cm",
    "Nr_s": "cm*s",
    "E_sv": "kine",
    "Nr_sv": "kine*s",
    "E_f": "kN",
    "Nr_f": "kN*s",
    "E_ev": "kine",
    "Nr_ev": "kine*s",
    "E_ef": "kN",
    "Nr_ef": "kN*s",
    "E_de": "kJ",
    "E_3R": "kine",
    "Nr_3R": "kine*s",
    "E_5R": "kine",
    "Nr_5R": "kine*s",
}

INDEX_DESCRIPTIONS: dict[str, str] = {
    "E_s": "damper maximum stroke",
    "Nr_s": "norm of the damper stroke",
    "E_sv": "damper maximum stroke velocity",
    "Nr_sv": "norm of the damper stroke velocity",
    "E_f": "damper maximum force",
    "Nr_f": "norm of the damper force",
    "E_ev": "shaker maximum relative velocity",
    "Nr_ev": "norm of the shaker relative velocity",
    "E_ef": "shaker maximum control force",
    "Nr_ef": "norm of the shaker control force",
    "E_de": "energy absorbed by the damper",
    "E_3R": "3-story frame top-floor maximum velocity",
    "Nr_3R": "norm of the 3-story frame top-floor velocity",
    "E_5R": "5-story frame top-floor maximum velocity",
    "Nr_5R": "norm of the 5-story frame top-floor velocity",
}

_PEAK_AND_NORM = {
    "s": ("slab_displacement", 1e2),  # m → cm
    "sv": ("slab_velocity", 1e2),  # m/s → kine
    "f": ("damper_force", 1e-3),  # N → kN
    "ev": ("shaker_relative_velocity", 1e2),
    "ef": ("shaker_force", 1e-3),
}


def _norm(values: np.ndarray, dt: float) -> np.ndarray:
    return np.trapezoid(np.abs(values), dx=dt, axis=-1)


def table_5_4_indices(result: Result) -> dict[str, np.ndarray]:
    """The Table 5.4 indices of an IFDL result, each ``(B,)`` in the table's units.

    The JDS indices ``E_3R … Nr_5R`` are included when the result names the top floors in
    its ``index_floors`` attribute (``{"3R": signal, "5R": signal}``).

    Raises
    ------
    DataFileError
        When a signal the indices need is missing from the result.
    """
    out: dict[str, np.ndarray] = {}
    dt = result.dt
    for suffix, (signal, scale) in _PEAK_AND_NORM.items():
        values = result[signal] * scale
        out[f"E_{suffix}"] = np.max(np.abs(values), axis=-1)
        out[f"Nr_{suffix}"] = _norm(values, dt)
    power = result["damper_force"] * result["slab_velocity"]
    out["E_de"] = np.trapezoid(power, dx=dt, axis=-1) * 1e-3  # J → kJ
    floors = result.attributes.get("index_floors", {})
    if not isinstance(floors, dict):
        raise DataFileError("result attribute 'index_floors' must map '3R'/'5R' to signals")
    for tag in ("3R", "5R"):
        if tag in floors:
            values = result[str(floors[tag])] * 1e2
            out[f"E_{tag}"] = np.max(np.abs(values), axis=-1)
            out[f"Nr_{tag}"] = _norm(values, dt)
    return out


def relative_errors(
    values: dict[str, np.ndarray], reference: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Per-index error ``100·|v − v_ref| / |v_ref|`` (%), as in 000 Tables 5.7–5.9.

    Only the indices present in both sets are compared.
    """
    return {
        key: 100.0 * np.abs(values[key] - reference[key]) / np.abs(reference[key])
        for key in values
        if key in reference
    }


register(
    CriteriaSet(
        name="table-5.4",
        title="Evaluation indices (000 Table 5.4)",
        compute=table_5_4_indices,
        units=INDEX_UNITS,
        descriptions=INDEX_DESCRIPTIONS,
        methods=("ifdl",),
        note="Peaks max|·| and norms ∫|·|dt in the units of Table 5.4.",
    )
)
