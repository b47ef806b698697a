"""Identification tests of the EFT servo-system (003 "Identification of critical parameters").

Two setups of the actuator, each a method that records what :mod:`hybridlab.identify.servovalve`
fits:

- **flow curve** (003 "Servovalve flow property"): the actuator detached from the frame
  (``P_L = 0``) in stroke control follows 3 Hz sine stroke commands of 90, 80, 60, 40 and
  20 % of full stroke; the flow is the piston area times the piston velocity (central
  differences of the measured stroke), paired with the measured spool opening; the 21
  points of the curve at 10 % steps are fitted to all tests together.
  ``[command] type = "flow_curve"``, ``amplitude`` (fraction of full stroke, a batch list
  for the five tests), ``frequency``, ``duration``.
- **valve sweep** (003 "Servo valve response delay"): the main stage unpressurised, the
  piston at neutral, ``G_p = 1``, ``G_d = 0``: a 0–100 Hz sine sweep over 100 s with the
  amplitude of 20 % spool opening (25 mm of stroke command); the spool opening against the
  command gives Eq. (4). ``[command] type = "valve_sweep"``, ``amplitude`` (fraction of
  full stroke), ``f_start``, ``f_end``, ``duration``.

The command is the stroke command voltage ``10 V × fraction of full stroke``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Pack
from hybridlab.errors import ConfigError
from hybridlab.plants.eft_config_types import ActuatorSetup
from hybridlab.registry import Context, Field, excitation_samples, method


class ServoSystemTest:
    """A prescribed stroke-command voltage to the actuator in stroke or blocked mode.

    Parameters
    ----------
    setup
        The ``eft_actuator`` lab in mode ``"stroke"`` or ``"blocked"``.
    command
        ``(N,)`` or ``(B, N)`` stroke command voltage (V).
    dt
        Sample time (s).
    test
        ``"flow_curve"`` or ``"valve_sweep"`` (kept with the result for the fit).
    """

    name = "servovalve_identification"
    summary = (("spool_opening", 1e2, "%"), ("frame_displacement", 1e3, "mm"))
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.eft_identification", "identification_step",
              "identification_reset")  # fmt: skip
    output_channels = (Channel("stroke_command_voltage", "V"),)
    command_outputs: tuple[str | None, ...] = ("stroke_command_voltage",)
    batch = 1
    ramp_time = 0.2

    def __init__(self, setup: ActuatorSetup, command: np.ndarray, dt: float, test: str) -> None:
        self.side = setup.lab(dt)
        self.excitation = np.ascontiguousarray(np.atleast_2d(command))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.limits: list = []
        self.integrators: list = []
        h = setup.hydraulics
        self.attributes: dict[str, object] = {
            "identification_test": test,
            "piston_area": h.piston_area,
            "stroke_full_scale": h.stroke_full_scale,
            "p_gain": h.p_gain,
        }
        self.title = {
            "flow_curve": "servovalve flow curve, detached actuator in stroke control (003)",
            "valve_sweep": "servovalve sine sweep, piston blocked at neutral (003)",
        }[test]

    def compiled(self) -> tuple[np.ndarray, int]:
        """Nothing but the command."""
        return Pack(("unused",), self.batch).array(), 1


@njit(cache=True)
def identification_reset(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> None:
    """No state."""
    s[:] = 0.0


@njit(cache=True)
def identification_step(
    k: int, p: np.ndarray, s: np.ndarray, x: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: the prescribed command voltage."""
    out[0] = x[k]
    command[0] = out[0]


_COMMAND = {
    "type": Field("str", choices=("flow_curve", "valve_sweep")),
    "amplitude": Field("ratio"),
    "frequency": Field("frequency", 3.0),
    "f_start": Field("frequency", 0.0),
    "f_end": Field("frequency", 100.0),
    "duration": Field("time"),
}


def stroke_command(v: dict[str, Any], dt: float) -> np.ndarray:
    """The command voltage of ``[command]``: a sine at ``frequency`` (flow curve) or a
    linear sweep ``f_start → f_end`` (valve), ``10 V × amplitude``."""
    n = int(np.floor(v["duration"] / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    if v["type"] == "flow_curve":
        phase = 2 * np.pi * v["frequency"] * t
    else:
        rate = (v["f_end"] - v["f_start"]) / v["duration"]
        phase = 2 * np.pi * (v["f_start"] * t + 0.5 * rate * t**2)
    return 10.0 * v["amplitude"] * np.sin(phase)


@method("servovalve_identification", ("command", "lab"))
def _from_toml(ctx: Context) -> ServoSystemTest:
    """``[run] method = "servovalve_identification"``."""
    v = ctx.values("command", _COMMAND, required=True)
    if not 0 < v["amplitude"] <= 1:
        raise ConfigError(
            "command.amplitude", v["amplitude"], "a fraction of full stroke in (0, 1]"
        )
    if not v["duration"] > 0:
        raise ConfigError("command.duration", v["duration"], "a positive duration")
    setup = ctx.build("lab")
    want = "stroke" if v["type"] == "flow_curve" else "blocked"
    if not isinstance(setup, ActuatorSetup) or setup.mode != want:
        expected = f"'{want}' for a {v['type']} test (lab type 'eft_actuator')"
        raise ConfigError("lab.mode", getattr(setup, "mode", None), expected)
    ctx.excitation_frequency = v["frequency"] if v["type"] == "flow_curve" else v["f_end"]
    command = excitation_samples(ctx, stroke_command(v, ctx.dt))  # run.duration, if given
    return ServoSystemTest(setup, command, ctx.dt, v["type"])
