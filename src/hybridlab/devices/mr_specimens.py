"""MR dampers as compiled, stateful specimens (the kernels of :mod:`hybridlab.devices.specimen`).

- **Bingham** 001 §2.1.1 Eq. (1): ``F = (c₂ I² + c₁ I + c₀) sign(v) + c v``. At 0 A the
  printed constant ``c₀ = −0.203 kN`` makes the Coulomb level negative (the model then
  pushes along the motion at small velocity); ``clamp`` replaces a negative level by 0.
- **Frequency-dependent** 001 §2.1.2 Eq. (2)–(3): the Coulomb level lags the current
  through ``H(s) = K ω_c / (s + ω_c)`` (``K = 1.7 kN/A``, ``ω_c = 2π·19.35 rad/s``) and is
  multiplied by ``sign(v)`` (printed without it; see ``docs/decisions.md``).
- **Current driver** 000 §6.5.2 Eq. (6.18) / 001 Eq. (2): a unit-gain first-order lag
  ``p/(s + p)`` from the command current to the coil current in front of the Gavin or
  Bingham model (``driver_pole = 0``: none).

Every lag is discretised exactly for a current held over the sample (ZOH). The transfer
system evaluates the force at the end of the sample, so the force uses the lag state at
the end of the sample; :func:`mr_commit` then stores it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hybridlab.devices.specimen_kind import specimen
from hybridlab.parts import offsets

GAVIN_FIELDS = (
    ("f0_a", "N/A"), ("f0_b", "N"), ("d0", "m"), ("v0", "m/s"), ("k0", "N/m"), ("c0", "N·s/m"),
)  # fmt: skip
"""The row of Gavin's model (000 Eq. 4.1, 4.3): the yield level ``α I + β``, ``d_0``,
``v_0``, ``k_0``, ``c_0``."""
BINGHAM_FIELDS = (
    ("c2", "N/A²"), ("c1", "N/A"), ("c0", "N"), ("c_visc", "N·s/m"), ("clamp", "1"),
    ("v_smooth", "m/s"),
)  # fmt: skip
"""The row of the Bingham model (001 Eq. 1): the level's ``c₂, c₁, c₀``, the viscous
``c``, the clamp of a negative level, the sign's smoothing velocity."""
DRIVER_FIELDS = (("driver_pole", "rad/s"), ("dt", "s"))
"""The current driver after a model's row: its pole (0: none) and the sample."""
FREQUENCY_MR_FIELDS = (
    ("gain", "N/A"), ("corner", "rad/s"), ("c_visc", "N·s/m"), ("v_smooth", "m/s"), ("dt", "s"),
)  # fmt: skip
"""The row of the frequency-dependent model (001 Eq. 2–3): ``K``, ``ω_c``, ``c``, the
smoothing velocity and the sample."""
G = offsets((*GAVIN_FIELDS, *DRIVER_FIELDS))
"""Indices of a driven Gavin row (``p[G.v0]``, ``p[G.driver_pole]``)."""
B = offsets((*BINGHAM_FIELDS, *DRIVER_FIELDS))
"""Indices of a driven Bingham row."""
Q = offsets(FREQUENCY_MR_FIELDS)
"""Indices of a frequency-dependent row."""
DRIVEN_STATE = (("current", "A"),)
"""The state of a model behind its driver: the coil current (the frequency-dependent
model's: its lagged Coulomb level, N)."""
D = offsets(DRIVEN_STATE)
"""Index of the :data:`DRIVEN_STATE` value (``s[D.current]``)."""


@dataclass(frozen=True)
class MRSpecimen:
    """An MR damper model with the options of its compiled specimen (one subclass per
    kind: :class:`DrivenGavin`, :class:`DrivenBingham`, :class:`LaggedFrequencyMR`).

    Parameters
    ----------
    model
        A :class:`~hybridlab.devices.mr_damper.GavinMRDamper`,
        :class:`~hybridlab.devices.mr_damper.BinghamMRDamper` or
        :class:`~hybridlab.devices.mr_damper.FrequencyDependentMRDamper`.
    driver_pole
        Pole ``p`` of the current driver (rad/s); 0 for none (000 Eq. (6.18): 11.36).
    clamp
        Bingham only: a negative Coulomb level is replaced by 0.
    dt
        Sample time of the run (s), for the exact lags.
    """

    model: object
    driver_pole: float = 0.0
    clamp: bool = False
    dt: float = 1e-3


@njit(cache=True)
def _sign(v: float, v_smooth: float) -> float:
    if v_smooth > 0.0:
        return math.tanh(v / v_smooth)
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def lagged(state: float, target: float, pole: float, dt: float) -> float:
    """ZOH step of ``p/(s+p)``: ``y_{k+1} = a y_k + (1 − a) u_k``, ``a = e^{−p dt}``."""
    if pole <= 0.0:
        return target
    a = math.exp(-pole * dt)
    return a * state + (1.0 - a) * target


