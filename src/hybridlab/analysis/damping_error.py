"""The damping error of a force-feedback loop and its correction (004 §Phase lag and damping,
§Damping ratio correction).

A loop that lags the desired system by a small time ``τ_L`` at low frequency turns the phase
``ωτ_L`` into damping (004 Eq. 30–31): with ``tan φ ≈ φ`` the achieved damping ratio is
``ζ_s ≈ ζ_c + (τ_L/2) ω_mod`` with the modified frequency ``ω_mod = ω_n(1 − (ω/ω_n)²)``.
Here the cylinder's own mass ``M_c`` fed back through the drive's delay ``τ_d`` adds a part
proportional to ``ω²``, so the error per ``ω_n`` is a straight line (derived in
``docs/force_feedback.md``)::

    ζ_s − ζ_c = a ω_mod + b,   a = (τ_L − (M_c/M) τ_d)/2,   b = (M_c/M) τ_d ω_n/2

004's correction commands ``ζ_c = ζ_target − (a ω_mod + b)`` at the expected oscillation
frequency. The line is measured by frequency-response tests (:func:`calibration_runs`, the
time-domain runs of ``hybridlab viv-calibrate``) or read off the sampled loop model
(:func:`model_damping_error`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.analysis.viv import damping_from_energy, lift_coefficients
from hybridlab.control.virtual_dynamics import (
    LoopShapingDesign,
    VirtualDynamicsController,
    achieved_damping,
    discrete_closed_loop,
    modified_frequency,
)
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.plants.linear_drive import LinearDrivePlant


@dataclass(frozen=True)
class DampingErrorLine:
    """``ζ_s − ζ_c = a ω_mod + b`` for one ``ω_n``.

    Attributes
    ----------
    natural_frequency
        ``ω_n`` (rad/s).
    slope
        ``a`` (s).
    intercept
        ``b`` (–).
    residual
        Largest absolute deviation of the measured errors from the line (–).
    """

    natural_frequency: float
    slope: float
    intercept: float
    residual: float

    def error(self, omega: np.ndarray) -> np.ndarray:
        """``a ω_mod + b`` at forcing frequencies ``ω`` (rad/s)."""
        return self.slope * modified_frequency(omega, self.natural_frequency) + self.intercept

    def corrected_command(self, target: float, omega: np.ndarray) -> np.ndarray:
        """004's corrected command ``ζ_c = ζ_target − (a ω_mod + b)``."""
        return target - self.error(omega)


def fit_line(
    omega: np.ndarray, achieved: np.ndarray, commanded: float | np.ndarray, omega_n: float
) -> DampingErrorLine:
    """Least-squares line of ``ζ_s − ζ_c`` against ``ω_mod`` (004 Fig. 7, right)."""
    omega = np.asarray(omega, dtype=float)
    err = np.asarray(achieved, dtype=float) - commanded
    if omega.size < 3:
        raise HybridlabError("a damping-error line needs at least three forcing frequencies")
    w_mod = modified_frequency(omega, omega_n)
    a, b = np.polyfit(w_mod, err, 1)
    return DampingErrorLine(
        omega_n, float(a), float(b), float(np.max(np.abs(a * w_mod + b - err)))
    )


def model_damping_error(
    plant: LinearDrivePlant, design: LoopShapingDesign, dt: float, omega: np.ndarray
) -> np.ndarray:
    """``ζ_s`` at ``ω`` of the sampled loop (the compiled method's exact linear model)."""
    loop = discrete_closed_loop(plant.discrete(dt), VirtualDynamicsController(design, dt))
    return achieved_damping(loop.response(omega), omega, design.desired)


def achieved_damping_from_record(
    force: np.ndarray, y: np.ndarray, dt: float, natural_frequency: float, mass: float
) -> tuple[float, float]:
    """``ζ_s`` (Eq. 7, energy form, mean over the cycles) and the mean forcing frequency
    (rad/s) from a steady-state record of the driving force (N) and the displacement (m)."""
    cyc = lift_coefficients(force, y, dt)
    zeta = damping_from_energy(cyc.c_lv, cyc.frequency, cyc.amplitude, natural_frequency, mass)
    return float(np.mean(zeta)), float(np.mean(cyc.frequency))


# ----------------------------------------------------------- the calibration of viv-calibrate

