"""The energy balance of a numerical substructure as criteria.

A run whose numerical substructure records its energies (``energy_input``,
``energy_kinetic``, ``energy_damping``, ``energy_strain``, ``energy_interface`` and
``energy_balance_error``, J, and ``energy_hysteretic`` of a nonlinear one:
:mod:`hybridlab.integrators.nonlinear`, :mod:`hybridlab.integrators.substructure`) — every
``rths`` (but on an OpenSees model, which records the interface energy only),
``shake_table_rths``, ``ifdl`` and ``multi_axial_rths`` run — is judged by

- the balance error ``max_k |E_I − E_K − E_D − E_R − E_F| / max_k |E_I|`` (%), the
  integrator's own energy error (and, with a physical side in the loop, nothing else:
  the interface energy is booked separately);
- the interface energy at the end over the input energy (%): the share of the input the
  physical side took (positive) or gave (negative: the loop pumps energy into the
  structure, the usual online sign of a destabilising delay);
- the hysteretic (a nonlinear substructure's only) and damping energy at the end over the
  input (%), and the peak input energy (kJ).
"""

from __future__ import annotations

import numpy as np

from hybridlab.analysis.criteria import CriteriaSet, finite_length, register
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError

ENERGY_UNITS = {
    "balance_error_pct": "%",
    "interface_pct": "%",
    "hysteretic_pct": "%",
    "damping_pct": "%",
    "input_peak": "kJ",
}
ENERGY_DESCRIPTIONS = {
    "balance_error_pct": "peak |energy balance error| over the peak input energy",
    "interface_pct": "interface energy (into the physical side) at the end over the input",
    "hysteretic_pct": "hysteretic energy at the end over the input",
    "damping_pct": "damping energy at the end over the input",
    "input_peak": "peak relative input energy",
}


def energy_criteria(result: Result) -> dict[str, np.ndarray]:
    """The criteria of the module docstring, ``{key: (B,) array}`` in :data:`ENERGY_UNITS`."""
    if "energy_input" not in result.signals:
        raise DataFileError(
            "energy criteria: the result has no energy_* signals (a run with a numerical "
            "substructure records them)"
        )
    hysteretic = "energy_hysteretic" in result.signals  # a linear substructure has none
    out: dict[str, list[float]] = {
        k: [] for k in ENERGY_UNITS if hysteretic or k != "hysteretic_pct"
    }
    for b in range(result.batch):
        e_in = result["energy_input"][b]
        err, face = result["energy_balance_error"][b], result["energy_interface"][b]
        hyst = result["energy_hysteretic"][b] if hysteretic else np.zeros_like(e_in)
        damp = result["energy_damping"][b]
        n = finite_length(e_in, err, face, hyst, damp)
        peak = float(np.max(np.abs(e_in[:n]))) if n else 0.0
        if peak <= 0.0:
            for values in out.values():
                values.append(float("nan"))
            continue
        out["balance_error_pct"].append(100.0 * float(np.max(np.abs(err[:n]))) / peak)
        out["interface_pct"].append(100.0 * float(face[n - 1]) / peak)
        if hysteretic:
            out["hysteretic_pct"].append(100.0 * float(hyst[n - 1]) / peak)
        out["damping_pct"].append(100.0 * float(damp[n - 1]) / peak)
        out["input_peak"].append(peak * 1e-3)
    return {k: np.array(v) for k, v in out.items()}


register(
    CriteriaSet(
        name="energy",
        title="Energy balance of the numerical substructure",
        compute=energy_criteria,
        units=ENERGY_UNITS,
        descriptions=ENERGY_DESCRIPTIONS,
        methods=("nonlinear_rths", "rths", "shake_table_rths", "ifdl", "multi_axial_rths"),
        needs=("energy_input",),
        note=(
            "Relative-motion energies of the numerical substructure, accumulated each step; "
            "percentages of the peak input energy."
        ),
    )
)
