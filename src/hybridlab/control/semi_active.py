"""Semi-active control laws for an MR damper: from measurements to a command current.

Each tick a law computes a desired damper force ``f_d`` from what is measured — the
damper stroke ``x`` and velocity ``ẋ`` (relative to the ground), the ground acceleration
``z̈`` and the measured damper force ``f`` — and turns it into a command current through an
inverse MR model (:mod:`hybridlab.control.mr_inverse`) or the clipped-optimal switch. The
damper force acts on the structure as ``m ẍ + c ẋ + k x + f = −m z̈``.

Laws (``[control_law] type = …``):

- ``passive``: a constant current (001 "0A" and constant currents);
- ``pns`` / ``viscous``: pseudo-negative stiffness, 000 Eq. (6.1) ``f_c = K_D x + C_D ẋ``
  with the semi-active constraint Eq. (6.16): ``f_d = f_c`` if ``f_c ẋ > 0`` else 0 — the
  inverse model then gives 0 A, so the device's minimum (0 A) force stands in for zero;
  ``viscous`` is ``K_D = 0`` (001's viscous-damping reference);
- ``skyhook``: ``f_d = c_sky (ẋ + ż)`` where it dissipates (absolute velocity, ``ż``
  estimated);
- ``lqr``: ``f_d = −G [x, ẋ, ż, z̈]`` (001 §3.1; LQR1 uses ``[x, ẋ]``, LQR2 the ground-
  motion filter states, Eq. 5–10), plus the restoring-force feed-forward
  ``c ż + k z`` of 001 Eq. (13) when ``restoring = true`` (LQR3);
- ``energy``: 001 Eq. (14)–(15), ``f_d = λ √(½ m ẋ² + ½ k x²) sign(ẋ)`` (EF1), plus the
  restoring force when ``restoring = true`` (EF2);
- ``square``: a square-wave current (the driver test of 000 §6.5.2).

``clipped = true`` replaces the inverse model by the clipped-optimal switch of Dyke et al.
(1996), ``I = I_max H((f_d − f) f)``. The command current is then passed through the
proper inverse of the current driver when ``driver_time_constant > 0`` and clipped to
``[0, I_max]`` (0–4.5 A by default, 000 Table 2).

**State estimation.** The ground velocity ``ż`` and displacement ``z`` are not measured:
they are integrated from the measured ground acceleration by leaky integrators
``ż' = z̈ − ω_hp ż`` (a first-order high-pass at ``ω_hp`` against drift), trapezoidal rule.

:func:`lqr_design` gives the gains ``G`` through scipy's continuous Riccati solver, with
the outputs ``Y = [x, ẋ, ẍ + z̈]`` and ``J = ½∫(Yᵀ Q Y + r u²) dt`` (001 Eq. (9)–(10)); with
a ground-motion filter (001 Eq. (5)–(7)) the state is ``[x, ẋ, ż, z̈]``. 001 Eq. (8)–(9) as
printed are garbled (B′ has 5 entries for 4 states, D′ 4 for 3 outputs); the matrices here
are the consistent ones (``docs/semi_active.md``). :func:`dlqr_design` is the
discrete-time counterpart.

Each law is a kind that declares itself (:mod:`hybridlab.control.law_kind`): a
:class:`SemiActiveLaw` subclass with its TOML ``type``, its named fields with units and
its kernel; :func:`law_current` runs the common estimator and then the kind's kernel
through the dispatch generated here over every declared kind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from scipy.linalg import solve_continuous_are, solve_discrete_are

from hybridlab.control.law_kind import (
    LAWS,
    Q_FORM,
    STATE_SIZE,
    Q,
    S,
    SemiActiveLaw,
    law,
)
from hybridlab.control.mr_inverse import (
    BINGHAM_INVERSE,
    INVERSE_KINDS,
    driver_compensation,
    inverse_bingham,
    inverse_gavin,
)
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.registry import Context, Field, part


@njit(cache=True)
def law_reset(q: np.ndarray, s: np.ndarray) -> None:
    """Estimates and filters at rest."""
    s[:STATE_SIZE] = 0.0


@njit(cache=True)
def to_current(
    q: np.ndarray, s: np.ndarray, desired: float, x: float, v: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """``(I, f_d)``: the current for the desired force ``f_d`` (N) through the clipped-
    optimal switch or the inverse model, then the driver compensation, in ``[0, I_max]``."""
    i_max = q[Q.i_max]
    if q[Q.clipped] > 0.0:  # Dyke et al. (1996)
        current = i_max if (desired - f) * f > 0.0 else 0.0
    else:
        m = Q.model
        if int(q[Q.inverse]) == BINGHAM_INVERSE:
            current = inverse_bingham(q[m : m + 4], desired, v, i_max)
        else:
            current = inverse_gavin(q[m : m + 6], desired, x, v, i_max)
    current = driver_compensation(
        current, s[S.driver : S.driver + 1], q[Q.driver_pole], q[Q.roll_off], q[Q.dt]
    )
    return min(max(current, 0.0), i_max), desired


@njit(cache=True)
def restoring_force(q: np.ndarray, s: np.ndarray, at: int) -> float:
    """``c ż + k z`` (001 Eq. (13)) from the fields ``stiffness, damping, restoring`` from
    index ``at``, or 0 when ``restoring`` is off."""
    if q[at + 2] > 0.0:
        return q[at + 1] * s[S.ground_velocity] + q[at] * s[S.ground_displacement]
    return 0.0


PLANT = (("stiffness", "N/m"), ("damping", "N·s/m"), ("restoring", "1"))
"""The fields of the restoring-force feed-forward, in the order of :func:`restoring_force`."""


class _Plant:
    """The isolated mass's model of a law with the restoring-force feed-forward."""

    stiffness: float
    damping: float
    restoring: bool

    def plant(self) -> list[float]:
        """``k``, ``c`` and the flag, as :data:`PLANT`."""
        return [self.stiffness, self.damping, float(self.restoring)]