CALIBRATION_DEFAULTS = {
    "natural_frequencies": ["3 rad/s", "5 rad/s", "7 rad/s"],
    "forcing_frequencies": [f"{w:g} rad/s" for w in np.arange(2.0, 8.01, 0.5)],
    "damping_ratio": 0.01,
    "amplitude": "1 N",
    "settle": "120 s",
    "cycles": 20,
}
"""``[calibration]`` of a ``viv-calibrate`` file: the frequency-response tests of 004
(ω from 2 to 8 rad/s for each ``ω_n``), the commanded damping, the software force, the time
before the analysis (the force is ramped in over its first half, so that the lightly damped
transient stays small) and the number of steady cycles analysed."""


def _calibration_table(config: Mapping[str, Any]) -> dict[str, Any]:
    from hybridlab.units import parse_quantity

    table = dict(CALIBRATION_DEFAULTS)
    given = config.get("calibration", {})
    unknown = sorted(set(given) - set(table))
    if unknown:
        raise ConfigError(
            f"calibration.{unknown[0]}", given[unknown[0]], "one of " + ", ".join(table)
        )
    table.update(given)
    out: dict[str, Any] = {}
    for key in ("natural_frequencies", "forcing_frequencies"):
        values = table[key]
        if not isinstance(values, list) or len(values) < (1 if key[0] == "n" else 3):
            raise ConfigError(f"calibration.{key}", values, "a list of angular frequencies")
        out[key] = [
            parse_quantity(v, "angular_frequency", f"calibration.{key}[{i}]")
            for i, v in enumerate(values)
        ]
    out["damping_ratio"] = parse_quantity(
        table["damping_ratio"], "ratio", "calibration.damping_ratio"
    )
    out["amplitude"] = parse_quantity(table["amplitude"], "force", "calibration.amplitude")
    out["settle"] = parse_quantity(table["settle"], "time", "calibration.settle")
    cycles = table["cycles"]
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2:
        raise ConfigError("calibration.cycles", cycles, "a whole number of cycles, 2 or more")
    out["cycles"] = cycles
    return out


def calibration_runs(
    config: Mapping[str, Any], base_dir: Path, model: bool = False
) -> list[DampingErrorLine]:
    """The damping-error line per ``ω_n`` of a force-feedback test file's loop.

    For each natural frequency of ``[calibration]``: one batched run of sine software
    forces at the forcing frequencies (``model=False``), analysed after ``settle`` over
    ``cycles`` cycles; or the sampled loop model at the same frequencies (``model=True``).
    The rest of the file (``[lab]``, ``[virtual_dynamics]``) sets the rig and controller.
    """
    from hybridlab.config import prepare
    from hybridlab.engine.executor import run_virtual

    cal = _calibration_table(config)
    base = {k: copy.deepcopy(v) for k, v in config.items() if k != "calibration"}
    base.setdefault("run", {})["method"] = "force_feedback"
    base.pop("specimen", None)  # frequency-response tests are run in air (004)
    vd = base.setdefault("virtual_dynamics", {})
    for key in ("reduced_velocity", "damping_target", "correction_frequency"):
        vd.pop(key, None)
    vd["damping_ratio"] = cal["damping_ratio"]
    omega = np.array(cal["forcing_frequencies"])
    lines = []
    for wn in cal["natural_frequencies"]:
        vd["natural_frequency"] = f"{float(wn)!r} rad/s"
        duration = float(cal["settle"] + cal["cycles"] * 2 * math.pi / omega.min())
        base["excitation"] = {
            "type": "sine_force",
            "amplitude": f"{cal['amplitude']!r} N",
            "frequency": [f"{float(w)!r} rad/s" for w in omega],
            "ramp": f"{0.5 * cal['settle']!r} s",
            "duration": f"{duration!r} s",
        }
        test = prepare(base, base_dir)
        member = test.method.members[0]
        plant = member.side.plant.plant
        design = member.controller.design
        if model:
            zeta = model_damping_error(plant, design, member.dt, omega)
        else:
            result = run_virtual(test.method, record_every=test.record_every)
            dt = result.dt
            start = round(cal["settle"] / dt)
            zeta = np.empty(omega.size)
            for b in range(omega.size):
                f = result["software_force"][b]
                f = np.append(0.5 * (f[:-1] + f[1:]), f[-1])[start:]  # to t_{k+1}
                y = result["cylinder_displacement"][b][start:]
                zeta[b], _ = achieved_damping_from_record(
                    f, y, dt, design.desired.natural_frequency, design.desired.mass
                )
        lines.append(fit_line(omega, zeta, design.desired.damping_ratio, wn))
    return lines


def single_line(lines: Sequence[DampingErrorLine]) -> tuple[float, float]:
    """One line ``a ω_mod + b`` for all ``ω_n`` (the mean slope and intercept)."""
    return (
        float(np.mean([line.slope for line in lines])),
        float(np.mean([line.intercept for line in lines])),
    )
