"""TOML types of multi-actuator tests: ``[setup] type = …`` and their ``[lab] type = …``.

Setups (:mod:`hybridlab.plants.coupler`):

- ``two_actuator_coupler``: the maRTHS coupler, ``lever`` (``d_v``), ``angle`` (``α₂``,
  degrees; ``α₁ = −α₂``), ``inverse = "exact" | "package"``;
- ``rigid_link``: the general setup, per actuator ``attachments`` ``[r_x, r_y]`` (m),
  ``directions`` ``[e_x, e_y]`` and ``lengths`` (m, ``"inf"`` for a projected link) and
  the trial ``dofs`` (of ``x``, ``y``, ``theta``);
- ``identity``: one actuator per trial DOF (``actuators``).

Labs (:mod:`hybridlab.plants.mimo`):

- ``marths``: the benchmark's 2 × 2 plant; ``noise`` on or off (power ``noise_power`` in
  mm²·s, ``σ = √(power/dt)``), ``seeds`` of the two sensor channels (the package's
  ``[123, 123]``: the same noise on both); ``trial`` 0 is the nominal plant, trial ``t ≥ 1``
  the plant with the nine root scales ``1 + σ_j z_j``, ``z`` the nine standard normals of
  ``numpy.random.default_rng([trial_seed, t])`` (or ``root_scales`` given directly);
- ``ideal_actuators``: ``actuators`` ideal channels, ``y_{k+1} = u_k``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.plants.coupler import (
    MARTHS_ANGLE,
    MARTHS_LEVER,
    IdentitySetup,
    RigidLinkSetup,
    TwoActuatorCoupler,
)
from hybridlab.plants.mimo import (
    MARTHS_NOISE_POWER,
    MARTHS_SIGMAS,
    MimoPlant,
    marths_plant,
)
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import Context, Field, part


@part(
    "setup",
    "two_actuator_coupler",
    {
        "lever": Field("length", MARTHS_LEVER),
        "angle": Field("dimensionless", math.degrees(MARTHS_ANGLE)),
        "inverse": Field("str", "package", choices=("exact", "package")),
    },
)
def _coupler(v: dict[str, Any], ctx: Context) -> TwoActuatorCoupler:
    a = math.radians(v["angle"])
    return TwoActuatorCoupler(v["lever"], (-a, a), v["inverse"])


def _pairs(key: str, value: Any, n: int | None) -> list[list[float]]:
    if not isinstance(value, list) or not all(
        isinstance(r, list) and len(r) == 2 and all(isinstance(x, int | float) for x in r)
        for r in value
    ):
        raise ConfigError(key, value, "a list of [x, y] pairs, one per actuator")
    if n is not None and len(value) != n:
        raise ConfigError(key, value, f"{n} pairs, one per actuator")
    return [[float(x) for x in r] for r in value]


@part(
    "setup",
    "rigid_link",
    {
        "attachments": Field("table"),
        "directions": Field("table"),
        "lengths": Field("table"),
        "dofs": Field("table", ["x", "theta"]),
    },
)
def _rigid_link(v: dict[str, Any], ctx: Context) -> RigidLinkSetup:
    r = _pairs("setup.attachments", v["attachments"], None)
    e = _pairs("setup.directions", v["directions"], len(r))
    lengths = v["lengths"]
    if not isinstance(lengths, list) or len(lengths) != len(r):
        raise ConfigError("setup.lengths", lengths, f"{len(r)} lengths (m, or 'inf')")
    parsed = [math.inf if x == "inf" else x for x in lengths]
    if not all(isinstance(x, int | float) for x in parsed):
        raise ConfigError("setup.lengths", lengths, "lengths in m, or 'inf'")
    dofs = v["dofs"]
    if not isinstance(dofs, list) or not all(isinstance(d, str) for d in dofs):
        raise ConfigError("setup.dofs", dofs, "a list of x, y, theta")
    return RigidLinkSetup(r, e, [float(x) for x in parsed], dofs)


@part("setup", "identity", {"actuators": Field("int", 1)})
def _identity(v: dict[str, Any], ctx: Context) -> IdentitySetup:
    return IdentitySetup(v["actuators"])


def trial_scales(trial: int, seed: int) -> np.ndarray:
    """The nine root scales of trial ``trial`` (module docstring; 1 for trial 0)."""
    if trial < 0:
        raise ConfigError("lab.trial", trial, "0 (nominal) or a positive trial number")
    if trial == 0:
        return np.ones(9)
    z = np.random.default_rng([seed, trial]).standard_normal(9)
    return 1.0 + np.array(MARTHS_SIGMAS) * z


@part(
    "lab",
    "marths",
    {
        "noise": Field("bool", True),
        "noise_power": Field("dimensionless", MARTHS_NOISE_POWER),
        "seeds": Field("int", [123, 123], many=True),
        "trial": Field("int", 0),
        "trial_seed": Field("int", 2023),
        "root_scales": Field("dimensionless", None, many=True),
    },
)
def _marths_lab(v: dict[str, Any], ctx: Context) -> VirtualLab:
    if not v["noise_power"] >= 0:
        raise ConfigError("lab.noise_power", v["noise_power"], "a noise power of 0 or more")
    sigma = math.sqrt(v["noise_power"] / ctx.dt) * 1e-3 if v["noise"] else 0.0
    scales = v["root_scales"]
    if scales is None:
        scales = trial_scales(v["trial"], v["trial_seed"])
    elif len(scales) != 9 or np.any(np.asarray(scales) <= 0):
        raise ConfigError("lab.root_scales", list(scales), "nine positive root scales")
    seeds = list(v["seeds"])
    if len(seeds) != 2:
        raise ConfigError("lab.seeds", seeds, "two seeds, one per sensor channel")
    plant = marths_plant(ctx.dt, scales, (sigma, sigma), seeds)
    return VirtualLab(plant)


@part("lab", "ideal_actuators", {"actuators": Field("int", 2)})
def _ideal_actuators(v: dict[str, Any], ctx: Context) -> VirtualLab:
    n = v["actuators"]
    if n < 1:
        raise ConfigError("lab.actuators", n, "one actuator or more")
    plant = MimoPlant(
        np.zeros((0, 0)),
        np.zeros((0, n)),
        np.zeros((n, 0)),
        ctx.dt,
        d=np.eye(n),
        title=f"{n} ideal actuators",
    )
    return VirtualLab(plant)
