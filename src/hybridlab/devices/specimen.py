"""Specimens as compiled parts: the physical substructure inside a virtual lab.

A specimen is stepped once per tick by the transfer system that loads it. Its contract
(DESIGN "PhysicalSide"): parameters ``p`` and an internal state ``s`` per batch member,

- ``specimen_force(kind, p, s, x, v, current) -> f``: the force (N) at stroke ``x`` (m),
  stroke velocity ``v`` (m/s) and coil current (A) with the internal state as it stands
  (a transfer system may evaluate it at several stages of one sample);
- ``specimen_commit(kind, p, s, x, v, current, dt)``: advance the internal state over the
  sample that ends at ``(x, v)`` (nothing for a memoryless model).

Each model registers its ``type`` here, with its kernel beside its code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hybridlab.devices.fluid_dampers import shock_absorber_force, taylor_damper_force
from hybridlab.devices.frame import frame_commit, frame_force
from hybridlab.devices.friction import coulomb_force
from hybridlab.devices.hysteretic import (
    bilinear_commit,
    bilinear_force,
    bouc_wen_commit,
    bouc_wen_force,
)
from hybridlab.devices.mr_specimens import (
    MRSpecimen,
    bingham_force,
    frequency_mr_force,
    gavin_driven_force,
    lagged,
)
from hybridlab.devices.wake_oscillator import WakeOscillator, wake_commit, wake_force

GAVIN, VISCOUS, LINEAR_SPRING, KELVIN_VOIGT = 0, 1, 2, 3
TAYLOR, SHOCK_ABSORBER, COULOMB, BOUC_WEN, BILINEAR, FRAME = 20, 21, 22, 23, 24, 25
GAVIN_DRIVEN, BINGHAM, FREQUENCY_MR = 30, 31, 32
WAKE_OSCILLATOR = 40
SPECIMEN_KINDS: dict[str, int] = {
    "gavin": GAVIN,
    "viscous": VISCOUS,
    "linear_spring": LINEAR_SPRING,
    "taylor_damper": TAYLOR,
    "shock_absorber": SHOCK_ABSORBER,
    "coulomb_friction": COULOMB,
    "bouc_wen": BOUC_WEN,
    "bilinear": BILINEAR,
    "frame": FRAME,
    "kelvin_voigt": KELVIN_VOIGT,
    "gavin_driven": GAVIN_DRIVEN,
    "bingham": BINGHAM,
    "frequency_mr": FREQUENCY_MR,
    "wake_oscillator": WAKE_OSCILLATOR,
}
"""Configuration ``type`` → kernel code of every specimen model."""

PARAMETER_SIZE: dict[int, int] = {GAVIN: 6, VISCOUS: 1, LINEAR_SPRING: 1, KELVIN_VOIGT: 2}
STATE_SIZE: dict[int, int] = {GAVIN: 0, VISCOUS: 0, LINEAR_SPRING: 0, KELVIN_VOIGT: 0}
PARAMETER_SIZE.update({TAYLOR: 2, SHOCK_ABSORBER: 3, COULOMB: 2, BOUC_WEN: 7, BILINEAR: 3})
PARAMETER_SIZE[FRAME] = 19
STATE_SIZE.update({TAYLOR: 0, SHOCK_ABSORBER: 0, COULOMB: 0, BOUC_WEN: 2, BILINEAR: 2, FRAME: 2})
# MR dampers with a state (:mod:`hybridlab.devices.mr_specimens`): the coil current behind
# a driver, or the lagged Coulomb level of 001 Eq. (3)
PARAMETER_SIZE.update({GAVIN_DRIVEN: 8, BINGHAM: 8, FREQUENCY_MR: 5})
STATE_SIZE.update({GAVIN_DRIVEN: 1, BINGHAM: 1, FREQUENCY_MR: 1})
# a fluid (:mod:`hybridlab.devices.wake_oscillator`): s = [q, q̇, started]; its third input
# is the cylinder's acceleration (m/s²), which the linear drive passes in place of a current
PARAMETER_SIZE[WAKE_OSCILLATOR] = 7
STATE_SIZE[WAKE_OSCILLATOR] = 3


@njit(cache=True)
def gavin_force(p: np.ndarray, x: float, v: float, current: float) -> float:
    """000 §4.3.2 Eq. (4.1) with (4.3): ``(α I + β) tanh(x/d0 + ẋ/v0) + k0 x + c0 ẋ`` (N).

    ``p = [α (N/A), β (N), d0 (m), v0 (m/s), k0 (N/m), c0 (N·s/m)]``.
    """
    return (p[0] * current + p[1]) * math.tanh(x / p[2] + v / p[3]) + p[4] * x + p[5] * v


@njit(cache=True)
def specimen_force(
    kind: int, p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """Force of specimen ``kind`` (N); see the module docstring."""
    if kind == GAVIN:
        return gavin_force(p, x, v, current)
    if kind == VISCOUS:  # f = c ẋ
        return p[0] * v
    if kind == TAYLOR:
        return taylor_damper_force(p[0], p[1], v)
    if kind == SHOCK_ABSORBER:
        return shock_absorber_force(p[0], p[1], p[2], v)
    if kind == COULOMB:
        return coulomb_force(p[0], p[1], v)
    if kind == BOUC_WEN:
        return bouc_wen_force(p, s, x)
    if kind == BILINEAR:
        return bilinear_force(p, s, x)
    if kind == FRAME:
        return frame_force(p, s, x, v)
    if kind == KELVIN_VOIGT:  # f = k x + c ẋ
        return p[0] * x + p[1] * v
    if kind == GAVIN_DRIVEN:  # [Gavin 6, driver pole, dt]; s = [coil current]
        return gavin_driven_force(p, x, v, lagged(s[0], current, p[6], p[7]))
    if kind == BINGHAM:  # [c2, c1, c0, c, clamp, v_smooth, driver pole, dt]; s = [coil current]
        return bingham_force(p, v, lagged(s[0], current, p[6], p[7]))
    if kind == FREQUENCY_MR:  # [K, ω_c, c, v_smooth, dt]; s = [Coulomb level]
        return frequency_mr_force(p, v, lagged(s[0], p[0] * current, p[1], p[4]))
    if kind == WAKE_OSCILLATOR:  # `current` is the cylinder's acceleration
        return wake_force(p, s, x, v, current)
    return p[0] * x  # LINEAR_SPRING: f = k x


@njit(cache=True)
def specimen_commit(
    kind: int, p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """Advance the internal state of specimen ``kind`` over one sample (memoryless: none)."""
    if kind == BOUC_WEN:
        bouc_wen_commit(p, s, x)
    elif kind == BILINEAR:
        bilinear_commit(p, s, x)
    elif kind == FRAME:
        frame_commit(p, s, x)
    elif kind == GAVIN_DRIVEN or kind == BINGHAM:
        s[0] = lagged(s[0], current, p[6], p[7])
    elif kind == FREQUENCY_MR:
        s[0] = lagged(s[0], p[0] * current, p[1], p[4])
    elif kind == WAKE_OSCILLATOR:  # `current` is the cylinder's acceleration
        wake_commit(p, s, x, v, current, dt)


class LinearSpring:
    """Linear elastic specimen, ``f = k x``.

    Parameters
    ----------
    stiffness
        ``k`` (N/m); a float or ``(B,)`` values.
    """

    def __init__(self, stiffness: float | np.ndarray) -> None:
        self.stiffness = stiffness

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray:
        """``f = k x`` (N)."""
        return np.asarray(self.stiffness) * np.asarray(x)


class KelvinVoigt:
    """Linear spring and dashpot in parallel, ``f = k x + c ẋ`` (the RTHS benchmark's
    specimen, ``rths_benchmark.md`` "Partition").

    Parameters
    ----------
    stiffness
        ``k`` (N/m); a float or ``(B,)`` values.
    damping
        ``c`` (N·s/m); a float or ``(B,)`` values.
    """

    def __init__(self, stiffness: float | np.ndarray, damping: float | np.ndarray) -> None:
        self.stiffness = stiffness
        self.damping = damping

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray:
        """``f = k x + c ẋ`` (N)."""
        return np.asarray(self.stiffness) * np.asarray(x) + np.asarray(self.damping) * v


def specimen_part(model: object, batch: int) -> tuple[int, np.ndarray]:
    """Kernel code and per-member parameters ``(B, P)`` of a specimen model."""
    from hybridlab.devices.fluid_dampers import ShockAbsorber, TaylorDamper
    from hybridlab.devices.frame import Frame
    from hybridlab.devices.friction import CoulombFriction
    from hybridlab.devices.hysteretic import Bilinear, BoucWen
    from hybridlab.devices.mr_damper import (
        BinghamMRDamper,
        FrequencyDependentMRDamper,
        GavinMRDamper,
    )
    from hybridlab.devices.viscous import LinearViscousDamper

    if isinstance(model, MRSpecimen):
        m = model.model
        dt = model.dt
        if isinstance(m, GavinMRDamper):
            kind = GAVIN_DRIVEN
            values = [m.f0_a, m.f0_b, m.d0, m.v0, m.k0, m.c0, model.driver_pole, dt]
        elif isinstance(m, BinghamMRDamper):
            kind = BINGHAM
            values = [m.c2, m.c1, m.c0, m.c_visc, float(model.clamp), m.v_smooth]
            values += [model.driver_pole, dt]
        elif isinstance(m, FrequencyDependentMRDamper):
            kind = FREQUENCY_MR
            values = [m.gain, 2.0 * np.pi * np.asarray(m.corner_hz), m.c_visc, m.v_smooth, dt]
        else:
            raise TypeError(f"{type(m).__name__} has no compiled kernel")
    elif isinstance(model, GavinMRDamper):
        kind = GAVIN
        values = [model.f0_a, model.f0_b, model.d0, model.v0, model.k0, model.c0]
    elif isinstance(model, LinearViscousDamper):
        kind, values = VISCOUS, [model.c]
    elif isinstance(model, LinearSpring):
        kind, values = LINEAR_SPRING, [model.stiffness]
    elif isinstance(model, KelvinVoigt):
        kind, values = KELVIN_VOIGT, [model.stiffness, model.damping]
    elif isinstance(model, TaylorDamper):
        kind, values = TAYLOR, [model.c, model.alpha]
    elif isinstance(model, ShockAbsorber):
        kind, values = SHOCK_ABSORBER, [model.c_positive, model.c_negative, model.alpha]
    elif isinstance(model, CoulombFriction):
        kind, values = COULOMB, [model.friction_force, model.regularisation_velocity]
    elif isinstance(model, BoucWen | Bilinear | Frame):
        kind = {BoucWen: BOUC_WEN, Bilinear: BILINEAR, Frame: FRAME}[type(model)]
        values = list(model.parameters())
    elif isinstance(model, WakeOscillator):
        kind, values = WAKE_OSCILLATOR, model.parameters()
    else:
        raise TypeError(f"{type(model).__name__} has no compiled kernel")
    columns = [np.broadcast_to(np.asarray(v, dtype=float), (batch,)) for v in values]
    return kind, np.ascontiguousarray(np.stack(columns, axis=1))
