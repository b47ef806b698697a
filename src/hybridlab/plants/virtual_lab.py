"""The virtual lab: one generic physical side assembled from its parts.

A :class:`VirtualLab` is a transfer system (``plants/``), a specimen (``devices/``), the
D/A conversion of its commands and the sensors with their A/D conversion, stepped in
process by one compiled kernel. It is the same for every test method and rig: what differs
is only the parts it holds.

Measurement and truth
---------------------
``exchange`` returns two vectors in the slot order of :attr:`VirtualLab.truth_channels`:
the *measurement* — what the sensors read (noise, range, A/D quantisation) for each channel
with a sensor, the exact value for the others — which is all a method may use, and the
*truth*, the transfer system's exact state, kept for analysis only.

The safe stop
-------------
The lab owns the ramp of its commands on a stop (:mod:`hybridlab.contracts`, "The safe
stop"). Its state ends with ``[held (n_cmd), latched, applied (n_cmd)]``: ``applied`` is
the D/A-converted command of the last tick; at the first tick with ``ramp < 1`` it is
latched into ``held``, and from then on the lab applies
``rest + ramp (held − rest)`` to the transfer system — the method's command is ignored —
down to ``rest`` at ``ramp = 0``. The ramp is the drive signal after the D/A converter
(its quantisation is not applied to the blend; ``rest`` is exact).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, Pack
from hybridlab.devices.specimen import SPECIMENS, specimen_part
from hybridlab.parts import offsets
from hybridlab.plants.sensors import SENSOR_FIELDS, SensorChannel, sensor_read
from hybridlab.plants.transfer import transfer_part, transfer_step
from hybridlab.plants.transfer_kind import TRANSFERS, TransferSystem

LAB_FIELDS = (
    ("plant_kind", "1"), ("specimen_kind", "1"), ("n_commands", "1"), ("n_channels", "1"),
    ("seed", "1"), ("specimen_state", "1"), ("plant", "1"), ("specimen", "1"),
    ("sensors", "1"), ("dac", "1"), ("rest", "1"),
)  # fmt: skip
"""The header of :func:`lab_exchange`'s row (:class:`~hybridlab.contracts.Pack`): the
transfer system's and the specimen's kind codes, the numbers of commands and channels,
the noise seed, where the specimen's state starts, then where each block starts: the
transfer system's row, the specimen's, the sensor bank, the D/A bank and the commands'
rest values."""
L = offsets(LAB_FIELDS)
_OFF = len(SENSOR_FIELDS) + 1  # one flag + the sensor's parameters per channel


class VirtualLab:
    """A physical side simulated in process (DESIGN "PhysicalSide").

    Parameters
    ----------
    plant
        The transfer system.
    specimen
        The specimen model it loads (``None`` for a scripted side).
    sensors
        Measured channel → sensor (sensitivity, noise, range, A/D); other channels are
        measured exactly.
    dac
        Command channel → D/A conversion (as a sensor of sensitivity 1 V/V).
    seed
        Seed of the sensor noise (a counter-based sequence: the same in every member).
    """

    remote = False
    kernel = ("hybridlab.plants.virtual_lab", "lab_exchange", "lab_reset")
    """Its compiled pieces: :func:`lab_exchange` and :func:`lab_reset`."""

    def __init__(
        self,
        plant: TransferSystem,
        specimen: object | None = None,
        sensors: dict[str, SensorChannel] | None = None,
        dac: dict[str, SensorChannel] | None = None,
        seed: int = 0,
    ) -> None:
        self.plant = plant
        self.specimen = specimen
        self.sensors = dict(sensors or {})
        self.dac = dict(dac or {})
        self.seed = seed
        self.command_channels: tuple[Channel, ...] = plant.command_channels
        self.truth_channels: tuple[Channel, ...] = plant.truth_channels
        self.measurement_channels = self.truth_channels
        names = [c.name for c in self.truth_channels]
        for name in self.sensors:
            if name not in names:
                raise KeyError(f"no channel {name!r} to measure; the channels are {names}")
        self.sensed = tuple(c for c in self.truth_channels if c.name in self.sensors)

    @property
    def title(self) -> str:
        """What the lab is, in a few words."""
        return self.plant.title

    def with_specimen(self, specimen: object) -> VirtualLab:
        """The same lab loading ``specimen``."""
        return VirtualLab(self.plant, specimen, self.sensors, self.dac, self.seed)

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """The trip limits its transfer system declares, from ``{name: value}``."""
        return self.plant.limits(given)

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """Events of the transfer system after a run, from the final states ``(B, S)``."""
        return self.plant.events(
            state[:, : TRANSFERS.of(self.plant).state_of(self.plant)], n_ticks
        )

    def _bank(self, channels: tuple[Channel, ...], chosen: dict[str, SensorChannel]) -> list:
        rows: list[float] = []
        for ch in channels:
            sensor = chosen.get(ch.name)
            rows.extend((1.0, *sensor.row()) if sensor else (0.0,) * _OFF)
        return rows

    def compiled(self, batch: int) -> tuple[np.ndarray, int]:
        """The packed parameters ``(B, P)`` and the state size of :func:`lab_exchange`."""
        pack = Pack(tuple(name for name, _ in LAB_FIELDS), batch)
        plant_kind, plant_p, plant_size = transfer_part(self.plant, batch)
        spec_kind, spec_p = specimen_part(self.specimen, batch)
        spec_size = SPECIMENS.state_size(spec_kind)
        pack.add("plant_kind", plant_kind)
        pack.add("specimen_kind", spec_kind)
        pack.add("n_commands", len(self.command_channels))
        pack.add("n_channels", len(self.truth_channels))
        pack.add("seed", self.seed)
        pack.add("specimen_state", plant_size)
        pack.add_block("plant", plant_p)
        pack.add_block("specimen", spec_p)
        pack.add_block("sensors", np.array(self._bank(self.truth_channels, self.sensors)))
        pack.add_block("dac", np.array(self._bank(self.command_channels, self.dac)))
        pack.add_block("rest", np.array([c.rest for c in self.command_channels] or [0.0]))
        state = plant_size + spec_size + 2 * len(self.command_channels) + 1
        return pack.array(), state


@njit(cache=True)
def lab_reset(p: np.ndarray, s: np.ndarray, measurement: np.ndarray, truth: np.ndarray) -> None:
    """Everything at rest; the sensors' first reading of the rig at rest."""
    s[:] = 0.0
    truth[:] = 0.0
    _measure(p, -1, measurement, truth)


