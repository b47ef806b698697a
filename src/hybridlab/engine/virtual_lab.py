"""Virtual labs: the physical side simulated in-process.

:class:`IdealIFDLLab` is the IFDL rig behind an *ideal* transfer system: the commanded
motor force reaches the slab unchanged, optionally after a pure delay ``δt`` (000 §3.5,
§5.4). It is what the dissertation's "estimated" simulations use.

:class:`IFDLLab` is the lab as it is: the velocity-mode servo shaker of 000 Eq. (4.7)
driven by a command voltage, the motor-force saturation of Table 5.1 and the sensors of
000 §2.3 with the A/D of Table 2.8.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hybridlab.engine.physical_side import Signals
from hybridlab.engine.result import Event
from hybridlab.errors import ConfigError
from hybridlab.plants.ifdl import IFDLRig
from hybridlab.plants.sensors import SensorChannel, SensorSet
from hybridlab.plants.shaker import VelocityModeShaker

IFDL_MEASUREMENTS: dict[str, str] = {
    "slab_displacement": "m",
    "slab_velocity": "m/s",
    "slab_acceleration": "m/s^2",
    "damper_force": "N",
    "damper_current": "A",
    "shaker_force": "N",
    "shaker_relative_velocity": "m/s",
    "shaker_relative_displacement": "m",
}


def rig_signals(rig: IFDLRig, current: np.ndarray) -> Signals:
    """The true state of the rig as named signals (:data:`IFDL_MEASUREMENTS`)."""
    signals = {name: getattr(rig, name) for name in IFDL_MEASUREMENTS if name != "damper_current"}
    signals["damper_current"] = current
    return signals


class ForceDelay:
    """Pure delay of a sampled force by ``δt`` (s), linearly interpolated between samples.

    ``f_out(t_k) = f_in(t_k − δt)``; zero before the first input arrives. ``δt = 0`` passes
    the input through.
    """

    def __init__(self, delay: float, dt: float) -> None:
        if not (math.isfinite(delay) and delay >= 0):
            raise ConfigError("lab.delay", delay, "a delay of 0 s or more")
        self.samples = delay / dt
        self.whole = math.floor(self.samples)
        self.fraction = self.samples - self.whole
        self.length = self.whole + 2
        self.reset(1)

    def reset(self, batch: int) -> None:
        """Empty the delay line."""
        self.buffer = np.zeros((self.length, batch))
        self.head = 0

    def step(self, value: np.ndarray) -> np.ndarray:
        """Push the input of this sample; return the delayed output."""
        if self.samples == 0:
            return value
        self.buffer[self.head] = value
        i0 = (self.head - self.whole) % self.length
        i1 = (self.head - self.whole - 1) % self.length
        self.head = (self.head + 1) % self.length
        return (1.0 - self.fraction) * self.buffer[i0] + self.fraction * self.buffer[i1]


class IdealIFDLLab:
    """The IFDL rig driven by an ideal (optionally delayed) force transfer system.

    Commands: ``shaker_force`` (N, the motor force of Eq. (3.5)/(3.6)) and
    ``damper_current`` (A). Measurements: :data:`IFDL_MEASUREMENTS`.

    Parameters
    ----------
    rig
        The slab, shaker mass and specimen.
    delay
        Force transmission delay ``δt`` (s), 000 §3.5 Eq. (3.11).
    """

    command_channels: ClassVar[dict[str, str]] = {"shaker_force": "N", "damper_current": "A"}
    measurement_channels: ClassVar[dict[str, str]] = IFDL_MEASUREMENTS

    def __init__(self, rig: IFDLRig, delay: float = 0.0) -> None:
        self.rig = rig
        self.delay = ForceDelay(delay, rig.dt)

    def _measure(self, current: np.ndarray) -> Signals:
        return rig_signals(self.rig, current)

    def reset(self, batch: int) -> Signals:
        self.rig.reset(batch)
        self.delay.reset(batch)
        return self._measure(np.zeros(batch))

    def exchange(self, k: int, command: Signals) -> Signals:
        current = command["damper_current"]
        self.rig.step_force(self.delay.step(command["shaker_force"]), current)
        return self._measure(current)


class IFDLLab:
    """The IFDL rig with its real transfer system: the velocity-mode shaker of Eq. (4.7).

    Command: ``shaker_command_voltage`` (V) and ``damper_current`` (A). Each tick the
    shaker's servo dynamics (:class:`~hybridlab.plants.shaker.VelocityModeShaker`) turn the
    held voltage into a relative-velocity change of the shaker mass, which drives the slab
    through the inertia force of Eq. (3.3). The motor can give at most ``motor_force``
    (000 Table 5.1: 15.68 kN): when the required force is larger, the force saturates, the
    shaker mass accelerates only as far as that force allows, and the saturation is
    counted and reported as an event. The sensors (000 §2.3, Table 2.8) return
    ``measured_*`` channels next to the true values.

    Parameters
    ----------
    rig
        Slab, shaker mass and specimen.
    shaker
        Command-voltage → relative-velocity dynamics of the servo shaker.
    sensors
        Sensor models; ``None`` measures exactly.
    motor_force
        Saturation of the motor force (N); ``None`` for an unlimited motor.
    dac
        D/A conversion of the command voltage (sensitivity 1 V/V: saturation at the module's
        range and quantisation; the DSP's module is 16 bit over ±10 V, 000 Table 2.9);
        ``None`` passes the voltage exactly.
    """

    command_channels: ClassVar[dict[str, str]] = {
        "shaker_command_voltage": "V",
        "damper_current": "A",
    }

    def __init__(
        self,
        rig: IFDLRig,
        shaker: VelocityModeShaker,
        sensors: SensorSet | None = None,
        motor_force: float | None = None,
        dac: SensorChannel | None = None,
    ) -> None:
        if motor_force is not None and not motor_force > 0:
            raise ConfigError("limits.motor_force", motor_force, "a positive force")
        self.rig = rig
        self.shaker = shaker
        self.sensors = sensors
        self.motor_force = motor_force
        self.dac = dac
        self.measurement_channels = dict(IFDL_MEASUREMENTS)
        self.measurement_channels["shaker_command_voltage"] = "V"
        if sensors is not None:
            self.measurement_channels.update(
                {f"measured_{n}": IFDL_MEASUREMENTS[n] for n in sensors.channels}
            )
        self.events: list[Event] = []

    def _measure(self, current: np.ndarray, voltage: np.ndarray) -> Signals:
        truth = rig_signals(self.rig, current)
        truth["shaker_command_voltage"] = voltage
        if self.sensors is not None:
            truth.update(self.sensors.read(truth))
        return truth

    def reset(self, batch: int) -> Signals:
        self.rig.reset(batch)
        self.shaker.reset(batch)
        if self.sensors is not None:
            self.sensors.reset()
        self.saturated_ticks = np.zeros(batch, dtype=int)
        self.events = []
        return self._measure(np.zeros(batch), np.zeros(batch))

    def exchange(self, k: int, command: Signals) -> Signals:
        voltage = command["shaker_command_voltage"]
        if self.dac is not None:
            voltage = self.dac.measure(voltage, self.sensors.rng if self.sensors else None)
        current = command["damper_current"]
        r = self.rig
        dt = r.dt
        self.shaker.step(voltage)
        a_e = self.shaker.acceleration  # the servo's mean relative acceleration over the tick
        before = r.state()
        v_e = before.shaker_relative_velocity + a_e * dt
        x_e = before.shaker_relative_displacement + 0.5 * dt * (
            before.shaker_relative_velocity + v_e
        )
        r.step_shaker_acceleration(a_e, v_e, x_e, current)
        if self.motor_force is not None:
            over = np.abs(r.shaker_force) > self.motor_force
            if np.any(over):  # the motor cannot give that force: saturate it
                free = r.state()
                r.restore(before)
                r.step_force(
                    np.clip(free.shaker_force, -self.motor_force, self.motor_force), current
                )
                r.restore(r.state().where(over, free))
                if not self.saturated_ticks.any():
                    self.events.append(
                        Event(
                            time=k * dt,
                            kind="saturation",
                            message=f"motor force saturated at {self.motor_force / 1e3:.2f} kN",
                        )
                    )
                self.saturated_ticks += over
        return self._measure(current, voltage)

    def summary_events(self, n_ticks: int, dt: float) -> list[Event]:
        """Events at the end of a run: how long the motor force was saturated."""
        if not self.saturated_ticks.any():
            return []
        worst = int(self.saturated_ticks.max())
        return [
            Event(
                time=n_ticks * dt,
                kind="saturation",
                message=(
                    f"motor force saturated during {worst} ticks ({worst * dt:.3f} s, "
                    f"{100 * worst / max(n_ticks, 1):.1f} % of the run)"
                ),
            )
        ]
