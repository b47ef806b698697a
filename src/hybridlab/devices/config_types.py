"""TOML types of the specimen: ``[specimen] type = …``.

``gavin`` (000 Eq. 4.1–4.6, the parameter sets of Eq. 4.5 or 4.6 or custom values),
``viscous`` (``f = c ẋ``), ``linear_spring`` (``f = k x``) and ``kelvin_voigt``
(``f = k x + c ẋ``, ``c`` given or ``2ζ√(k m)`` from a damping ratio and a mass).
``current`` is the constant coil current commanded to an MR damper (A).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hybridlab.devices.fluid_dampers import ShockAbsorber, TaylorDamper
from hybridlab.devices.friction import CoulombFriction
from hybridlab.devices.hysteretic import Bilinear, BoucWen
from hybridlab.devices.mr_damper import GavinMRDamper
from hybridlab.devices.specimen import KelvinVoigt, LinearSpring
from hybridlab.devices.viscous import LinearViscousDamper
from hybridlab.devices.wake_oscillator import WakeOscillator
from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field, part

_CURRENT = {"current": Field("current", 0.0)}


@part(
    "specimen",
    "gavin",
    {
        "parameters": Field("str", "eq_4_6", choices=("eq_4_5", "eq_4_6", "custom")),
        "f0_a": Field("dimensionless", None),
        "f0_b": Field("force", None),
        "d0": Field("length", None),
        "v0": Field("velocity", None),
        "k0": Field("stiffness", None),
        "c0": Field("damping", None),
        **_CURRENT,
    },
)
def _gavin(v: dict[str, Any], ctx: Context) -> GavinMRDamper:
    base = GavinMRDamper.eq_4_5() if v["parameters"] == "eq_4_5" else GavinMRDamper.eq_4_6()
    params = {}
    for name in ("f0_a", "f0_b", "d0", "v0", "k0", "c0"):
        given = v[name]
        if given is None:
            if v["parameters"] == "custom":
                raise ConfigError(name, "(missing)", "a value (parameters='custom')")
            given = float(getattr(base, name))
        params[name] = given
        v[name] = given
    for name in ("d0", "v0"):
        if not np.all(np.asarray(params[name]) > 0):
            raise ConfigError(name, params[name], "a positive value")
    return GavinMRDamper(**params)


@part("specimen", "viscous", {"damping": Field("damping"), **_CURRENT})
def _viscous(v: dict[str, Any], ctx: Context) -> LinearViscousDamper:
    return LinearViscousDamper(v["damping"])


@part("specimen", "linear_spring", {"stiffness": Field("stiffness")})
def _spring(v: dict[str, Any], ctx: Context) -> LinearSpring:
    return LinearSpring(v["stiffness"])


@part(
    "specimen",
    "kelvin_voigt",
    {
        "stiffness": Field("stiffness"),
        "damping": Field("damping", None),
        "damping_ratio": Field("ratio", None),
        "mass": Field("mass", None),
    },
)
def _kelvin_voigt(v: dict[str, Any], ctx: Context) -> KelvinVoigt:
    if (v["damping"] is None) == (v["damping_ratio"] is None):
        raise ConfigError("damping", v["damping"], "either damping or damping_ratio (one)")
    if v["damping"] is not None:
        return KelvinVoigt(v["stiffness"], v["damping"])
    if v["mass"] is None or not v["mass"] > 0:
        raise ConfigError("mass", v["mass"], "a positive mass for damping_ratio")
    damping = 2.0 * v["damping_ratio"] * np.sqrt(v["stiffness"] * v["mass"])
    return KelvinVoigt(v["stiffness"], damping)


@part(
    "specimen",
    "wake_oscillator",
    {
        "towing_speed": Field("velocity", 0.25),
        "diameter": Field("length", 0.0762),
        "span": Field("length", 0.6),
        "density": Field("density", 1000.0),
        "strouhal": Field("dimensionless", 0.2),
        "epsilon": Field("dimensionless", 0.3),
        "coupling": Field("dimensionless", 12.0),
        "drag_coefficient": Field("dimensionless", 2.0),
        "added_mass_coefficient": Field("dimensionless", 1.0),
        "lift_coefficient": Field("dimensionless", 0.6),
        "initial_wake": Field("dimensionless", 2.0),
    },
)
def _wake_oscillator(v: dict[str, Any], ctx: Context) -> WakeOscillator:
    """Facchinetti's wake oscillator (``devices/wake_oscillator.py``), 004's towing case."""
    return WakeOscillator(**{k: val for k, val in v.items() if k != "type"})


@part("specimen", "taylor_damper", {"c": Field("damping"), "alpha": Field("dimensionless", 1.0)})
def _taylor(v: dict[str, Any], ctx: Context) -> TaylorDamper:
    """Taylor fluid damper ``F = C |v|^α sgn v`` (``c``: the force at 1 m/s)."""
    return TaylorDamper(v["c"], v["alpha"])


@part(
    "specimen",
    "shock_absorber",
    {
        "c_positive": Field("damping"),
        "c_negative": Field("damping"),
        "alpha": Field("dimensionless", 1.0),
    },
)
def _shock(v: dict[str, Any], ctx: Context) -> ShockAbsorber:
    """Asymmetric shock absorber (003 Fig. 11(a)); ``c_±``: the forces at ±1 m/s."""
    return ShockAbsorber(v["c_positive"], v["c_negative"], v["alpha"])


@part(
    "specimen",
    "coulomb_friction",
    {"force": Field("force"), "regularisation_velocity": Field("velocity", 1e-3)},
)
def _coulomb(v: dict[str, Any], ctx: Context) -> CoulombFriction:
    """Coulomb friction ``F_c tanh(v / v_r)``."""
    return CoulombFriction(v["force"], v["regularisation_velocity"])


_HYSTERETIC = {
    "stiffness": Field("stiffness"),
    "yield_displacement": Field("length"),
    "post_yield_ratio": Field("ratio", 0.02),
}


@part(
    "specimen",
    "bouc_wen",
    {
        **_HYSTERETIC,
        "a": Field("dimensionless", 1.0),
        "beta": Field("dimensionless", 0.5),
        "gamma": Field("dimensionless", 0.5),
        "n": Field("dimensionless", 2.0),
    },
)
def _bouc_wen(v: dict[str, Any], ctx: Context) -> BoucWen:
    """Bouc–Wen hysteretic spring (``devices/hysteretic.py``)."""
    if not v["yield_displacement"] > 0:
        raise ConfigError("yield_displacement", v["yield_displacement"], "a positive length")
    return BoucWen(v["stiffness"], v["yield_displacement"], v["post_yield_ratio"], v["a"],
                   v["beta"], v["gamma"], v["n"])  # fmt: skip


@part("specimen", "bilinear", _HYSTERETIC)
def _bilinear(v: dict[str, Any], ctx: Context) -> Bilinear:
    """Bilinear elasto-plastic spring with kinematic hardening (``devices/hysteretic.py``)."""
    if not v["yield_displacement"] > 0:
        raise ConfigError("yield_displacement", v["yield_displacement"], "a positive length")
    return Bilinear(v["stiffness"], v["yield_displacement"], v["post_yield_ratio"])