# ----------------------------------------------------------------------------- passive

PASSIVE = (("current", "A"),)
P_ = offsets(PASSIVE, Q_FORM)


@njit(cache=True)
def passive_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """A constant current in ``[0, I_max]``."""
    return min(max(q[P_.current], 0.0), q[Q.i_max]), 0.0


@law("passive", PASSIVE, current=passive_current)
@dataclass
class PassiveLaw(SemiActiveLaw):
    """A constant ``current`` (A) (001 "0A" and constant currents)."""

    current: float = 0.0

    def values(self) -> list[float]:
        """The current."""
        return [self.current]


# ----------------------------------------------------------------------------- square

SQUARE = (("low", "A"), ("high", "A"), ("frequency", "Hz"))
W = offsets(SQUARE, Q_FORM)


@njit(cache=True)
def square_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """``high`` in the first half of each period of ``1/frequency``, else ``low``."""
    phase = (k * q[Q.dt] * q[W.frequency]) % 1.0
    return (q[W.high] if phase < 0.5 else q[W.low]), 0.0


@law("square", SQUARE, current=square_current)
@dataclass
class SquareWave(SemiActiveLaw):
    """A square-wave current between ``low`` and ``high`` (A) at ``frequency`` (Hz)."""

    low: float = 0.0
    high: float = 0.0
    frequency: float = 1.0

    def values(self) -> list[float]:
        """``low``, ``high``, ``frequency``."""
        return [self.low, self.high, self.frequency]


# ----------------------------------------------------------------------------- pns

PNS = (("k_d", "N/m"), ("c_d", "N·s/m"))
N_ = offsets(PNS, Q_FORM)


@njit(cache=True)
def pns_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """000 Eq. (6.1) ``f_c = K_D x + C_D ẋ`` under the constraint Eq. (6.16)."""
    desired = q[N_.k_d] * x + q[N_.c_d] * v
    if desired * v <= 0.0:  # 000 Eq. (6.16)
        desired = 0.0
    return to_current(q, s, desired, x, v, f)


@law("pns", PNS, current=pns_current)
@dataclass
class PseudoNegativeStiffness(SemiActiveLaw):
    """Pseudo-negative stiffness ``k_d`` (N/m) and damping ``c_d`` (N·s/m); the viscous
    reference is ``k_d = 0``."""

    k_d: float = 0.0
    c_d: float = 0.0

    def values(self) -> list[float]:
        """``K_D``, ``C_D``."""
        return [self.k_d, self.c_d]


# ----------------------------------------------------------------------------- skyhook

SKYHOOK = (("c_sky", "N·s/m"),)
K_ = offsets(SKYHOOK, Q_FORM)


@njit(cache=True)
def skyhook_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """``f_d = c_sky (ẋ + ż)`` where it dissipates."""
    va = v + s[S.ground_velocity]
    desired = q[K_.c_sky] * va if va * v > 0.0 else 0.0
    return to_current(q, s, desired, x, v, f)