@njit(cache=True)
def _measure(p: np.ndarray, k: int, measurement: np.ndarray, truth: np.ndarray) -> None:
    """Sensor readings of tick ``k`` (``k = −1``: at rest, before the first tick)."""
    bank = int(p[L.sensors])
    n = int(p[L.n_channels])
    seed = int(p[L.seed])
    for i in range(n):
        row = bank + i * _OFF
        if p[row] > 0.0:
            measurement[i] = sensor_read(p[row + 1 : row + _OFF], truth[i], seed, (k + 1) * n + i)
        else:
            measurement[i] = truth[i]


@njit(cache=True)
def lab_exchange(
    k: int, p: np.ndarray, s: np.ndarray,
    command: np.ndarray, measurement: np.ndarray, truth: np.ndarray, ramp: float = 1.0,
) -> None:  # fmt: skip
    """Tick ``k``: D/A of ``command``, one sample of the transfer system and specimen, A/D
    of its channels into ``measurement``; the exact values into ``truth``.

    With ``ramp < 1`` (a stop, module docstring "The safe stop") the lab applies its own
    ramp ``rest + ramp (held − rest)`` of the command it applied last before the stop,
    instead of ``command``.
    """
    n_cmd = int(p[L.n_commands])
    spec_state = int(p[L.specimen_state])
    tail = s.size - 2 * n_cmd - 1
    held = s[tail : tail + n_cmd]
    applied = s[s.size - n_cmd :]
    if ramp < 1.0:
        if s[tail + n_cmd] == 0.0:  # the first tick of the stop: latch the drive
            held[:] = applied
            s[tail + n_cmd] = 1.0
        rest = p[int(p[L.rest]) :]
        for i in range(n_cmd):
            applied[i] = rest[i] + ramp * (held[i] - rest[i])
    else:
        dac = int(p[L.dac])
        for i in range(n_cmd):
            row = dac + i * _OFF
            applied[i] = command[i]
            if p[row] > 0.0:  # a D/A converter adds no noise
                applied[i] = sensor_read(p[row + 1 : row + _OFF], command[i], 0, 0)
    transfer_step(
        int(p[L.plant_kind]), k, p[int(p[L.plant]) :], s[:spec_state],
        int(p[L.specimen_kind]), p[int(p[L.specimen]) :], s[spec_state:tail],
        applied, truth,
    )  # fmt: skip
    _measure(p, k, measurement, truth)
