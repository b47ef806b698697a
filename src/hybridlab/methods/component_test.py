"""Component test of a damper: displacement-controlled periodic loading (000 §2.7, §6.5;
001 Table 1, Table 2), with the coil current commanded by any semi-active control law.

The actuator (the servo of :mod:`hybridlab.plants.shake_table`) strokes the specimen along
a sine or a symmetric triangle of given amplitude and frequency. Each tick ``k``:

1. read the stroke, stroke velocity and force measured at tick ``k − 1``;
2. the control law turns them into the command current (a constant current, a square
   wave, PNS of 000 Table 6.1, …; :mod:`hybridlab.control.semi_active`);
3. command the actuator to the stroke of the waveform at ``t_k`` (and its velocity, by
   central differences of the waveform samples) and the damper to that current.

The identification tests of 000 §4.3.2 and 001 §2.1.1 are a batch over the currents of a
``passive`` law (``examples/mr_identification.toml``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Pack, PhysicalSide, channel_index
from hybridlab.control.semi_active import STATE_SIZE as LAW_STATE
from hybridlab.control.semi_active import SemiActiveLaw, law_current, law_reset
from hybridlab.errors import ConfigError
from hybridlab.parts import offsets
from hybridlab.registry import Context, Field, excitation_samples, method

FIELDS = (("dt", "s"), ("stroke", "1"), ("velocity", "1"), ("force", "1"), ("law", "1"))
"""The header of :func:`component_step`'s row (:class:`~hybridlab.contracts.Pack`): the
sample, the channel indices of the measured stroke, stroke velocity and force, and where
the law's row starts."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.stroke]``)."""


def loading_waveform(
    waveform: str, amplitude: float, frequency: float, duration: float, dt: float
) -> np.ndarray:
    """Stroke samples (m) at ``k dt`` over ``duration`` (s): ``A sin(2π f t)`` or the
    symmetric triangle of amplitude ``A`` starting at 0 upwards."""
    t = np.arange(int(np.floor(duration / dt + 1e-9)) + 1) * dt
    if waveform == "sine":
        return amplitude * np.sin(2 * np.pi * frequency * t)
    phase = (frequency * t + 0.25) % 1.0
    return amplitude * (1.0 - 4.0 * np.abs(phase - 0.5))


class ComponentTest:
    """Periodic displacement-controlled loading (module docstring) as a compiled part.

    Parameters
    ----------
    side
        A lab with the shake-table commands (``shake_table`` or ``numerical``).
    stroke
        ``(N,)`` or ``(B, N)`` stroke samples (m).
    dt
        Sample time (s).
    law
        The control law that sets the current.
    batch
        Number of parallel runs.
    """

    name = "component_test"
    summary = (("table_displacement", 1e3, "mm"), ("damper_force", 1e-3, "kN"))
    """Peaks ``hybridlab run`` prints: signal, scale from SI, unit."""
    kernel = ("hybridlab.methods.component_test", "component_step", "component_reset")
    command_outputs: tuple[str | None, ...] = ("stroke_command", None, "current_command")
    output_channels = (
        Channel("stroke_command", "m"),
        Channel("desired_force", "N"),
        Channel("current_command", "A"),
    )
    ramp_time = 0.2

    def __init__(
        self, side: PhysicalSide, stroke: np.ndarray, dt: float, law: SemiActiveLaw, batch: int = 1
    ) -> None:
        names = [c.name for c in side.command_channels]
        if names[:3] != [
            "table_displacement_command",
            "table_velocity_command",
            "damper_current_command",
        ]:
            raise ConfigError("lab.type", names, "'shake_table' or 'numerical'")
        self.side, self.dt, self.law, self.batch = side, dt, law, batch
        self.excitation = np.ascontiguousarray(np.atleast_2d(np.asarray(stroke, dtype=float)))
        self.n_steps = self.excitation.shape[1]
        self.index = [
            channel_index(side.measurement_channels, c)
            for c in ("table_displacement", "table_velocity", "damper_force")
        ]
        self.limits: list = []
        self.integrators: list = []
        self.attributes: dict[str, object] = {}

    @property
    def title(self) -> str:
        """One line saying what this test is."""
        return f"component test of an MR damper, {getattr(self.side, 'title', '')}"

    def compiled(self) -> tuple[np.ndarray, int]:
        """Packed parameters ``(B, P)`` and state size of :func:`component_step`."""
        pack = Pack(tuple(name for name, _ in FIELDS), self.batch)
        pack.add("dt", self.dt)
        for name, i in zip(("stroke", "velocity", "force"), self.index, strict=True):
            pack.add(name, i)
        pack.add_block("law", self.law.parameters(self.batch))
        return pack.array(), LAW_STATE


@njit(cache=True)
def component_reset(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> None:
    """The law's filters at rest."""
    s[:] = 0.0
    law_reset(p[int(p[P.law]) :], s)


@njit(cache=True)
def component_step(
    k: int, p: np.ndarray, s: np.ndarray, x: np.ndarray,
    measured: np.ndarray, command: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Tick ``k`` (module docstring, steps 1–3)."""
    dt = p[P.dt]
    n = x.size
    stroke = measured[int(p[P.stroke])]
    velocity = measured[int(p[P.velocity])]
    force = measured[int(p[P.force])]
    current, desired = law_current(k, p[int(p[P.law]) :], s, stroke, velocity, 0.0, force)
    lo, hi = max(k - 1, 0), min(k + 1, n - 1)
    command[0] = x[k]
    command[1] = (x[hi] - x[lo]) / ((hi - lo) * dt)
    command[2] = current
    out[0], out[1], out[2] = command[0], desired, command[2]


_LOADING = {
    "waveform": Field("str", "sine", choices=("sine", "triangle")),
    "amplitude": Field("length"),
    "frequency": Field("frequency"),
    "cycles": Field("dimensionless", None),
    "duration": Field("time", None),
}


@method("component_test", ("loading", "specimen", "control_law", "lab"))
def _from_toml(ctx: Context) -> ComponentTest:
    """``[run] method = "component_test"`` (module docstring). ``[loading]``: ``waveform``,
    ``amplitude``, ``frequency`` and ``cycles`` or ``duration``."""
    v = ctx.values("loading", _LOADING, required=True)
    if not (v["amplitude"] > 0 and v["frequency"] > 0):
        raise ConfigError(
            "loading.amplitude", v["amplitude"], "a positive amplitude and frequency"
        )
    if (v["cycles"] is None) == (v["duration"] is None):
        raise ConfigError("loading.cycles", v["cycles"], "either cycles or duration, not both")
    duration = v["duration"] if v["duration"] is not None else v["cycles"] / v["frequency"]
    ctx.excitation_frequency = v["frequency"]
    stroke = loading_waveform(v["waveform"], v["amplitude"], v["frequency"], duration, ctx.dt)
    specimen = ctx.build("specimen", default={"type": "gavin"})
    law = ctx.build("control_law", default={"type": "passive"})
    lab = ctx.build("lab", default={"type": "shake_table", "delay": "0 s"}).with_specimen(specimen)
    return ComponentTest(lab, excitation_samples(ctx, stroke), ctx.dt, law)
