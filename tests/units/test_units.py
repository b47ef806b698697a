"""Units at the edges: the seed's units to SI and back, and clear errors."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hybridlab.errors import ConfigError
from hybridlab.units import (
    G_STANDARD,
    SI_UNIT,
    format_quantity,
    parse_quantity,
    to_unit,
    unit_factor,
    units_of,
)

KINDS = (
    "length",
    "velocity",
    "acceleration",
    "mass",
    "force",
    "stiffness",
    "damping",
    "frequency",
    "angular_frequency",
    "time",
    "current",
    "voltage",
    "energy",
    "density",
    "pressure",
    "area",
    "volume",
    "flow_rate",
    "leakage",
    "ratio",
    "dimensionless",
)


@pytest.mark.parametrize(
    ("text", "kind", "si"),
    [
        ("30 gal", "acceleration", 0.30),
        ("3000 psi", "pressure", 3000 * 6894.757293168361),
        ("20 MPa", "pressure", 20e6),
        ("11.7 in^2", "area", 11.7 * 0.0254**2),
        ("1.92 l", "volume", 1.92e-3),
        ("341 l/min", "flow_rate", 341e-3 / 60),
        ("5e-11 m^3/(s*Pa)", "leakage", 5e-11),
        ("2.7 t/m^3", "density", 2700.0),
        ("0.3 g", "acceleration", 0.3 * 9.80665),
        ("1 m/s2", "acceleration", 1.0),
        ("1 m/s^2", "acceleration", 1.0),
        ("25 cm/s²", "acceleration", 0.25),
        ("1 cm/sec^2", "acceleration", 0.01),  # the Kobe record's header
        ("150 kine", "velocity", 1.50),
        ("1 cm", "length", 0.01),
        ("248.53 t", "mass", 248_530.0),
        ("248530 kg", "mass", 248_530.0),
        ("2 tonne", "mass", 2000.0),
        ("2 ton", "mass", 2000.0),
        ("26.853 tonf", "mass", 26_853.0),  # 000 Table 2.1 writes the slab weight in tonf
        ("26.853 tf", "mass", 26_853.0),
        ("15.68 kN", "force", 15_680.0),
        ("1 tf", "force", 9806.65),
        ("1 tonf", "force", 9806.65),
        ("1 kgf", "force", 9.80665),
        ("344.43 kN/m", "stiffness", 344_430.0),
        ("200 kN*s/m", "damping", 200_000.0),
        ("200 kN·s/m", "damping", 200_000.0),
        ("6.32 kN/m/sec", "damping", 6320.0),  # 000 Table 2.1: kN per (m/sec)
        ("6.32 kN/(m/s)", "damping", 6320.0),
        ("0.2648 kN/kine", "damping", 26_480.0),  # 000 Eq. (4.5) c0
        ("0.55 Hz", "frequency", 0.55),
        ("1.0 rad/s", "angular_frequency", 1.0),
        ("1 Hz", "angular_frequency", 2 * math.pi),  # a hertz is one cycle per second
        ("1 ms", "time", 1e-3),
        ("2 min", "time", 120.0),
        ("500 mA", "current", 0.5),
        ("1.618 kJ", "energy", 1618.0),
        ("1 kN*m", "energy", 1000.0),
        ("3.86 %", "ratio", 0.0386),
        ("2 %", "ratio", 0.02),
        ("10 V", "voltage", 10.0),
        (0.02, "ratio", 0.02),
        ("0.02", "ratio", 0.02),
        (1.5, "dimensionless", 1.5),
        (3, "dimensionless", 3.0),
    ],
)
def test_parse_to_si(text: object, kind: str, si: float) -> None:
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "kind", "si"),
    [
        ("5 mN", "force", 0.005),
        ("5 MN", "force", 5e6),
        ("1 ms", "time", 1e-3),
        ("1 Ms", "time", 1e6),
        ("1 mm", "length", 1e-3),
        ("1 Mm", "length", 1e6),
    ],
)
def test_prefixes_are_case_sensitive(text: str, kind: str, si: float) -> None:
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-12)


def test_field_units_match_their_definitions() -> None:
    assert unit_factor("gal", "acceleration") == pytest.approx(
        unit_factor("cm/s^2", "acceleration"), rel=1e-15
    )
    assert unit_factor("gal", "acceleration") == pytest.approx(0.01, rel=1e-15)
    assert unit_factor("kine", "velocity") == pytest.approx(unit_factor("cm/s", "velocity"))
    assert unit_factor("kine", "velocity") == pytest.approx(0.01, rel=1e-15)
    assert unit_factor("g", "acceleration") == G_STANDARD
    tonf = 1000.0 * unit_factor("kgf", "force")
    assert unit_factor("tonf", "force") == pytest.approx(tonf, rel=1e-15)
    assert unit_factor("tf", "force") == pytest.approx(9806.65, rel=1e-15)
    assert unit_factor("tonf", "force") == pytest.approx(
        1000.0 * unit_factor("kg", "mass") * G_STANDARD, rel=1e-15
    )
    for name in ("t", "tonne", "ton", "tonf", "tf"):
        assert unit_factor(name, "mass") == pytest.approx(1000.0, rel=1e-15)
    assert unit_factor("sec", "time") == 1.0
    assert unit_factor("kN/kine", "damping") == pytest.approx(1e5, rel=1e-15)
    assert unit_factor("Hz", "angular_frequency") == pytest.approx(2 * math.pi, rel=1e-15)


@pytest.mark.parametrize(
    ("value", "kind", "needle"),
    [
        (248.53, "mass", "'248.53 t'"),
        (248530, "mass", "kg"),
        ("248.53", "mass", "'248.53 t'"),
        (0.001, "time", "'1 ms'"),
        (1.0, "frequency", "'1 Hz'"),
        (0.05, "acceleration", "gal"),
        (0.0, "damping", "kN*s/m"),
    ],
)
def test_bare_number_refused_for_a_dimensional_kind(value: object, kind: str, needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_quantity(value, kind, key="structure.mass")
    message = str(err.value)
    assert message.startswith(f"structure.mass: got {value!r}, expected ")
    assert "with a unit" in message and needle in message


@pytest.mark.parametrize(
    ("value", "kind"),
    [
        ("3 m", "force"),
        ("5 kg", "acceleration"),
        ("1 Hz", "length"),
        ("500 g", "mass"),  # g is standard gravity, never the gram
        ("1 rad/s", "frequency"),
        ("1 1/s", "angular_frequency"),  # no angle: ambiguous
        ("20 dB", "ratio"),
        ("2 m", "ratio"),
        ("1 kN/m/s", "stiffness"),
    ],
)
def test_wrong_dimension_refused(value: str, kind: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_quantity(value, kind, key="lab.motor_force")
    message = str(err.value)
    assert message.startswith(f"lab.motor_force: got {value!r}, expected ")
    assert kind.replace("_", " ") in message and "such as" in message
    with pytest.raises(KeyError):
        unit_factor(value.split(" ", 1)[1], kind)


@pytest.mark.parametrize(
    ("value", "kind", "needle"),
    [
        ("5 kg", "acceleration", "gal"),
        ("heavy", "mass", "248.53 t"),
        ("1 Hz", "length", "cm"),
        (True, "mass", "mass"),
        (True, "ratio", "ratio"),
        ([1, 2], "time", "ms"),
        ("nan m", "length", "length"),
        ("1e999 m", "length", "length"),
        (float("inf"), "ratio", "ratio"),
        ("5 furlongs", "mass", "kg"),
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


def test_every_kind_has_an_si_unit_and_listed_units() -> None:
    assert set(SI_UNIT) == set(KINDS)
    for kind in KINDS:
        assert units_of(kind)
        if SI_UNIT[kind]:
            assert unit_factor(SI_UNIT[kind], kind) == 1.0
            for unit in units_of(kind):
                assert unit_factor(unit, kind) > 0.0
    with pytest.raises(ValueError):
        parse_quantity("1 m", "furlongs")


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_round_trip_through_display_units(x: float) -> None:
    for unit, kind in (("gal", "acceleration"), ("kine", "velocity"), ("kN", "force")):
        shown = to_unit(x, unit, kind)
        assert parse_quantity(f"{shown!r} {unit}", kind) == pytest.approx(x, rel=1e-12, abs=1e-12)


def test_format_quantity() -> None:
    assert format_quantity(0.30, "gal", "acceleration") == "30 gal"
    assert format_quantity(G_STANDARD, "g", "acceleration") == "1 g"
    assert format_quantity(15_680.0, "kN", "force") == "15.68 kN"
    assert to_unit(2 * math.pi, "Hz", "angular_frequency") == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("text", "unit", "si"),
    [("20 mm", "m", 0.02), ("50 kN/s", "N/s", 5e4), ("300 gal", "m/s/s", 3.0), (1.5, "", 1.5)],
)
def test_parse_in_reads_any_unit_of_a_channel_dimension(
    text: object, unit: str, si: float
) -> None:
    from hybridlab.units import parse_in

    assert parse_in(text, unit) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "unit"), [("20 kN", "m"), (20, "m"), ("x mm", "m"), ("inf m", "m")]
)
def test_parse_in_refuses_another_dimension_or_a_bare_number(text: object, unit: str) -> None:
    from hybridlab.units import parse_in

    with pytest.raises(ConfigError, match="expected"):
        parse_in(text, unit, "limits.channels.x")


def _start(cache: Path) -> subprocess.CompletedProcess[str]:
    """A fresh interpreter that reads '30 gal' with the cache folder ``cache``."""
    code = (
        "from hybridlab.units import parse_quantity;"
        "print(parse_quantity('30 gal', 'acceleration'))"
    )
    env = dict(os.environ, HYBRIDLAB_CACHE=str(cache))
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)


def test_pint_definitions_are_cached_and_a_half_written_cache_is_parsed_again(
    tmp_path: Path,
) -> None:
    first = _start(tmp_path)
    assert first.returncode == 0, first.stderr
    assert float(first.stdout) == pytest.approx(0.30, rel=1e-12)  # 30 gal = 0.30 m/s²
    pickles = list((tmp_path / "pint").glob("*.pickle"))
    assert pickles, "pint kept no parsed definitions in the cache folder"
    for cached in pickles:  # as a concurrent start would see a file being written
        cached.write_bytes(cached.read_bytes()[:100])
    again = _start(tmp_path)
    assert again.returncode == 0, again.stderr
    assert float(again.stdout) == pytest.approx(0.30, rel=1e-12)
