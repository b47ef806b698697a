"""The executor: a non-finite state stops a member with an event and keeps its samples."""

from __future__ import annotations

import numpy as np

from hybridlab.contracts import Channel
from hybridlab.engine.executor import EXIT_INSTABILITY, exit_status, run_virtual
from hybridlab.integrators import RK4
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.scripted import ScriptedSide
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import sdof


def test_non_finite_measurement_stops_with_event_and_keeps_samples() -> None:
    dt, n, bad = 1e-3, 400, 250
    script = np.full((n, 1), 10.0)
    script[bad, 0] = np.inf  # a broken load cell at tick 250
    side = VirtualLab(
        ScriptedSide((Channel("specimen_force", "N"),), script, (Channel("command", "m"),))
    )
    ag = 0.5 * np.sin(2 * np.pi * 2.0 * np.arange(n) * dt)
    structure = sdof(1000.0, 2.0, 0.02, device_names=("specimen",))
    result = run_virtual(RTHSTest([RK4(structure, dt)], ag, side))
    kinds = [e.kind for e in result.events]
    assert kinds == ["numerical_instability"]
    # the measurement of tick 250 is non-finite: the run stops there, samples 0…249 kept
    assert result.n_steps == bad
    assert np.all(np.isfinite(result["floor_displacement_1"]))
    assert abs(result.events[0].time - bad * dt) < 1e-12
    assert exit_status(result) == EXIT_INSTABILITY
    # the samples kept are those of an untroubled run up to there
    clean = VirtualLab(
        ScriptedSide(
            (Channel("specimen_force", "N"),), np.full((n, 1), 10.0), (Channel("c", "m"),)
        )
    )
    full = run_virtual(RTHSTest([RK4(structure, dt)], ag, clean))
    np.testing.assert_array_equal(
        result["floor_displacement_1"], full["floor_displacement_1"][:, :bad]
    )


def test_interrupt_between_chunks_keeps_every_sample_so_far() -> None:
    dt, n = 1e-3, 5000
    ag = 0.5 * np.sin(2 * np.pi * 2.0 * np.arange(n) * dt)
    structure = sdof(1000.0, 2.0, 0.02, device_names=("specimen",))
    script = np.full((n, 1), 10.0)

    def side() -> VirtualLab:
        chans = (Channel("specimen_force", "N"),)
        return VirtualLab(ScriptedSide(chans, script, (Channel("command", "m"),)))

    calls = []

    def ctrl_c_after_three(k: int, total: int) -> None:
        calls.append(k)
        if len(calls) == 3:
            raise KeyboardInterrupt

    test = RTHSTest([RK4(structure, dt)], ag, side())
    result = run_virtual(test, progress=ctrl_c_after_three, chunk=700)
    assert [e.kind for e in result.events] == ["interrupted"]
    assert result.n_steps == 3 * 700
    full = run_virtual(RTHSTest([RK4(structure, dt)], ag, side()))
    np.testing.assert_array_equal(
        result["floor_displacement_1"], full["floor_displacement_1"][:, : 3 * 700]
    )
    assert exit_status(result) == 130
