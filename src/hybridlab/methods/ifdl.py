"""Inertia-force-driven hybrid loading (IFDL), 000 §3.3–3.4 and §4.5.

A hypothetical structure with a damper is integrated in real time; the damper itself is
the physical specimen on the IFDL slab, and the shaker is commanded so that the slab
replicates the structure's response at the damper location (000 §3.4.1:
``x_s = x_a``, ``ẋ_s = ẋ_a``, ``ẍ_s = ẍ_a``). Each tick follows the numbered procedure of
000 §3.3 (steps 1–7):

1. take the specimen force measured at the previous tick, ``f_D(n−1)`` — the one-step force
   lag of §3.4.3, unavoidable because ``f_D(n)`` is not known before the command of tick
   ``n`` is sent;
2. integrate the structure from ``t_{n−1}`` to ``t_n`` with that force held;
3. pick up ``x_a, ẋ_a, ẍ_a`` at the damper location;
4. compute the shaker force, Eq. (3.6)::

       f(n) = −m_s (ẍ_a(n) + 2 h_s ω_s ẋ_a(n) + ω_s² x_a(n)) − f_D(n−1)

   and the shaker relative-velocity command, Eq. (3.10)::

       ẋ_e(n) = ẋ_e(n−1) − Δt {ẍ_s(n−1) + (m_s/m_e)(ẍ_a(n) + 2 h_s ω_s ẋ_a(n)
                                                      + ω_s² x_a(n) + f_D(n−1)/m_s)}

5. send them to the physical side and read back the specimen force and slab response.

Only the response at the damper location is replicated, so SDOF and MDOF structures are
handled alike (§3.4.4).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from hybridlab.engine.physical_side import PhysicalSide, Signals
from hybridlab.engine.recorder import Recorder
from hybridlab.engine.result import Event
from hybridlab.engine.safety import LimitTrip, SafetyLimits, SafetyMonitor
from hybridlab.engine.virtual_lab import IFDL_MEASUREMENTS
from hybridlab.errors import ConfigError
from hybridlab.integrators import StructureIntegrator
from hybridlab.plants.ifdl import IFDLSlab
from hybridlab.structures import LinearStructure


class Compensator(Protocol):
    """Turns the shaker velocity command into a command voltage (000 Fig. 4.20)."""

    def reset(self, batch: int) -> None: ...

    def step(
        self,
        velocity_command: np.ndarray,
        measured_velocity: np.ndarray,
        measured_stroke: np.ndarray,
    ) -> np.ndarray: ...


IFDL_SIGNALS: dict[str, str] = {
    "ground_acceleration": "m/s^2",
    "structure_displacement": "m",
    "structure_velocity": "m/s",
    "structure_acceleration": "m/s^2",
    "shaker_velocity_command": "m/s",
    **IFDL_MEASUREMENTS,
}
"""Signals of an IFDL result: the structure at the damper, the command, the rig's state."""


def shaker_force(
    slab: IFDLSlab,
    displacement: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    damper_force: np.ndarray,
) -> np.ndarray:
    """Motor force that makes the slab replicate the structure, 000 Eq. (3.6).

    ``f = −m_s (ẍ_a + 2 h_s ω_s ẋ_a + ω_s² x_a) − f_D``

    Parameters
    ----------
    slab
        The slab model the controller uses (``m_s``, ``h_s``, ``ω_s``).
    displacement, velocity, acceleration
        Structure response at the damper location ``x_a`` (m), ``ẋ_a`` (m/s), ``ẍ_a`` (m/s²).
    damper_force
        Specimen force ``f_D`` (N), the value measured one tick earlier.

    Returns
    -------
    numpy.ndarray
        Motor force ``f`` (N) acting on the shaker mass (the slab feels ``−f``).
    """
    w = slab.omega
    return (
        -slab.mass * (acceleration + 2.0 * slab.damping_ratio * w * velocity + w**2 * displacement)
        - damper_force
    )


