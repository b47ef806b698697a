"""Named fields: layouts of blocks whose lengths are set by counts (hybridlab.parts).

A layout's starts are checked against running sums written here from the lengths, the
compiled ``slot`` against the Python ``starts``, and every declared output layout of the
methods against the channels it names; the state layouts of the plants against the
lengths their docstrings give.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from hybridlab.devices import mr_specimens
from hybridlab.integrators import nonlinear
from hybridlab.methods.eft import EFT_OUTPUTS
from hybridlab.methods.eft_shear_frame import SHEAR_EFT_OUTPUTS
from hybridlab.methods.ifdl import IFDL_OUTPUTS
from hybridlab.methods.nonlinear_rths import NONLINEAR_RTHS_OUTPUTS
from hybridlab.methods.rths import RTHS_OUTPUTS
from hybridlab.methods.rths_opensees import OPENSEES_OUTPUTS
from hybridlab.methods.shake_table_rths import ST_RTHS_OUTPUTS
from hybridlab.parts import PartError, channels, layout, slot, starts
from hybridlab.plants import coupler, eft_shear_frame, ifdl, servo_hydraulic, shaker

FIELDS = (
    ("time", "s"),
    ("x", "m", "floors"),
    ("pair", "1", 2),
    ("forces", "N", "3 * devices + floors"),
    ("tail", "1", "2 + devices"),
    ("last", "J"),
)
COUNTS = ("floors", "devices")


def _running_sums(floors: int, devices: int) -> list[int]:
    """Where each field of FIELDS starts, and the end, summed by hand from its length."""
    lengths = [1, floors, 2, 3 * devices + floors, 2 + devices, 1]
    return [0, *np.cumsum(lengths).tolist()]


F = layout(FIELDS, COUNTS)


@njit(cache=False)
def _slots(floors: int, devices: int) -> np.ndarray:
    counts = (floors, devices)
    out = np.empty(7, dtype=np.int64)
    out[0] = slot(F.time, counts)
    out[1] = slot(F.x, counts)
    out[2] = slot(F.pair, counts)
    out[3] = slot(F.forces, counts)
    out[4] = slot(F.tail, counts)
    out[5] = slot(F.last, counts)
    out[6] = slot(F.end, counts)
    return out


@pytest.mark.parametrize(("floors", "devices"), [(0, 0), (1, 1), (3, 2), (10, 4)])
def test_starts_are_the_running_sums_of_the_lengths(floors: int, devices: int) -> None:
    expected = _running_sums(floors, devices)
    assert list(starts(FIELDS, floors=floors, devices=devices)) == expected
    assert _slots(floors, devices).tolist() == expected


def test_a_form_is_the_constant_and_one_coefficient_per_count() -> None:
    assert F.forces == (3, 1, 0)  # 1 + floors + 2
    assert F.tail == (3, 2, 3)  # + 3·devices + floors
    assert F.end == (6, 2, 4)


def test_channels_are_named_by_field_and_numbered_in_a_block() -> None:
    got = channels(FIELDS[:3], floors=2, devices=0)
    assert [(c.name, c.unit) for c in got] == [
        ("time", "s"),
        ("x_1", "m"),
        ("x_2", "m"),
        ("pair_1", "1"),
        ("pair_2", "1"),
    ]


@pytest.mark.parametrize(
    "size", ["floors * floors", "its shaker's", "2.5 * floors", "floors - 1", "rooms"]
)
def test_a_length_that_is_not_a_sum_of_counts_is_refused(size: str) -> None:
    with pytest.raises(PartError, match=r"field 'bad'.*floors, devices"):
        layout((("ok", "1"), ("bad", "1", size)), COUNTS)


OUTPUTS = {
    "rths": (RTHS_OUTPUTS, {"floors": 3, "devices": 2, "references": 1}),
    "nonlinear_rths": (NONLINEAR_RTHS_OUTPUTS, {"floors": 4, "devices": 2}),
    "rths_opensees": (OPENSEES_OUTPUTS, {"floors": 2, "devices": 2, "imposed": 1}),
    "shake_table_rths": (ST_RTHS_OUTPUTS, {"floors": 3}),
    "ifdl": (IFDL_OUTPUTS, {"floors": 5}),
    "eft": (EFT_OUTPUTS, {}),
    "shear_eft": (SHEAR_EFT_OUTPUTS, {"floors": 3}),
}


@pytest.mark.parametrize("name", sorted(OUTPUTS))
def test_each_output_slot_holds_the_channel_of_its_field(name: str) -> None:
    fields, counts = OUTPUTS[name]
    named = [c.name for c in channels(fields, **counts)]
    at = starts(fields, **counts)
    assert len(named) == at.end
    for field, start in zip(fields, at, strict=False):
        assert named[start] in (field[0], f"{field[0]}_1")


def test_the_interface_outputs_come_first_in_the_order_of_every_actuator_rths() -> None:
    n, n_dev = 3, 2
    at = starts(RTHS_OUTPUTS, floors=n, devices=n_dev, references=0)
    # ground acceleration, n displacements, n velocities, n_dev commands, n_dev targets
    assert at.floor_velocity == 1 + n
    assert at.displacement_command == 1 + 2 * n
    assert at.target_displacement == 1 + 2 * n + n_dev
    assert at.reference_displacement == 1 + 2 * n + 2 * n_dev


def test_the_plants_state_layouts_have_the_lengths_of_their_docstrings() -> None:
    # IFDL rig: 8 motion values, 2 saturation counters, the delay head, 8 saved, 2 + 2
    # centring states, then the shaker's own state
    assert ifdl.X.shaker == 8 + 3 + 8 + 4
    # servo-hydraulic: z (5 values) and the 4 RK4 slopes and the stage point
    assert servo_hydraulic.STATE_SIZE == 5 * 6
    # shaker of order n: v, stroke, acceleration, x (n), next x (n)
    for n in (1, 4):
        assert starts(shaker.SHAKER_STATE, states=n).end == 3 + 2 * n
        assert starts(shaker.SHAKER_FIELDS, states=n, entries=n * n).end == 2 + n * n + 2 * n + 1
    # shear frame of n floors: y = 5n + 2, the stories' 2n, 5 RK4 blocks of y's length
    for n in (1, 3):
        size = 5 * n + 2
        assert starts(eft_shear_frame.SHEAR_FRAME_STATE, floors=n).end == size + 2 * n + 5 * size
    # the coupler's Gauss-Newton scratch: strokes, an n × 3 tangent, 3 × 3 and 3
    assert coupler.setup_scratch_size(2) == 2 + 6 + 9 + 3


def test_the_nonlinear_integrators_state_layout_has_the_length_of_its_docstring() -> None:
    # 12 vectors of n; per element 2 law states, 2 trial states, a force and a deformation;
    # 4 energies and HHT's residual; one force per device
    for n, ne, nd in ((1, 1, 1), (5, 5, 2), (10, 12, 0)):
        at = starts(nonlinear.STATE, dofs=n, elements=ne, devices=nd)
        assert (at.law_state, at.energy_input) == (12 * n, 12 * n + 6 * ne)
        assert nonlinear.state_size(n, ne, nd) == 12 * n + 6 * ne + 5 + nd


def test_one_commit_kernel_finds_the_driver_in_a_gavin_and_a_bingham_row() -> None:
    # driven_specimen_commit reads the driver's pole and sample through G for both rows
    assert (mr_specimens.G.driver_pole, mr_specimens.G.dt) == (6, 7)
    assert (mr_specimens.B.driver_pole, mr_specimens.B.dt) == (6, 7)