@njit(cache=True)
def bingham_force(p: np.ndarray, v: float, current: float) -> float:
    """001 Eq. (1) in SI: ``p = [c₂ (N/A²), c₁ (N/A), c₀ (N), c (N·s/m), clamp, v_smooth]``."""
    level = (p[B.c2] * current + p[B.c1]) * current + p[B.c0]
    if p[B.clamp] > 0.0 and level < 0.0:
        level = 0.0
    return level * _sign(v, p[B.v_smooth]) + p[B.c_visc] * v


@njit(cache=True)
def gavin_driven_force(p: np.ndarray, x: float, v: float, current: float) -> float:
    """000 Eq. (4.1)/(4.3) at the coil current ``current`` (A); ``p[:6]`` as Gavin's."""
    level = p[G.f0_a] * current + p[G.f0_b]
    return level * math.tanh(x / p[G.d0] + v / p[G.v0]) + p[G.k0] * x + p[G.c0] * v


@njit(cache=True)
def frequency_mr_force(p: np.ndarray, v: float, level: float) -> float:
    """001 Eq. (3) with ``sign(v)``: ``level · sign(v) + c v``; ``p = [K, ω_c, c, v_smooth]``."""
    return level * _sign(v, p[Q.v_smooth]) + p[Q.c_visc] * v


@njit(cache=True)
def gavin_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`gavin_driven_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = gavin_driven_force(p[j], x[j], v[j], current[j])


@njit(cache=True)
def bingham_forces(
    p: np.ndarray, x: np.ndarray, v: np.ndarray, current: np.ndarray, out: np.ndarray
) -> None:
    """:func:`bingham_force` sample by sample (:func:`~hybridlab.devices.samples.
    each_sample`)."""
    for j in range(out.size):
        out[j] = bingham_force(p[j], v[j], current[j])


@njit(cache=True)
def gavin_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """000 §4.3.2 Eq. (4.1) with (4.3) at the commanded current (memoryless), ``p`` as
    :func:`gavin_driven_force`."""
    return gavin_driven_force(p, x, v, current)


@njit(cache=True)
def gavin_driven_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """Gavin's force at the coil current behind the driver; ``s = [coil current]``."""
    return gavin_driven_force(p, x, v, lagged(s[D.current], current, p[G.driver_pole], p[G.dt]))


@njit(cache=True)
def bingham_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """Bingham's force at the coil current behind the driver; ``s = [coil current]``."""
    return bingham_force(p, v, lagged(s[D.current], current, p[B.driver_pole], p[B.dt]))


@njit(cache=True)
def driven_specimen_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """The coil current at the end of the sample (the same driver fields in a Gavin and a
    Bingham row)."""
    s[D.current] = lagged(s[D.current], current, p[G.driver_pole], p[G.dt])


@njit(cache=True)
def frequency_mr_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """001 Eq. (3) at the lagged Coulomb level; ``s = [Coulomb level]``."""
    level = lagged(s[D.current], p[Q.gain] * current, p[Q.corner], p[Q.dt])
    return frequency_mr_force(p, v, level)


@njit(cache=True)
def frequency_mr_specimen_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """The Coulomb level at the end of the sample (001 Eq. (2), exact ZOH lag)."""
    s[D.current] = lagged(s[D.current], p[Q.gain] * current, p[Q.corner], p[Q.dt])


@specimen(
    "gavin_driven",
    (*GAVIN_FIELDS, *DRIVER_FIELDS),
    state_size=len(DRIVEN_STATE),
    values=lambda s: [*(getattr(s.model, n) for n, _ in GAVIN_FIELDS), s.driver_pole, s.dt],
    force=gavin_driven_specimen_force,
    commit=driven_specimen_commit,
)
class DrivenGavin(MRSpecimen):
    """Gavin's MR damper (000 Eq. 4.1) behind a first-order current driver."""


@specimen(
    "bingham",
    (*BINGHAM_FIELDS, *DRIVER_FIELDS),
    state_size=len(DRIVEN_STATE),
    values=lambda s: [s.model.c2, s.model.c1, s.model.c0, s.model.c_visc, float(s.clamp),
                      s.model.v_smooth, s.driver_pole, s.dt],
    force=bingham_specimen_force,
    commit=driven_specimen_commit,
)  # fmt: skip
class DrivenBingham(MRSpecimen):
    """The Bingham MR damper (001 Eq. 1) behind a first-order current driver."""


@specimen(
    "frequency_mr",
    FREQUENCY_MR_FIELDS,
    state_size=len(DRIVEN_STATE),
    values=lambda s: [s.model.gain, 2.0 * np.pi * np.asarray(s.model.corner_hz),
                      s.model.c_visc, s.model.v_smooth, s.dt],
    force=frequency_mr_specimen_force,
    commit=frequency_mr_specimen_commit,
)  # fmt: skip
class LaggedFrequencyMR(MRSpecimen):
    """The frequency-dependent MR damper (001 Eq. 2–3): its Coulomb level lags the
    current."""