@law("skyhook", SKYHOOK, current=skyhook_current)
@dataclass
class Skyhook(SemiActiveLaw):
    """Skyhook damping ``c_sky`` (N·s/m) on the absolute velocity."""

    c_sky: float = 0.0

    def values(self) -> list[float]:
        """``c_sky``."""
        return [self.c_sky]


# ----------------------------------------------------------------------------- lqr

LQR = (*PLANT, ("gains", "N/m, N·s/m, N·s/m, N·s²/m", 4))
G_ = offsets(LQR, Q_FORM)


@njit(cache=True)
def lqr_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """``f_d = −G [x, ẋ, ż, z̈]`` plus the restoring force when it is on."""
    restoring = restoring_force(q, s, G_.stiffness)
    g, zv = G_.gains, s[S.ground_velocity]
    desired = -(q[g] * x + q[g + 1] * v + q[g + 2] * zv + q[g + 3] * ag) + restoring
    return to_current(q, s, desired, x, v, f)


@law("lqr", LQR, current=lqr_current)
@dataclass
class LQRLaw(_Plant, SemiActiveLaw):
    """LQR ``f_d = −G X`` (001 §3.1), ``gains`` padded to ``[x, ẋ, ż, z̈]``, with the
    restoring force of the isolated mass (``stiffness`` N/m, ``damping`` N·s/m) when
    ``restoring``."""

    gains: Sequence[float] = (0.0,) * 4
    stiffness: float = 0.0
    damping: float = 0.0
    restoring: bool = False

    def values(self) -> list[float | Sequence[float]]:
        """The plant, then ``G``."""
        return [*self.plant(), self.gains]


# ----------------------------------------------------------------------------- energy

ENERGY = (*PLANT, ("lam", "N/√J"), ("mass", "kg"))
E_ = offsets(ENERGY, Q_FORM)


@njit(cache=True)
def energy_current(
    q: np.ndarray, s: np.ndarray, k: int, x: float, v: float, ag: float, f: float
) -> tuple[float, float]:  # fmt: skip
    """001 Eq. (14)–(15): ``f_d = λ √(½ m ẋ² + ½ k x²) sign(ẋ)``, plus the restoring force
    when it is on."""
    restoring = restoring_force(q, s, E_.stiffness)
    energy = 0.5 * q[E_.mass] * v * v + 0.5 * q[E_.stiffness] * x * x
    sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    desired = q[E_.lam] * math.sqrt(energy) * sgn + restoring
    return to_current(q, s, desired, x, v, f)


@law("energy", ENERGY, current=energy_current)
@dataclass
class EnergyLaw(_Plant, SemiActiveLaw):
    """Energy-function control (001 Eq. (14)–(15)): ``lam`` ``λ`` (N/√J) on the energy of
    the isolated mass (``mass`` kg, ``stiffness`` N/m), with its restoring force
    (``damping`` N·s/m) when ``restoring``."""

    lam: float = 0.0
    mass: float = 1.0
    stiffness: float = 0.0
    damping: float = 0.0
    restoring: bool = False

    def values(self) -> list[float]:
        """The plant, then ``λ`` and ``m``."""
        return [*self.plant(), self.lam, self.mass]


_dispatch = LAWS.generate(__file__)
control_law_current = _dispatch.control_law_current


@njit(cache=True)
def law_current(
    k: int, q: np.ndarray, s: np.ndarray, x: float, v: float, ag: float, f_meas: float
) -> tuple[float, float]:  # fmt: skip
    """Tick ``k``: ``(command current (A), desired force (N))`` (module docstring): the
    estimator, then the kind's kernel through the generated dispatch."""
    dt = q[Q.dt]
    # state estimation: leaky integration of the measured ground acceleration
    hp = q[Q.hp]
    zv_old = s[S.ground_velocity]
    s[S.ground_velocity] = (
        (1.0 - 0.5 * hp * dt) * s[S.ground_velocity] + 0.5 * dt * (ag + s[S.previous_ag])
    ) / (1.0 + 0.5 * hp * dt)
    s[S.ground_displacement] = (
        (1.0 - 0.5 * hp * dt) * s[S.ground_displacement]
        + 0.5 * dt * (s[S.ground_velocity] + zv_old)
    ) / (1.0 + 0.5 * hp * dt)
    s[S.previous_ag] = ag
    return control_law_current(int(q[Q.law]), q, s, k, x, v, ag, f_meas)


# ----------------------------------------------------------------------------- design


