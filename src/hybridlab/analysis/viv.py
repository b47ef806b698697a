"""VIV post-processing: force coefficients per cycle, added mass, damping, A/D (004 §Data
postprocessing, Eq. 1–7, 30, 33).

With ``y = y_0 sin ωt`` (004 Eq. 1) the lift ``F = F_0 sin(ωt + φ) = F_a sin ωt + F_v cos ωt``
(Eq. 2) is split into a part in phase with the velocity and one in phase with the
acceleration (``ÿ ∝ −sin ωt``). Divided by ``q = ½ρ L D U²``::

    C_l(t) = C_l sin(ωt + φ) = −C_la sin ωt + C_lv cos ωt          (Eq. 3)

so ``C_la = −F_a/q`` and ``C_lv = F_v/q``. Both come from inner products over one cycle
``⟨f, g⟩ = ∫_T f g dt`` (Eq. 4–5)::

    C_lv = √(2/T) ⟨C_l, ẏ⟩/√⟨ẏ, ẏ⟩,      C_la = √(2/T) ⟨C_l, ÿ⟩/√⟨ÿ, ÿ⟩

004 prints the factor as ``2/T``, which is not dimensionless with integral inner products:
for ``C_l = C_lv cos ωt`` and ``ẏ = A cos ωt``, ``⟨C_l, ẏ⟩/√⟨ẏ, ẏ⟩ = C_lv √(T/2)``, so
the factor is ``√(2/T)``. The cycles are the intervals between successive upward zero
crossings of ``y`` (located by linear interpolation); the integrals run over exactly those
intervals (trapezoid rule, the end segments interpolated); ``ẏ`` and ``ÿ`` are central
differences of ``y`` (004: "twice differentiating the filtered position signal"), whose
phase is exact and whose gain cancels in the normalised products.

From the coefficients (Eq. 6, 7, 30, 33)::

    C_m = −C_la ½ρLDU²/(ω² y_0 ρπD²L/4) = −2 C_la U²/(π D ω² y_0)     (added mass)
    C_m = m*(ω_n²/ω² − 1)                                           (from the frequency)
    ζ   = ρ L D U² C_lv/(4 ω y_0 ω_n M) = F_0 sin φ/(2 y_0 ω ω_n M)      (energy, Eq. 7)
    ζ   = tan φ (ω_n² − ω²)/(2 ω ω_n)                                 (phase, Eq. 30)
    ω_a = ω_n √(m*/(m* + C_m))                                       (Eq. 33)

with ``M = m* ρ ∀`` the simulated mass and ``ω_n`` its natural frequency in air. The
amplitude ratio is ``A/D = y_0/D`` with ``y_0 = √((2/T)⟨y, y⟩)``; the nominal reduced
velocity ``V_rn = 2πU/(ω_n D)``.

The record of each batch member is cut into its own cycles, so the per-cycle functions take
one member's record ``(N,)``; :func:`viv_coefficients` runs them member by member.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass

import numpy as np

from hybridlab.analysis.criteria import CriteriaSet, register
from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError, HybridlabError
from hybridlab.units import parse_quantity


def upward_crossings(y: np.ndarray, dt: float) -> np.ndarray:
    """Times (s, from the first sample) of the upward zero crossings of ``y``."""
    y = np.asarray(y, dtype=float)
    i = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))
    return (i + y[i] / (y[i] - y[i + 1])) * dt


def _integral(f: np.ndarray, dt: float, t0: float, t1: float) -> float:
    """``∫_{t0}^{t1} f dt`` of a sampled ``f`` (trapezoid, ends linearly interpolated)."""
    i0, i1 = math.ceil(t0 / dt), math.floor(t1 / dt)
    fa = np.interp(t0, (i0 - 1) * dt + np.array([0.0, dt]), f[i0 - 1 : i0 + 1])
    fb = np.interp(t1, i1 * dt + np.array([0.0, dt]), f[i1 : i1 + 2])
    inner = np.trapezoid(f[i0 : i1 + 1], dx=dt) if i1 > i0 else 0.0
    return float(inner + 0.5 * (fa + f[i0]) * (i0 * dt - t0) + 0.5 * (f[i1] + fb) * (t1 - i1 * dt))


@dataclass(frozen=True)
class CycleCoefficients:
    """Per-cycle results of :func:`lift_coefficients`, each ``(cycles,)``.

    Attributes
    ----------
    start, period
        Start time (s) and length ``T`` (s) of each cycle.
    amplitude
        ``y_0 = √((2/T)⟨y, y⟩)`` (m).
    c_lv, c_la
        The lift coefficients in phase with velocity and with acceleration (–), Eq. 4–5.
    """

    start: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    c_lv: np.ndarray
    c_la: np.ndarray

    @property
    def frequency(self) -> np.ndarray:
        """``ω = 2π/T`` (rad/s)."""
        return 2.0 * np.pi / self.period

    @property
    def phase(self) -> np.ndarray:
        """``φ`` of the lift ahead of the displacement (rad): ``atan2(C_lv, −C_la)``."""
        return np.arctan2(self.c_lv, -self.c_la)


def lift_coefficients(c_l: np.ndarray, y: np.ndarray, dt: float) -> CycleCoefficients:
    """004 Eq. (3)–(5) per cycle of ``y`` (module docstring).

    Parameters
    ----------
    c_l
        Lift coefficient ``C_l(t)`` (–), or any force (the coefficients are then in its unit).
    y
        Cross-flow displacement (m) at the same samples.
    dt
        Sampling interval (s).
    """
    c_l = np.asarray(c_l, dtype=float)
    y = np.asarray(y, dtype=float)
    if c_l.shape != y.shape or y.ndim != 1 or y.size < 8:
        raise HybridlabError("lift_coefficients: c_l and y must be records (N,) of one length")
    yd = np.gradient(y, dt)
    ydd = np.gradient(yd, dt)
    crossings = upward_crossings(y - np.mean(y), dt)
    crossings = crossings[(crossings > 2 * dt) & (crossings < (y.size - 3) * dt)]
    rows = []
    for t0, t1 in itertools.pairwise(crossings):
        period = t1 - t0
        vv = _integral(yd * yd, dt, t0, t1)
        aa = _integral(ydd * ydd, dt, t0, t1)
        scale = math.sqrt(2.0 / period)
        rows.append((
            t0, period, math.sqrt(2.0 / period * _integral(y * y, dt, t0, t1)),
            scale * _integral(c_l * yd, dt, t0, t1) / math.sqrt(vv),
            scale * _integral(c_l * ydd, dt, t0, t1) / math.sqrt(aa),
        ))  # fmt: skip
    if not rows:
        raise HybridlabError("lift_coefficients: the record holds no complete cycle")
    out = np.array(rows).T
    return CycleCoefficients(*out)


def dynamic_force(density: float, towing_speed: float, diameter: float, span: float) -> float:
    """``q = ½ ρ L D U²`` (N), the force that makes a lift coefficient."""
    return 0.5 * density * span * diameter * towing_speed**2


def added_mass_from_lift(
    c_la: np.ndarray, omega: np.ndarray, amplitude: np.ndarray, towing_speed: float,
    diameter: float,
) -> np.ndarray:  # fmt: skip
    """004 Eq. (6): ``C_m = −2 C_la U²/(π D ω² y_0)`` (–)."""
    return -2.0 * c_la * towing_speed**2 / (np.pi * diameter * omega**2 * amplitude)


def added_mass_from_frequency(
    omega: np.ndarray, natural_frequency: float, mass_ratio: float
) -> np.ndarray:
    """004 Eq. (6), free vibration: ``C_m = m*(ω_n²/ω² − 1)`` (–)."""
    return mass_ratio * (natural_frequency**2 / np.asarray(omega) ** 2 - 1.0)


def damping_from_energy(
    force_in_phase_with_velocity: np.ndarray, omega: np.ndarray, amplitude: np.ndarray,
    natural_frequency: float, mass: float,
) -> np.ndarray:  # fmt: skip
    """004 Eq. (7): ``ζ = F_0 sin φ/(2 y_0 ω ω_n M)`` (–).

    ``F_0 sin φ`` (N) is the force in phase with velocity, ``C_lv q`` for a lift.
    """
    return force_in_phase_with_velocity / (2.0 * amplitude * omega * natural_frequency * mass)


def damping_from_phase(
    phase: np.ndarray, omega: np.ndarray, natural_frequency: float
) -> np.ndarray:
    """004 Eq. (30) solved for ζ: ``ζ = tan φ (ω_n² − ω²)/(2 ω ω_n)`` (–)."""
    w = np.asarray(omega, dtype=float)
    return np.tan(phase) * (natural_frequency**2 - w**2) / (2.0 * w * natural_frequency)


def frequency_in_water(natural_frequency: float, mass_ratio: float, added_mass: float) -> float:
    """004 Eq. (33): ``ω_a = ω_n √(m*/(m* + C_m))`` (rad/s)."""
    return natural_frequency * math.sqrt(mass_ratio / (mass_ratio + added_mass))


# --------------------------------------------------------------------- a force-feedback result


def _member_values(result: Result) -> list[dict[str, float]]:
    """Per member: the values of the resolved configuration post-processing needs (SI); a
    value the configuration does not give and that has no default is absent."""
    try:
        config = tomllib.loads(result.config)
    except tomllib.TOMLDecodeError as err:
        raise DataFileError(f"the result's configuration is not valid TOML ({err})") from None
    b = result.batch
    vd = config.get("virtual_dynamics", {})
    lab = config.get("lab", {})
    spec = config.get("specimen", {})
    run = config.get("run", {})

    def pick(table: dict, key: str, kind: str, default: float | None) -> list[float | None]:
        if key not in table:  # the default, in SI
            return [default] * b
        value = table[key]
        values = value if isinstance(value, list) else [value] * b
        return [None if v is None else parse_quantity(v, kind, key) for v in values]

    columns = {
        "mass_ratio": pick(vd, "mass_ratio", "dimensionless", 4.0),
        "natural_frequency": pick(vd, "natural_frequency", "angular_frequency", None),
        "diameter": pick(vd, "diameter", "length", 0.0762),
        "span": pick(vd, "span", "length", 0.6),
        "density": pick(vd, "density", "density", 1000.0),
        "cylinder_mass": pick(lab, "cylinder_mass", "mass", None),
        "towing_speed": pick(spec, "towing_speed", "velocity", None),
        "added_mass_coefficient": pick(spec, "added_mass_coefficient", "dimensionless", 1.0),
        "dt": pick(run, "dt", "time", 1e-3),
    }
    reduced = pick(vd, "reduced_velocity", "dimensionless", None)
    rows = [{k: x for k, v in columns.items() if (x := v[i]) is not None} for i in range(b)]
    for row, v_rn in zip(rows, reduced, strict=True):
        if "natural_frequency" not in row and v_rn is not None and "towing_speed" in row:
            row["natural_frequency"] = 2 * math.pi * row["towing_speed"] / (v_rn * row["diameter"])
    return rows


def viv_coefficients(result: Result, window: float = 0.5) -> dict[str, np.ndarray]:
    """The VIV coefficients of every batch member of a force-feedback result, ``(B,)`` each.

    Means over the cycles of the last ``window`` fraction of the record. With a fluid
    (``[specimen]``) the lift is the load-cell force with the cylinder's inertial force
    added back (004 Eq. 18, ``F_w = F_k + M_c ÿ``); in air (frequency-response tests) the
    force is the software force (sampled at mid-sample, moved to the displacement's
    samples). Keys: ``A_D``, ``omega``, ``omega_ratio`` (``ω/ω_n``), ``omega_water_ratio``
    (``ω/ω_a``, Eq. 33 with the fluid's potential ``C_M``), ``V_rn``, ``C_lv``, ``C_la``,
    ``C_m`` (from ``C_la``) and ``C_m_frequency`` (Eq. 6), ``zeta_energy``, ``zeta_phase``
    and standard deviations over the cycles (``*_std``); in air (no flow) only ``A_D``,
    ``omega``, ``omega_ratio``, ``zeta_energy`` (with its ``_std``) and ``zeta_phase``.
    """
    if result.method != "force_feedback":
        raise HybridlabError(
            f"--criteria viv needs a force-feedback result, not {result.method!r}"
        )
    y_all = result["cylinder_displacement"]
    members = _member_values(result)
    if any("natural_frequency" not in m for m in members):
        raise DataFileError("the result's configuration does not give the natural frequency")
    fluid = "towing_speed" in members[0]
    keys = ("A_D", "omega", "omega_ratio", "omega_water_ratio", "V_rn", "C_lv", "C_la", "C_m",
            "C_m_frequency", "zeta_energy", "zeta_phase")  # fmt: skip
    out: dict[str, list[float]] = {k: [] for k in keys}
    out.update({f"{k}_std": [] for k in ("A_D", "C_lv", "C_la", "zeta_energy")})
    dt = result.dt
    for b, m in enumerate(members):
        y = np.asarray(y_all[b], dtype=float)
        ok = np.isfinite(y)
        start = int((1.0 - window) * np.count_nonzero(ok))
        y = y[ok][start:]
        if fluid:
            ydd = np.gradient(np.gradient(y, dt), dt)
            force = result["load_cell_force"][b][ok][start:] + m["cylinder_mass"] * ydd
        else:
            f = np.asarray(result["software_force"][b], dtype=float)[ok]
            shifted = np.append(0.5 * (f[:-1] + f[1:]), f[-1])  # to t_{k+1}
            force = shifted[start:]
        cyc = lift_coefficients(force, y, dt)
        wn, ms = m["natural_frequency"], m["mass_ratio"]
        mass = ms * m["density"] * math.pi / 4 * m["diameter"] ** 2 * m["span"]
        zeta_e = damping_from_energy(cyc.c_lv, cyc.frequency, cyc.amplitude, wn, mass)
        zeta_p = damping_from_phase(cyc.phase, cyc.frequency, wn)
        w = float(np.mean(cyc.frequency))
        out["A_D"].append(float(np.mean(cyc.amplitude)) / m["diameter"])
        out["A_D_std"].append(float(np.std(cyc.amplitude)) / m["diameter"])
        out["omega"].append(w)
        out["omega_ratio"].append(w / wn)
        out["zeta_energy"].append(float(np.mean(zeta_e)))
        out["zeta_energy_std"].append(float(np.std(zeta_e)))
        out["zeta_phase"].append(float(np.mean(zeta_p)))
        if fluid:
            q = dynamic_force(m["density"], m["towing_speed"], m["diameter"], m["span"])
            w_a = frequency_in_water(wn, ms, m["added_mass_coefficient"])
            out["omega_water_ratio"].append(w / w_a)
            out["V_rn"].append(2 * math.pi * m["towing_speed"] / (wn * m["diameter"]))
            for key, values in (("C_lv", cyc.c_lv / q), ("C_la", cyc.c_la / q)):
                out[key].append(float(np.mean(values)))
                out[f"{key}_std"].append(float(np.std(values)))
            c_m = added_mass_from_lift(cyc.c_la / q, cyc.frequency, cyc.amplitude,
                                       m["towing_speed"], m["diameter"])  # fmt: skip
            out["C_m"].append(float(np.mean(c_m)))
            out["C_m_frequency"].append(
                float(np.mean(added_mass_from_frequency(cyc.frequency, wn, ms)))
            )
    flow = ("omega_water_ratio", "V_rn", "C_lv", "C_la", "C_m", "C_m_frequency", "C_lv_std",
            "C_la_std")  # fmt: skip
    return {k: np.array(v) for k, v in out.items() if fluid or k not in flow}


VIV_UNITS = {
    "A_D": "1", "A_D_std": "1", "omega": "rad/s", "omega_ratio": "1",
    "omega_water_ratio": "1", "V_rn": "1", "C_lv": "1", "C_lv_std": "1", "C_la": "1",
    "C_la_std": "1", "C_m": "1", "C_m_frequency": "1",
    "zeta_energy": "1", "zeta_energy_std": "1", "zeta_phase": "1",
}  # fmt: skip
VIV_DESCRIPTIONS = {
    "A_D": "amplitude ratio y0/D",
    "A_D_std": "standard deviation of A/D over the cycles",
    "omega": "oscillation frequency",
    "omega_ratio": "oscillation frequency over the natural frequency in air",
    "omega_water_ratio": "oscillation frequency over the frequency in water (Eq. 33, fluid C_M)",
    "V_rn": "nominal reduced velocity 2πU/(ω_n D)",
    "C_lv": "lift coefficient in phase with velocity (Eq. 4)",
    "C_lv_std": "standard deviation of C_lv over the cycles",
    "C_la": "lift coefficient in phase with acceleration (Eq. 5)",
    "C_la_std": "standard deviation of C_la over the cycles",
    "C_m": "added-mass coefficient −2 C_la U²/(π D ω² y0) (Eq. 6)",
    "C_m_frequency": "added-mass coefficient m*(ω_n²/ω² − 1) from the frequency (Eq. 6)",
    "zeta_energy": "damping ratio from the energy (Eq. 7)",
    "zeta_energy_std": "standard deviation of the energy damping over the cycles",
    "zeta_phase": "damping ratio from the phase (Eq. 30)",
}

register(
    CriteriaSet(
        name="viv",
        title="VIV coefficients (004 Eq. 3-7, 30, 33)",
        compute=viv_coefficients,
        units=VIV_UNITS,
        descriptions=VIV_DESCRIPTIONS,
        methods=("force_feedback",),
        note="Means over the cycles of the second half of the record, per batch member.",
    )
)
