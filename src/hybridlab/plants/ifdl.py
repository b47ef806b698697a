"""The IFDL test rig: a concrete slab on rubber bearings driven by an inertia shaker.

000 §2.2–2.4 and §3.4.1 Eq. (3.2)–(3.3). The slab (mass ``m_s``, stiffness ``k_s``,
damping ``c_s``; Table 4.1) carries the specimen between itself and the reaction wall, so
the specimen stroke is the slab displacement ``x_s``. The shaker mass ``m_e`` (Table 2.7)
moves relative to the slab by ``x_e``; the motor force ``f`` accelerates it and reacts on
the slab::

    m_s ẍ_s + c_s ẋ_s + k_s x_s + f_D = −f          (3.3a)
    m_e (ẍ_s + ẍ_e) = f                              (3.3b)

Two ways of driving it are modelled:

- :meth:`IFDLRig.step_force` — the motor force is prescribed (an *ideal* transfer system:
  the commanded force reaches the slab, 000 §5.4 and §3.5);
- :meth:`IFDLRig.step_shaker_acceleration` — the shaker's relative motion is prescribed
  (a velocity-mode servo shaker, 000 §2.4.2); the slab then obeys
  ``(m_s + m_e) ẍ_s + c_s ẋ_s + k_s x_s + f_D = −m_e ẍ_e`` and the motor force follows
  from (3.3b).

Both integrate the slab with classical RK4 over one sample with the input held, the
specimen force evaluated at every stage (the specimen is physical, hence continuous).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.integrators import rk4_ode_step


class Specimen(Protocol):
    """A memoryless specimen model: force (N) from stroke (m), velocity (m/s), current (A)."""

    def force(self, x: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class IFDLSlab:
    """Dynamic properties of the IFDL slab (SI).

    Parameters
    ----------
    mass
        Slab mass ``m_s`` (kg).
    frequency
        Natural frequency ``f_s`` (Hz).
    damping_ratio
        Equivalent damping ratio ``h_s`` (–).
    """

    mass: float
    frequency: float
    damping_ratio: float

    def __post_init__(self) -> None:
        for name in ("mass", "frequency"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"lab.slab.{name}", value, "a positive number")
        if not (0 <= self.damping_ratio < 1):
            raise ConfigError("lab.slab.damping_ratio", self.damping_ratio, "a ratio in [0, 1)")

    @classmethod
    def table_4_1(cls) -> IFDLSlab:
        """The identified slab of 000 Table 4.1: 24.853 t, 0.55 Hz, 3.86 %."""
        return cls(mass=24.853e3, frequency=0.55, damping_ratio=0.0386)

    @property
    def omega(self) -> float:
        """Natural circular frequency ``ω_s`` (rad/s)."""
        return 2.0 * math.pi * self.frequency

    @property
    def stiffness(self) -> float:
        """``k_s = m_s ω_s²`` (N/m)."""
        return self.mass * self.omega**2

    @property
    def damping(self) -> float:
        """``c_s = 2 h_s ω_s m_s`` (N·s/m)."""
        return 2.0 * self.damping_ratio * self.omega * self.mass


class RigState(NamedTuple):
    """Everything the rig knows at one sample, each ``(B,)`` (SI)."""

    slab_displacement: np.ndarray
    slab_velocity: np.ndarray
    slab_acceleration: np.ndarray
    shaker_relative_displacement: np.ndarray
    shaker_relative_velocity: np.ndarray
    shaker_relative_acceleration: np.ndarray
    shaker_force: np.ndarray
    damper_force: np.ndarray

    def where(self, mask: np.ndarray, other: RigState) -> RigState:
        """Members where ``mask`` is true from ``self``, the others from ``other``."""
        return RigState(*(np.where(mask, a, b) for a, b in zip(self, other, strict=True)))


SHAKER_MASS_TABLE_2_7 = 2.0e3
"""Moving mass of the shaker, 000 Table 2.7: 2.0 t (kg)."""


class IFDLRig:
    """Slab + specimen + shaker mass, stepped one sample at a time (batch axis ``B``).

    Parameters
    ----------
    slab
        Slab properties.
    shaker_mass
        Moving mass of the shaker ``m_e`` (kg).
    specimen
        Specimen between slab and reaction wall.
    dt
        Sample time (s).
    """

    def __init__(self, slab: IFDLSlab, shaker_mass: float, specimen: Specimen, dt: float) -> None:
        if not shaker_mass > 0:
            raise ConfigError("lab.shaker_mass", shaker_mass, "a positive mass")
        self.slab = slab
        self.shaker_mass = shaker_mass
        self.specimen = specimen
        self.dt = dt
        self.reset(1)

    def reset(self, batch: int) -> None:
        """Put the rig at rest: slab and shaker mass at their centres."""
        zeros = np.zeros(batch)
        self.restore(RigState(*([zeros] * len(RigState._fields))))

    def state(self) -> RigState:
        """The rig's present state."""
        return RigState(*(getattr(self, name) for name in RigState._fields))

    def restore(self, state: RigState) -> None:
        """Set the rig to ``state``."""
        for name, value in zip(RigState._fields, state, strict=True):
            setattr(self, name, value)

    def _advance_slab(self, mass: float, load: np.ndarray, current: np.ndarray) -> np.ndarray:
        """RK4 over one sample of ``mass ẍ_s + c_s ẋ_s + k_s x_s + f_D = load``, load held.

        Updates the slab displacement, velocity, acceleration and the specimen force; returns
        the slab acceleration at the end of the sample (m/s²).
        """
        c_s, k_s, specimen = self.slab.damping, self.slab.stiffness, self.specimen

        def rhs(y: np.ndarray) -> np.ndarray:
            f_d = specimen.force(y[:, 0], y[:, 1], current)
            return np.stack((y[:, 1], (load - c_s * y[:, 1] - k_s * y[:, 0] - f_d) / mass), axis=1)

        y = rk4_ode_step(
            rhs, np.stack((self.slab_displacement, self.slab_velocity), axis=1), self.dt
        )
        self.slab_displacement, self.slab_velocity = y[:, 0], y[:, 1]
        self.damper_force = specimen.force(y[:, 0], y[:, 1], current)
        self.slab_acceleration = (load - c_s * y[:, 1] - k_s * y[:, 0] - self.damper_force) / mass
        return self.slab_acceleration

    def step_force(self, force: np.ndarray, current: np.ndarray) -> None:
        """Advance one sample with the motor force ``f`` (N) held (ideal transfer system).

        Slab from Eq. (3.3a); shaker relative motion from Eq. (3.3b), ``ẍ_e = f/m_e − ẍ_s``,
        integrated exactly over the sample given the slab's motion:
        ``Δẋ_e = f h/m_e − Δẋ_s`` and ``Δx_e = ẋ_e0 h + f h²/(2 m_e) − (Δx_s − ẋ_s0 h)``.
        """
        h, m_e = self.dt, self.shaker_mass
        force = np.broadcast_to(force, self.slab_displacement.shape)
        x_s0, v_s0, v_e0 = (
            self.slab_displacement,
            self.slab_velocity,
            self.shaker_relative_velocity,
        )
        a_s = self._advance_slab(self.slab.mass, -force, current)
        self.shaker_relative_displacement = (
            self.shaker_relative_displacement
            + v_e0 * h
            + force * h**2 / (2.0 * m_e)
            - (self.slab_displacement - x_s0 - v_s0 * h)
        )
        self.shaker_relative_velocity = v_e0 + force * h / m_e - (self.slab_velocity - v_s0)
        self.shaker_relative_acceleration = force / m_e - a_s
        self.shaker_force = force.copy()

    def step_shaker_acceleration(
        self,
        relative_acceleration: np.ndarray,
        relative_velocity: np.ndarray,
        relative_displacement: np.ndarray,
        current: np.ndarray,
    ) -> None:
        """Advance one sample with the shaker's mean relative acceleration ``ā_e`` held.

        The velocity-mode shaker imposes its relative motion; the slab obeys
        ``(m_s + m_e) ẍ_s + c_s ẋ_s + k_s x_s + f_D = −m_e ā_e`` and the motor force is
        ``f = m_e (ẍ_s + ā_e)`` (Eq. 3.3b). ``relative_velocity`` and
        ``relative_displacement`` are the shaker's state at the end of the sample.
        """
        m_e = self.shaker_mass
        a_s = self._advance_slab(self.slab.mass + m_e, -m_e * relative_acceleration, current)
        self.shaker_relative_displacement = relative_displacement
        self.shaker_relative_velocity = relative_velocity
        self.shaker_relative_acceleration = relative_acceleration
        self.shaker_force = m_e * (a_s + relative_acceleration)
