"""Units at the edges: the seed's units to SI and back, and clear errors."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hybridlab.errors import ConfigError
from hybridlab.units import G_STANDARD, format_quantity, parse_quantity, to_unit


@pytest.mark.parametrize(
    ("text", "kind", "si"),
    [
        ("30 gal", "acceleration", 0.30),
        ("0.3 g", "acceleration", 0.3 * 9.80665),
        ("150 kine", "velocity", 1.50),
        ("1 cm", "length", 0.01),
        ("248.53 t", "mass", 248_530.0),
        ("26.853 tonf", "mass", 26_853.0),  # 000 Table 2.1 writes the slab weight in tonf
        ("15.68 kN", "force", 15_680.0),
        ("1 tf", "force", 9806.65),
        ("344.43 kN/m", "stiffness", 344_430.0),
        ("200 kN*s/m", "damping", 200_000.0),
        ("200 kN·s/m", "damping", 200_000.0),
        ("6.32 kN/m/sec", "damping", 6320.0),  # 000 Table 2.1
        ("0.2648 kN/kine", "damping", 26_480.0),  # 000 Eq. (4.5) c0
        ("0.55 Hz", "frequency", 0.55),
        ("1 Hz", "angular_frequency", 2 * math.pi),
        ("1 ms", "time", 1e-3),
        ("500 mA", "current", 0.5),
        ("1.618 kJ", "energy", 1618.0),
        ("3.86 %", "ratio", 0.0386),
        ("10 V", "voltage", 10.0),
        (0.02, "ratio", 0.02),
        (248530, "mass", 248_530.0),
    ],
)
def test_parse_to_si(text: object, kind: str, si: float) -> None:
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("value", "kind", "needle"),
    [
        ("5 kg", "acceleration", "gal"),
        ("heavy", "mass", "248.53 t"),
        ("1 Hz", "length", "cm"),
        (True, "mass", "mass"),
        ([1, 2], "time", "ms"),
        ("nan m", "length", "length"),
    ],
)
def test_bad_values_name_the_key_and_the_expectation(
    value: object, kind: str, needle: str
) -> None:
    with pytest.raises(ConfigError) as err:
        parse_quantity(value, kind, key="structure.mass")
    message = str(err.value)
    assert message.startswith("structure.mass: got ")
    assert needle in message
    assert "\n" not in message


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_round_trip_through_display_units(x: float) -> None:
    for unit, kind in (("gal", "acceleration"), ("kine", "velocity"), ("kN", "force")):
        shown = to_unit(x, unit, kind)
        assert parse_quantity(f"{shown!r} {unit}", kind) == pytest.approx(x, rel=1e-12, abs=1e-12)


def test_format_quantity() -> None:
    assert format_quantity(0.30, "gal", "acceleration") == "30 gal"
    assert format_quantity(G_STANDARD, "g", "acceleration") == "1 g"
    assert format_quantity(15_680.0, "kN", "force") == "15.68 kN"
