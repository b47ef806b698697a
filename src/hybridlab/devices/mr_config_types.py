"""TOML types of the MR specimens with a state: ``[specimen] type = …``.

- ``bingham``: 001 Eq. (1) (the defaults), ``clamp`` a negative Coulomb level at 0, an
  optional current driver (``driver_time_constant``, 0 s: none);
- ``frequency_mr``: 001 Eq. (2)–(3), the Coulomb level lagging the current;
- ``gavin_driven``: the Gavin model of 000 Eq. (4.1)–(4.6) behind the current driver of
  000 Eq. (6.18) (time constant 1/11.36 s by default).

``c2`` (N/A²), ``c1`` and ``gain`` (N/A) are given in SI as plain numbers (the unit
registry has no N/A kind).
"""

from __future__ import annotations

from typing import Any

from hybridlab.devices.config_types import _gavin
from hybridlab.devices.current_driver import POLE_EQ_6_18
from hybridlab.devices.mr_damper import BinghamMRDamper, FrequencyDependentMRDamper
from hybridlab.devices.mr_specimens import DrivenBingham, DrivenGavin, LaggedFrequencyMR
from hybridlab.errors import ConfigError
from hybridlab.registry import PARTS, Context, Field, part

_SMOOTH = {"v_smooth": Field("velocity", 0.0)}


def _pole(time_constant: float, key: str) -> float:
    if not time_constant >= 0:
        raise ConfigError(key, time_constant, "a time constant of 0 s (no driver) or more")
    return 0.0 if time_constant == 0 else 1.0 / time_constant


@part(
    "specimen",
    "bingham",
    {
        "c2": Field("dimensionless", -0.226e3),
        "c1": Field("dimensionless", 2.867e3),
        "c0": Field("force", -0.203e3),
        "damping": Field("damping", 2.11e3),
        "clamp": Field("bool", False),
        "driver_time_constant": Field("time", 0.0),
        **_SMOOTH,
    },
)
def _bingham(v: dict[str, Any], ctx: Context) -> DrivenBingham:
    model = BinghamMRDamper(v["c2"], v["c1"], v["c0"], v["damping"], v_smooth=v["v_smooth"])
    pole = _pole(v["driver_time_constant"], "driver_time_constant")
    return DrivenBingham(model, pole, v["clamp"], ctx.dt)


@part(
    "specimen",
    "frequency_mr",
    {
        "gain": Field("dimensionless", 1.7e3),
        "corner": Field("frequency", 19.35),
        "damping": Field("damping", 2.11e3),
        **_SMOOTH,
    },
)
def _frequency(v: dict[str, Any], ctx: Context) -> LaggedFrequencyMR:
    model = FrequencyDependentMRDamper(
        ctx.dt, v["gain"], v["corner"], v["damping"], v_smooth=v["v_smooth"]
    )
    return LaggedFrequencyMR(model, 0.0, False, ctx.dt)


_GAVIN_FIELDS = {k: f for k, f in PARTS["specimen"]["gavin"].fields.items() if k != "type"}
_GAVIN_FIELDS.pop("current", None)


@part(
    "specimen",
    "gavin_driven",
    {**_GAVIN_FIELDS, "driver_time_constant": Field("time", 1.0 / POLE_EQ_6_18)},
)
def _gavin_driven(v: dict[str, Any], ctx: Context) -> DrivenGavin:
    tau = v.pop("driver_time_constant")
    model = _gavin(v, ctx)
    v["driver_time_constant"] = tau
    return DrivenGavin(model, _pole(tau, "driver_time_constant"), False, ctx.dt)
