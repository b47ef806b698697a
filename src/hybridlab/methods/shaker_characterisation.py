"""Characterisation of the IFDL shaker on the rig, 000 §4.4.1 and §5.3.

Two experiments of the dissertation drive the shaker alone (the slab and the specimen
attached, no numerical structure):

- **open loop** (§4.4.1): a band-limited white-noise *command voltage* goes straight to the
  servo driver in velocity-control mode; the measured relative velocity of the shaker mass
  gives the transfer function Eq. (4.7);
- **closed loop** (§5.3, Fig. 5.14): a band-limited white-noise *velocity command* goes
  through the PID + band-pass compensation of Fig. 4.20; command against realised velocity
  gives the compensated transfer function ``H_io`` of Eq. (4.8).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Pack, PhysicalSide, channel_index
from hybridlab.control.shaker_compensation import ShakerCompensator, compensator_step
from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field, excitation_samples, method
from hybridlab.signals.generators import band_limited_white_noise

FIELDS = ("controller", "shaker_relative_velocity", "shaker_relative_displacement", "compensator")


class ShakerCharacterisation:
    """Drive the shaker with a prescribed command, open or closed loop.

    Parameters
    ----------
    side
        A physical side whose first command is the shaker's servo voltage.
    command
        ``(N,)`` or ``(B, N)``: the command voltage (V) in open loop, the velocity command
        (m/s) in closed loop.
    dt
        Sample time (s).
    compensator
        ``None`` for the open-loop test; the Fig. 4.20 compensator for the closed loop.
    batch
        Number of parallel runs ``B``.
    """

    name = "shaker_characterisation"
    summary = (
        ("shaker_relative_velocity", 1e2, "kine"),
        ("shaker_command_voltage", 1.0, "V"),
    )
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = (
        "hybridlab.methods.shaker_characterisation",
        "characterisation_step",
        "characterisation_reset",
    )
    command_outputs: tuple[str | None, ...] = ()  # the reference before compensation
    output_channels: tuple[Channel, ...] = (Channel("shaker_velocity_command", "m/s"),)
    limits: list = []  # noqa: RUF012 - no trip limits in a characterisation test
    ramp_time = 0.2

    def __init__(
        self,
        side: PhysicalSide,
        command: np.ndarray,
        dt: float,
        compensator: ShakerCompensator | None = None,
        batch: int = 1,
    ) -> None:
        if side.command_channels[0].unit != "V":
            raise ConfigError("lab.type", "ideal", "a lab with a shaker ('ifdl')")
        self.side = side
        self.excitation = np.ascontiguousarray(np.atleast_2d(np.asarray(command, dtype=float)))
        self.n_steps = self.excitation.shape[1]
        self.dt = dt
        self.compensator = compensator
        self.batch = batch
        self.integrators: list = []
        self.attributes: dict[str, object] = {"loop": "open" if compensator is None else "closed"}

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        loop = "open loop (command voltage)" if self.compensator is None else "closed loop"
        return f"IFDL shaker characterisation, {loop}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`characterisation_step`."""
        b = self.batch
        pack = Pack(FIELDS, b)
        comp = self.compensator
        pack.add("controller", 0.0 if comp is None else 1.0)
        for name in ("shaker_relative_velocity", "shaker_relative_displacement"):
            pack.add(name, channel_index(self.side.measurement_channels, name))
        pack.add_block("compensator", comp.parameters(b) if comp else np.zeros((b, 1)))
        return pack.array(), comp.state_size if comp else 1


@njit(cache=True)
def characterisation_reset(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> None:
    """Compensator at rest."""
    s[:] = 0.0


@njit(cache=True)
def characterisation_step(
    k: int, p: np.ndarray, s: np.ndarray, x: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k``: command → (compensation) → voltage; no current in the damper."""
    if p[0] > 0.0:
        out[0] = x[k]
        command[0] = compensator_step(
            p[int(p[3]) :], s, out[0], measured[int(p[1])], measured[int(p[2])]
        )
    else:
        out[0] = 0.0
        command[0] = x[k]
    command[1] = 0.0


_COMMAND = {
    "type": Field("str", "white_noise", choices=("white_noise",)),
    "quantity": Field("str", choices=("voltage", "velocity")),
    "f_low": Field("frequency"),
    "f_high": Field("frequency"),
    "duration": Field("time"),
    "seed": Field("int", 0),
}


@method("shaker_characterisation", ("command", "specimen", "lab", "controller", "sensors"))
def _from_toml(ctx: Context) -> ShakerCharacterisation:
    """``[run] method = "shaker_characterisation"``: the shaker alone, open or closed loop."""
    table = dict(ctx.table("command"))
    if "rms" not in table:
        raise ConfigError("command.rms", "(missing)", "an RMS value such as '1 V' or '20 kine'")
    rms_given = table.pop("rms")  # its unit depends on the quantity
    v = ctx.read(table, "command", _COMMAND)
    kind = "voltage" if v["quantity"] == "voltage" else "velocity"
    v["rms"] = ctx.quantity(rms_given, kind, "command.rms")
    ctx.resolved["command"] = v
    ctx.excitation_frequency = v["f_high"]
    specimen = ctx.build("specimen", default={"type": "gavin"})
    lab = ctx.build("lab").with_specimen(specimen)
    if lab.command_channels[0].unit != "V":
        raise ConfigError("lab.type", "ideal", "'ifdl' (a lab with a shaker to characterise)")
    noise = band_limited_white_noise(
        v["rms"], v["f_low"], v["f_high"], v["duration"], ctx.dt, seed=v["seed"]
    )
    compensator = None
    if v["quantity"] == "velocity":
        compensator = ctx.build("controller", default={"type": "pid"})
    elif ctx.table("controller", required=False):
        raise ConfigError("controller", "(table)", "no [controller] for an open-loop voltage test")
    command = excitation_samples(ctx, noise.acceleration)  # run.duration, if given
    return ShakerCharacterisation(lab, command, ctx.dt, compensator=compensator)