def shaker_velocity_command(
    previous_command: np.ndarray,
    slab_acceleration: np.ndarray,
    force: np.ndarray,
    shaker_mass: float,
    dt: float,
) -> np.ndarray:
    """Shaker relative-velocity command, 000 Eq. (3.10).

    Eq. (3.10) is Eq. (3.9) with ``ẍ_s(n)`` and ``f_D(n)`` replaced by the values of the
    previous tick. Written with the force of Eq. (3.6) (which already carries ``f_D(n−1)``):
    ``ẋ_e(n) = ẋ_e(n−1) + Δt (f(n)/m_e − ẍ_s(n−1))``, identical term by term to Eq. (3.10).

    Parameters
    ----------
    previous_command
        ``ẋ_e(n−1)`` (m/s).
    slab_acceleration
        Measured slab acceleration of the previous tick ``ẍ_s(n−1)`` (m/s²).
    force
        ``f(n)`` of Eq. (3.6) (N).
    shaker_mass
        ``m_e`` (kg).
    dt
        Sample time ``Δt`` (s).
    """
    return previous_command + dt * (force / shaker_mass - slab_acceleration)


def sensor_reading(m: dict[str, np.ndarray], name: str) -> np.ndarray:
    """What the controller reads of ``name``: the sensor value when the lab has sensors."""
    return m.get(f"measured_{name}", m[name])


