"""A virtual fluid for VIV tests: the van der Pol wake oscillator of Facchinetti et al. (2004).

The near wake of a cylinder of diameter ``D`` and span ``L`` in a uniform flow ``U`` is a
van der Pol oscillator of the reduced lift ``q = 2 C_L/C_L0`` driven by the cylinder's
cross-flow acceleration (Facchinetti, de Langre and Biolley, *J. Fluids Struct.* 19 (2004)
123–140, the acceleration coupling they retain)::

    q̈ + ε Ω_f (q² − 1) q̇ + Ω_f² q = (A/D) ÿ,        Ω_f = 2π St U/D

and the fluid force on the cylinder is the wake's lift, the drag's damping and the
potential-flow added mass (their Eq. 2, all of it on the right-hand side here, since in a
force-feedback test the load cells measure the whole hydrodynamic force)::

    F_w = L [ ¼ ρ U² D C_L0 q − ½ ρ U D C_D ẏ − C_M ρ (π D²/4) ÿ ]

The drag term is Facchinetti's fluid damping ``γ Ω_f ρ D²`` with ``γ = C_D/(4π St)``.
Defaults: St = 0.2, ε = 0.3, A = 12, C_D = 2, C_M = 1, C_L0 = 0.6 (the issue's reference
set; ε and A as identified by Facchinetti et al.), ``q(0) = 2`` (the lift starts at
``C_L0``; with ``q = 0`` the wake would rest on its unstable equilibrium).

As a specimen of a virtual lab (:mod:`hybridlab.devices.specimen`) the model is stateful:
``wake_commit`` advances ``(q, q̇)`` over one sample by classical RK4 with the cylinder's
acceleration held at its mean over the sample (the transfer system passes it as the
third input), and ``wake_force`` gives ``F_w`` at the state as it stands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.devices.specimen_kind import specimen
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.runge_kutta import rk4_point, rk4_sum

WAKE_FIELDS = (
    ("shedding_frequency", "rad/s"), ("epsilon", "1"), ("coupling_per_diameter", "1/m"),
    ("lift_per_q", "N"), ("fluid_damping", "N·s/m"), ("added_mass", "kg"),
    ("initial_wake", "1"),
)  # fmt: skip
"""The row of :func:`wake_force` and :func:`wake_commit` (:meth:`WakeOscillator.parameters`):
``Ω_f``, ``ε``, ``A/D``, the lift per unit ``q``, the drag's damping, the added mass and
``q(0)``."""
W = offsets(WAKE_FIELDS)
"""Indices of the :data:`WAKE_FIELDS` in a row (``p[W.lift_per_q]``)."""
STATE_SIZE = 3
"""``[q, q̇, started]``."""


@njit(cache=True)
def wake_force(p: np.ndarray, s: np.ndarray, y: float, v: float, a: float) -> float:
    """``F_w`` (N) at cylinder velocity ``v`` (m/s) and acceleration ``a`` (m/s²)."""
    q = s[0] if s[2] > 0.0 else p[W.initial_wake]
    return p[W.lift_per_q] * q - p[W.fluid_damping] * v - p[W.added_mass] * a


@njit(cache=True)
def _wake_rhs(p: np.ndarray, q: float, dq: float, a: float) -> float:
    w = p[W.shedding_frequency]
    return -p[W.epsilon] * w * (q * q - 1.0) * dq - w * w * q + p[W.coupling_per_diameter] * a


@njit(cache=True)
def wake_commit(p: np.ndarray, s: np.ndarray, y: float, v: float, a: float, dt: float) -> None:
    """Advance ``(q, q̇)`` over one sample (RK4, the acceleration ``a`` held)."""
    if s[2] == 0.0:
        s[0], s[1], s[2] = p[W.initial_wake], 0.0, 1.0
    q, dq = s[0], s[1]
    k1q, k1v = dq, _wake_rhs(p, q, dq, a)
    q2, v2 = rk4_point(q, k1q, 0, dt), rk4_point(dq, k1v, 0, dt)
    k2q, k2v = v2, _wake_rhs(p, q2, v2, a)
    q3, v3 = rk4_point(q, k2q, 1, dt), rk4_point(dq, k2v, 1, dt)
    k3q, k3v = v3, _wake_rhs(p, q3, v3, a)
    q4, v4 = rk4_point(q, k3q, 2, dt), rk4_point(dq, k3v, 2, dt)
    k4q, k4v = v4, _wake_rhs(p, q4, v4, a)
    s[0] = rk4_sum(q, k1q, k2q, k3q, k4q, dt)
    s[1] = rk4_sum(dq, k1v, k2v, k3v, k4v, dt)


@specimen(
    "wake_oscillator",
    WAKE_FIELDS,
    state_size=STATE_SIZE,
    values=lambda model: model.parameters(),
    force=wake_force,
    commit=wake_commit,
)  # fmt: skip
@dataclass(frozen=True)
class WakeOscillator:
    """Facchinetti's wake oscillator with its fluid force (module docstring), SI.

    Parameters
    ----------
    towing_speed
        ``U`` (m/s).
    diameter, span
        ``D`` and ``L`` (m) of the cylinder.
    density
        ``ρ`` (kg/m³).
    strouhal, epsilon, coupling
        ``St``, ``ε`` and ``A`` (–).
    drag_coefficient, added_mass_coefficient, lift_coefficient
        ``C_D``, ``C_M`` and ``C_L0`` (–).
    initial_wake
        ``q(0)`` (–).
    """

    towing_speed: float
    diameter: float
    span: float
    density: float = 1000.0
    strouhal: float = 0.2
    epsilon: float = 0.3
    coupling: float = 12.0
    drag_coefficient: float = 2.0
    added_mass_coefficient: float = 1.0
    lift_coefficient: float = 0.6
    initial_wake: float = 2.0

    def __post_init__(self) -> None:
        for name in ("towing_speed", "diameter", "span", "density", "strouhal", "epsilon"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(name, getattr(self, name), "a positive value")
        for name in ("coupling", "drag_coefficient", "added_mass_coefficient", "lift_coefficient"):
            if not getattr(self, name) >= 0.0:
                raise ConfigError(name, getattr(self, name), "a value of 0 or more")

    @property
    def shedding_frequency(self) -> float:
        """``Ω_f = 2π St U/D`` (rad/s), the Strouhal frequency of the fixed cylinder."""
        return 2.0 * math.pi * self.strouhal * self.towing_speed / self.diameter

    @property
    def added_mass(self) -> float:
        """``C_M ρ π D²/4 L`` (kg)."""
        return (
            self.added_mass_coefficient * self.density * math.pi * self.diameter**2 / 4 * self.span
        )

    @property
    def fluid_damping(self) -> float:
        """``½ ρ U D C_D L`` (N·s/m), the drag's damping."""
        return (
            0.5
            * self.density
            * self.towing_speed
            * self.diameter
            * self.drag_coefficient
            * self.span
        )

    @property
    def lift_per_q(self) -> float:
        """``¼ ρ U² D C_L0 L`` (N): the lift per unit ``q``."""
        return (
            0.25
            * self.density
            * self.towing_speed**2
            * self.diameter
            * self.lift_coefficient
            * self.span
        )

    def parameters(self) -> list[float]:
        """The kernel's parameter row."""
        return [
            self.shedding_frequency,
            self.epsilon,
            self.coupling / self.diameter,
            self.lift_per_q,
            self.fluid_damping,
            self.added_mass,
            self.initial_wake,
        ]
