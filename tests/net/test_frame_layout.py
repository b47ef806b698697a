"""The byte layout of a controller's frames: checks at assembly, exact round trips.

The bytes are compared with :func:`struct.pack` of the type and byte order written here,
and the values with the equation of the layout, ``SI = (raw · scale + offset) · f``.
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybridlab.contracts import Channel
from hybridlab.errors import ConfigError
from hybridlab.net.layout import FrameCodec, read_layout

COMMANDS = (Channel("drive", "V"),)
CHANNELS = (Channel("displacement", "m"), Channel("force", "N"))
SEQ = {"name": "sequence", "type": "u32", "role": "sequence"}


def layout(command: list[dict], measurement: list[dict] | None = None, **top: object):
    measurement = measurement or [
        SEQ,
        {"name": "displacement", "type": "f64", "unit": "mm"},
        {"name": "force", "type": "f64", "unit": "kN"},
    ]
    table = {"name": "t", **top, "command": [SEQ, *command], "measurement": measurement}
    return read_layout(table, COMMANDS, CHANNELS, Path("."))


def drive(**field: object) -> dict:
    return {"name": "drive", "type": "f64", "unit": "V", "range": ["-10 V", "10 V"], **field}


def round_trip(lay, value: float) -> tuple[bytes, float]:
    """Pack ``value`` as the drive command; the bytes and the value unpacked from them."""
    codec = FrameCodec(lay.command)
    field = lay.command[1]
    data = bytes(codec.pack([7, field.to_raw(value)]))
    return data, field.to_si(codec.unpack(data)[1])


@settings(max_examples=200, deadline=None)
@given(st.floats(-10.0, 10.0, width=32))
def test_an_f32_field_carries_every_binary32_value_exactly(value: float) -> None:
    data, back = round_trip(layout([drive(type="f32")]), value)
    assert data == struct.pack("<If", 7, value)
    assert back == value


I16 = drive(type="i16", scale=0.25, offset=-0.5, unit="mV", range=["-8 V", "8 V"])


@settings(max_examples=200, deadline=None)
@given(st.integers(-32000, 32000))
def test_an_i16_field_carries_each_count_exactly(count: int) -> None:
    volts = (count * 0.25 + -0.5) * 1e-3  # the layout's equation, mV to V
    data, back = round_trip(layout([I16]), volts)
    assert data == struct.pack("<Ih", 7, count)
    assert back == volts


def test_an_i16_count_is_the_nearest_and_a_command_beyond_the_type_is_held() -> None:
    field = layout([I16]).command[1]
    assert field.to_raw(0.9e-3 + 0.06e-3) == 6  # (0.96 mV + 0.5) / 0.25 = 5.84 → 6
    assert field.to_raw(10.0) == 32767  # (10000 mV + 0.5) / 0.25 = 40002


@settings(max_examples=200, deadline=None)
@given(st.floats(-10.0, 10.0))
def test_a_big_endian_frame_is_in_network_order_and_exact(value: float) -> None:
    data, back = round_trip(layout([drive()], byte_order="big"), value)
    assert data == struct.pack(">Id", 7, value)
    assert back == value


def test_fields_of_two_byte_orders_share_one_frame() -> None:
    lay = layout([drive(byte_order="big")])
    data, back = round_trip(lay, 1.5)
    assert data == struct.pack("<I", 7) + struct.pack(">d", 1.5)
    assert back == 1.5
    assert FrameCodec(lay.measurement).size == 4 + 8 + 8


@pytest.mark.parametrize(
    ("command", "measurement", "key", "expected"),
    [
        ([drive(unit="mm")], None, "lab.layout.command[1].unit", "a unit of drive's dimension"),
        ([drive(type="f16")], None, "lab.layout.command[1].type", "one of f64, f32"),
        ([drive(range=None)], None, "lab.layout.command[1].range", "the range the controller"),
        ([drive(type="i16", range=["-20 V", "20 V"], scale=1e-4)], None,
         "lab.layout.command[1].range", "a range the i16 field can carry"),
        ([drive(role="status")], None, "lab.layout.command[1].type", "an integer type"),
        ([], None, "lab.layout.command", "one field per command channel of the rig (drive)"),
        ([drive()], [SEQ, {"name": "displacement", "type": "f64", "unit": "m"}],
         "lab.layout.measurement", "one field per measurement channel"),
        ([drive()], [{"name": "force", "type": "f64", "unit": "N"},
                     {"name": "displacement", "type": "f64", "unit": "m"}],
         "lab.layout.measurement", "exactly one field with role = 'sequence'"),
        ([drive(), drive(name="again", channel="drive")], None, "lab.layout.command",
         "one field per command channel"),
    ],
)  # fmt: skip
def test_a_wrong_layout_is_refused_when_the_test_is_assembled(
    command: list, measurement: list | None, key: str, expected: str
) -> None:
    if command and command[0].get("range", "") is None:
        del command[0]["range"]
    with pytest.raises(ConfigError) as err:
        layout(command, measurement)
    assert err.value.key == key
    assert expected in err.value.expected