class IFDLTest:
    """The IFDL real-time hybrid test loop (000 §3.3 steps 1–7, §4.5).

    Parameters
    ----------
    structure
        Hypothetical structure; its first device is the specimen.
    integrator
        Fixed-step integrator built for ``structure`` and ``dt``.
    ground_acceleration
        ``(N,)`` or ``(B, N)`` ground acceleration ``z̈`` (m/s²) at the samples.
    lab
        Physical side. An ideal lab takes ``shaker_force``; a lab with a real shaker takes
        ``shaker_command_voltage``, which the ``compensator`` makes from the Eq. (3.10)
        velocity command (000 §4.5 step 5). Both take ``damper_current``.
    slab
        The controller's model of the slab (Eq. (3.6) parameters).
    shaker_mass
        The controller's value of ``m_e`` (kg).
    batch
        Number of parallel runs ``B``.
    damper_current
        Constant current command of the specimen (A), ``(B,)`` or scalar (passive tests use 0 A).
    compensator
        Shaker compensation (000 Fig. 4.20): ``step(velocity_command, measured_velocity,
        measured_stroke) -> voltage``; required when the lab takes a voltage.
    limits
        Safety limits checked on every measurement; a trip ramps the command to zero over
        ``limits.ramp_time`` and ends the run, keeping every sample.
    """

    name = "ifdl"

    def __init__(
        self,
        structure: LinearStructure,
        integrator: StructureIntegrator,
        ground_acceleration: np.ndarray,
        lab: PhysicalSide,
        slab: IFDLSlab,
        shaker_mass: float,
        batch: int = 1,
        damper_current: float | np.ndarray = 0.0,
        compensator: Compensator | None = None,
        limits: SafetyLimits | None = None,
    ) -> None:
        if structure.n_devices < 1:
            raise ConfigError("structure", structure.device_names, "a structure with a damper")
        ag = np.atleast_2d(np.asarray(ground_acceleration, dtype=float))
        if ag.shape[0] not in (1, batch):
            raise ConfigError("excitation", ag.shape, f"1 or {batch} ground motions")
        self.voltage_driven = "shaker_command_voltage" in lab.command_channels
        if self.voltage_driven and compensator is None:
            raise ConfigError("controller", "(missing)", "a [controller] for a lab with a shaker")
        self.structure = structure
        self.integrator = integrator
        self.dt = integrator.dt
        self.ground_acceleration = np.broadcast_to(ag, (batch, ag.shape[1]))
        self.n_steps = ag.shape[1]
        self.lab = lab
        self.slab = slab
        self.shaker_mass = shaker_mass
        self.batch = batch
        self.damper_current = np.broadcast_to(np.asarray(damper_current, float), (batch,)).copy()
        self.compensator = compensator
        self.monitor = (
            SafetyMonitor(limits, motor_force_trips=not self.voltage_driven)
            if limits is not None
            else None
        )
        self.ramp_ticks = max(1, round(limits.ramp_time / self.dt)) if limits else 1
        self.gamma = structure.devices[:, 0].copy()
        n = structure.n_dof
        self.signal_units = dict(IFDL_SIGNALS)
        extra = {k: v for k, v in lab.measurement_channels.items() if k not in IFDL_SIGNALS}
        self.signal_units.update(extra)
        self.lab_signals = [
            name
            for name in self.signal_units
            if name in lab.measurement_channels and name != "shaker_velocity_command"
        ]
        self.floor_signals = [f"floor_velocity_{i + 1}" for i in range(n)] if n > 1 else []
        self.signal_units.update(dict.fromkeys(self.floor_signals, "m/s"))
        self.attributes: dict[str, object] = {
            "dof_names": list(structure.dof_names),
            "slab_mass": slab.mass,
            "shaker_mass": shaker_mass,
        }

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        lab = "shaker + compensation" if self.voltage_driven else "ideal transfer system"
        return f"IFDL hybrid test, {self.structure.n_dof}-DOF structure, {lab}"

    @property
    def events(self) -> list[Event]:
        """Events of the physical side (saturation, …) after a run."""
        events = list(getattr(self.lab, "events", []))
        if hasattr(self.lab, "summary_events"):
            events += self.lab.summary_events(self.ticks, self.dt)
        return events

    def reset(self) -> None:
        """Structure at rest, rig at rest, no force measured yet."""
        self.integrator.reset(self.batch, ag=self.ground_acceleration[:, 0])
        self.measurement = self.lab.reset(self.batch)
        self.velocity_command = np.zeros(self.batch)
        self.command: dict[str, np.ndarray] = {}
        if self.compensator is not None:
            self.compensator.reset(self.batch)
        self.trip: str | None = None
        self.trip_tick = 0
        self.safe = False
        self.ticks = 0

    def _ramp_down(self, k: int) -> dict[str, np.ndarray]:
        """After a trip: the last command scaled linearly to zero (the safe state)."""
        scale = max(0.0, 1.0 - (k - self.trip_tick) / self.ramp_ticks)
        command = dict(self.command)
        if self.voltage_driven:
            m = self.measurement
            self.velocity_command = self.trip_velocity_command * scale
            command["shaker_command_voltage"] = self.compensator.step(
                self.velocity_command,
                sensor_reading(m, "shaker_relative_velocity"),
                sensor_reading(m, "shaker_relative_displacement"),
            )
        else:
            command["shaker_force"] = self.command["shaker_force"] * scale
        self.safe = scale == 0.0
        return command

    def _command(self, k: int, x_a: np.ndarray, v_a: np.ndarray, a_a: np.ndarray) -> Signals:
        """000 §3.3 step 4 (and §4.5 step 5): the command of tick ``k``."""
        m = self.measurement
        f_d = sensor_reading(m, "damper_force")
        f = shaker_force(self.slab, x_a, v_a, a_a, f_d)  # Eq. (3.6)
        self.velocity_command = shaker_velocity_command(
            self.velocity_command,
            sensor_reading(m, "slab_acceleration"),
            f,
            self.shaker_mass,
            self.dt,
        )  # Eq. (3.10)
        command = {"shaker_force": f, "damper_current": self.damper_current}
        if self.voltage_driven:  # PID + band-pass compensation, Fig. 4.20
            command["shaker_command_voltage"] = self.compensator.step(
                self.velocity_command,
                sensor_reading(m, "shaker_relative_velocity"),
                sensor_reading(m, "shaker_relative_displacement"),
            )
        self.command = command
        return command

    def step(self, k: int, recorder: Recorder) -> None:
        """Tick ``k``: 000 §3.3 steps 1–5 (see the module docstring)."""
        ag = self.ground_acceleration
        integ = self.integrator
        if self.trip is None and k > 0:
            # steps 1–2: integrate t_{k−1} → t_k with the force measured at tick k−1 held
            f_d = sensor_reading(self.measurement, "damper_force")
            integ.step(ag[:, k - 1], ag[:, k], f_d[:, None])
        x_a = integ.displacement @ self.gamma  # step 3: response at the damper location
        v_a = integ.velocity @ self.gamma
        a_a = integ.acceleration @ self.gamma
        command = self._command(k, x_a, v_a, a_a) if self.trip is None else self._ramp_down(k)
        self.measurement = m = self.lab.exchange(k, command)  # step 5
        sample = {
            "ground_acceleration": ag[:, k],
            "structure_displacement": x_a,
            "structure_velocity": v_a,
            "structure_acceleration": a_a,
            "shaker_velocity_command": self.velocity_command,
        }
        sample.update({name: m[name] for name in self.lab_signals})
        for i, name in enumerate(self.floor_signals):
            sample[name] = integ.velocity[:, i]
        recorder.record(k, sample)
        self.ticks = k + 1
        if self.safe:  # the command has reached zero: the loop stops here
            raise LimitTrip(self.trip, time=self.trip_tick * self.dt)
        if self.monitor is not None and self.trip is None:
            self.trip = self.monitor.check(m)
            self.trip_tick = k
            self.trip_velocity_command = self.velocity_command
