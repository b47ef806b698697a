"""Figure of docs/rths.md "The energy balance": the interface energy of a linear numerical
substructure under a destabilising coupling delay.

Run from the repository root: ``.venv/bin/python docs/figures/make_rths_energy_figures.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.devices.specimen import LinearSpring
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.integrators import RK4
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures.builders import sdof

OUT = Path(__file__).resolve().parent
MASS, FREQUENCY, DT = 1000.0, 1.0, 1e-3  # kg, Hz, s
DELAY = 30  # samples


def run(delay: int) -> Result:
    """The SDOF of the test (1 Hz, 2 %, half its stiffness the specimen) under a 2 s burst."""
    numerical = sdof(MASS, FREQUENCY * np.sqrt(0.5), 0.02 * np.sqrt(2.0))
    spring = 0.5 * MASS * (2 * np.pi * FREQUENCY) ** 2
    t = np.arange(round(20.0 / DT) + 1) * DT
    ag = np.where(t < 2.0, np.sin(2 * np.pi * FREQUENCY * t), 0.0)
    lab = VirtualLab(IdealActuator(DT), LinearSpring(spring))
    return run_virtual(RTHSTest([RK4(numerical, DT)], ag, lab, coupling_delay=delay))


def delay_figure() -> None:
    """Displacement and ``−E_F`` with no coupling delay and with ``DELAY`` samples."""
    ideal, delayed = run(0), run(DELAY)
    t = np.arange(ideal["energy_input"][0].size) * DT
    e0 = np.abs(ideal["energy_input"][0]).max()
    peak0 = np.abs(ideal["floor_displacement_1"][0]).max()
    fig, (top, energy) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, constrained_layout=True)
    label = f"coupling delay {DELAY} ms"
    top.plot(t, 1e3 * ideal["floor_displacement_1"][0], "0.5", lw=0.8, label="no coupling delay")
    top.plot(t, 1e3 * delayed["floor_displacement_1"][0], "C3", lw=0.8, label=label)
    top.axhline(1.5e3 * peak0, color="k", ls=":", lw=0.8)
    top.axhline(-1.5e3 * peak0, color="k", ls=":", lw=0.8, label="1.5 × delay-free peak")
    top.set_ylim(-4e3 * peak0, 4e3 * peak0)
    top.set_ylabel("displacement [mm]")
    top.legend(loc="upper left", fontsize=8)
    energy.plot(t, -ideal["energy_interface"][0] / e0, "0.5", lw=1, label="no coupling delay")
    energy.plot(t, -delayed["energy_interface"][0] / e0, "C3", lw=1, label=label)
    energy.axhline(0.1, color="k", ls=":", lw=0.8, label="10 % of the input energy")
    energy.set_ylim(-0.3, 2.0)
    energy.set_ylabel("energy into the structure\nfrom the interface, −E_F / E_I [-]")
    energy.set_xlabel("time [s]")
    energy.set_xlim(0.0, 10.0)
    energy.legend(loc="upper left", fontsize=8)
    top.set_title("linear SDOF at 1 Hz, 2 %, specimen half its stiffness, 2 s sine burst")
    fig.savefig(OUT / "rths_interface_energy.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    delay_figure()