def sdof_lqr_model(
    mass: float, stiffness: float, damping: float, ground_filter: tuple[float, float] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C, D`` of the isolated mass for the LQR of 001 §3.1.

    State ``[x, ẋ]`` (LQR1) or, with ``ground_filter = (f_g (Hz), h_g)``, ``[x, ẋ, ż, z̈]``
    with the filter of 001 Eq. (5)–(7) on the ground velocity; input the damper force ``u``
    (N); outputs ``Y = [x, ẋ, ẍ + z̈]`` (the absolute acceleration, in which ``z̈`` cancels).
    """
    m, k, c = mass, stiffness, damping
    a_top = np.array([[0.0, 1.0], [-k / m, -c / m]])
    if ground_filter is None:
        a, b = a_top, np.array([[0.0], [-1.0 / m]])
        cm = np.array([[1.0, 0.0], [0.0, 1.0], [-k / m, -c / m]])
    else:
        wg = 2 * np.pi * ground_filter[0]
        hg = ground_filter[1]
        a = np.zeros((4, 4))
        a[:2, :2] = a_top
        a[1, 3] = -1.0
        a[2, 3] = 1.0
        a[3, 2], a[3, 3] = -(wg**2), -2 * hg * wg
        b = np.array([[0.0], [-1.0 / m], [0.0], [0.0]])
        cm = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [-k / m, -c / m, 0, 0]])
    d = np.array([[0.0], [0.0], [-1.0 / m]])
    return a, b, cm, d


def _weights(cm: np.ndarray, d: np.ndarray, q_out: np.ndarray, r: float) -> tuple:
    return cm.T @ q_out @ cm, r + float((d.T @ q_out @ d)[0, 0]), cm.T @ q_out @ d


def lqr_design(
    mass: float,
    stiffness: float,
    damping: float,
    weights: tuple[float, float, float],
    r: float,
    ground_filter: tuple[float, float] | None = None,
) -> np.ndarray:
    """Gains ``G`` of ``u = −G X`` minimising 001 Eq. (10) (continuous Riccati, scipy).

    Parameters
    ----------
    mass, stiffness, damping
        ``m`` (kg), ``k`` (N/m), ``c`` (N·s/m) of the isolated mass.
    weights
        ``(α_d, α_v, α_a)``: weights of ``x`` (1/m²), ``ẋ`` (s²/m²), ``ẍ + z̈`` (s⁴/m²).
    r
        Weight of the force ``u`` (1/N²), > 0.
    ground_filter
        ``(f_g (Hz), h_g)`` for LQR2 (001 Eq. (5)); ``None`` for LQR1.

    Returns
    -------
    numpy.ndarray
        ``G`` padded to 4 entries ``[x, ẋ, ż, z̈]`` (N/m, N·s/m, N·s/m, N·s²/m).
    """
    if not r > 0:
        raise ConfigError("r", r, "a positive weight of the control force")
    a, b, cm, d = sdof_lqr_model(mass, stiffness, damping, ground_filter)
    qx, rr, n = _weights(cm, d, np.diag(weights), r)
    p = solve_continuous_are(a, b, qx, np.array([[rr]]), s=n)
    g = (b.T @ p + n.T) / rr
    return np.pad(g.ravel(), (0, 4 - g.size))


def dlqr_design(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, n: np.ndarray | None = None
) -> np.ndarray:
    """Discrete LQR gains ``G`` of ``u_k = −G x_k`` for ``x_{k+1} = A x_k + B u_k`` and
    ``J = Σ xᵀQx + uᵀRu + 2xᵀNu`` (discrete Riccati, scipy)."""
    n = np.zeros((a.shape[0], b.shape[1])) if n is None else n
    p = solve_discrete_are(a, b, q, r, s=n)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a + n.T)


# ----------------------------------------------------------------------------- TOML types

_COMMON = {
    "i_max": Field("current", 4.5),
    "clipped": Field("bool", False),
    "inverse": Field("str", "bingham", choices=tuple(INVERSE_KINDS)),
    "model": Field("table", {}),
    "driver_time_constant": Field("time", 0.0),
    "roll_off": Field("frequency", 20.0),
    "estimator_corner": Field("frequency", 0.05),
}
_MODEL = {
    "c2": Field("dimensionless", -0.226e3),
    "c1": Field("dimensionless", 2.867e3),
    "c0": Field("force", -0.203e3),
    "damping": Field("damping", 2.11e3),
    "f0_a": Field("dimensionless", 14.88e3),
    "f0_b": Field("force", 733.4),
    "d0": Field("length", 0.9862e-2),
    "v0": Field("velocity", 0.7959e-2),
    "k0": Field("stiffness", 0.0),
    "c0_gavin": Field("damping", 26.48e3),
}
"""The controller's model of the damper: 001 Eq. (1) (Bingham) and 000 Eq. (4.5) (Gavin)."""
_PLANT = {"mass": Field("mass", 14.863e3), "stiffness": Field("stiffness", 42.3e3)}
_PLANT_C = {"damping": Field("damping", 1.795e3)}


def _common(v: dict[str, Any], ctx: Context) -> dict[str, Any]:
    m = ctx.read(v["model"], "control_law.model", _MODEL)
    v["model"] = m
    if v["inverse"] == "bingham":
        model = [m["c2"], m["c1"], m["c0"], m["damping"], 0.0, 0.0]
    else:
        model = [m["f0_a"], m["f0_b"], m["d0"], m["v0"], m["k0"], m["c0_gavin"]]
    tau = v["driver_time_constant"]
    if not v["i_max"] >= 0:
        raise ConfigError("i_max", v["i_max"], "a current of 0 A or more")
    return {
        "inverse": INVERSE_KINDS[v["inverse"]],
        "clipped": v["clipped"],
        "i_max": v["i_max"],
        "model": model,
        "driver_pole": 1.0 / tau if tau > 0 else 0.0,
        "roll_off": 2 * np.pi * v["roll_off"],
        "hp": 2 * np.pi * v["estimator_corner"],
    }


@part("control_law", "passive", {"current": Field("current", 0.0), "i_max": Field("current", 4.5)})
def _passive(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    return PassiveLaw(ctx.dt, current=v["current"], i_max=v["i_max"])


@part(
    "control_law",
    "square",
    {
        "low": Field("current", 0.0),
        "high": Field("current"),
        "frequency": Field("frequency"),
    },
)
def _square(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    return SquareWave(
        ctx.dt, low=v["low"], high=v["high"], frequency=v["frequency"], i_max=max(v["high"], 0)
    )


@part(
    "control_law",
    "pns",
    {"stiffness": Field("stiffness"), "damping": Field("damping"), **_COMMON},
)
def _pns(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    return PseudoNegativeStiffness(ctx.dt, k_d=v["stiffness"], c_d=v["damping"], **_common(v, ctx))


@part("control_law", "viscous", {"damping": Field("damping"), **_COMMON})
def _viscous(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    return PseudoNegativeStiffness(ctx.dt, k_d=0.0, c_d=v["damping"], **_common(v, ctx))


@part("control_law", "skyhook", {"damping": Field("damping"), **_COMMON})
def _skyhook(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    return Skyhook(ctx.dt, c_sky=v["damping"], **_common(v, ctx))


@part(
    "control_law",
    "lqr",
    {
        **_PLANT,
        **_PLANT_C,
        "alpha_d": Field("dimensionless"),
        "alpha_v": Field("dimensionless"),
        "alpha_a": Field("dimensionless"),
        "r": Field("dimensionless"),
        "ground_filter": Field("bool", False),
        "filter_frequency": Field("frequency", 1.0),
        "filter_damping": Field("ratio", 0.7),
        "restoring": Field("bool", False),
        **_COMMON,
    },
)
def _lqr(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    """LQR1 (state feedback), LQR2 (``ground_filter``), LQR3 (``restoring``); the weights
    are in SI (x in m, ẋ in m/s, acceleration in m/s², force in N)."""
    gf = (v["filter_frequency"], v["filter_damping"]) if v["ground_filter"] else None
    weights = (v["alpha_d"], v["alpha_v"], v["alpha_a"])
    gains = lqr_design(v["mass"], v["stiffness"], v["damping"], weights, v["r"], gf)
    return LQRLaw(
        ctx.dt,
        gains=tuple(gains),
        stiffness=v["stiffness"],
        damping=v["damping"],
        restoring=v["restoring"],
        **_common(v, ctx),
    )


@part(
    "control_law",
    "energy",
    {
        **_PLANT,
        **_PLANT_C,
        "coefficient": Field("dimensionless"),
        "restoring": Field("bool", False),
        **_COMMON,
    },
)
def _energy(v: dict[str, Any], ctx: Context) -> SemiActiveLaw:
    """EF1 / EF2 (``restoring``): ``λ`` (``coefficient``) in N/√J."""
    return EnergyLaw(
        ctx.dt,
        lam=v["coefficient"],
        mass=v["mass"],
        stiffness=v["stiffness"],
        damping=v["damping"],
        restoring=v["restoring"],
        **_common(v, ctx),
    )
