"""Physical units at the edges of hybridlab.

Everything inside the package is SI (m, s, kg, N, A, V, J). Values in configuration
files and on report labels may carry the units the seed documents use: ``"30 gal"``,
``"248.53 t"``, ``"0.55 Hz"``, ``"150 kine"``, ``"200 kN*s/m"``, ``"6.32 kN/m/sec"``.

The unit tables below are exact definitions:

- 1 gal = 1 cm/s² = 0.01 m/s²; 1 g = 9.80665 m/s² (standard gravity)
- 1 kine = 1 cm/s = 0.01 m/s
- 1 t (tonne) = 1000 kg; as a *mass*, "tonf" is read as the mass whose weight is one
  tonne-force, i.e. 1000 kg (000 Table 2.1 gives the slab as "26.853 tonf");
  as a *force*, 1 tf = 1 tonf = 9806.65 N
"""

from __future__ import annotations

import math
import re

from hybridlab.errors import ConfigError

G_STANDARD = 9.80665
"""Standard gravity (m/s²)."""

_UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "km": 1e3},
    "velocity": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "kine": 1e-2},
    "acceleration": {
        "m/s2": 1.0,
        "m/s^2": 1.0,
        "cm/s2": 1e-2,
        "cm/s^2": 1e-2,
        "gal": 1e-2,
        "g": G_STANDARD,
    },
    "mass": {"kg": 1.0, "t": 1e3, "ton": 1e3, "tonne": 1e3, "tonf": 1e3, "tf": 1e3},
    "force": {
        "n": 1.0,
        "kn": 1e3,
        "mn": 1e6,
        "kgf": G_STANDARD,
        "tf": 1e3 * G_STANDARD,
        "tonf": 1e3 * G_STANDARD,
    },
    "stiffness": {"n/m": 1.0, "kn/m": 1e3, "kn/cm": 1e5, "n/mm": 1e3, "kn/mm": 1e6},
    "damping": {
        "n*s/m": 1.0,
        "ns/m": 1.0,
        "n/(m/s)": 1.0,
        "kn*s/m": 1e3,
        "kns/m": 1e3,
        "kn/m/s": 1e3,
        "kn/m/sec": 1e3,
        "kn/(m/s)": 1e3,
        "kn*s/cm": 1e5,
        "kn/kine": 1e5,
    },
    "frequency": {"hz": 1.0, "khz": 1e3},
    "angular_frequency": {"rad/s": 1.0, "hz": 2.0 * math.pi},
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "min": 60.0},
    "current": {"a": 1.0, "ma": 1e-3},
    "voltage": {"v": 1.0, "mv": 1e-3},
    "energy": {"j": 1.0, "kj": 1e3, "kn*m": 1e3, "n*m": 1.0},
    "ratio": {"": 1.0, "%": 1e-2},
    "dimensionless": {"": 1.0},
}

SI_UNIT: dict[str, str] = {
    "length": "m",
    "velocity": "m/s",
    "acceleration": "m/s^2",
    "mass": "kg",
    "force": "N",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "frequency": "Hz",
    "angular_frequency": "rad/s",
    "time": "s",
    "current": "A",
    "voltage": "V",
    "energy": "J",
    "ratio": "",
    "dimensionless": "",
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _normalise(unit: str) -> str:
    """Lower-case a unit and unify the ways of writing products and powers."""
    u = unit.strip().lower().replace(" ", "")
    u = u.replace("·", "*").replace("⋅", "*").replace("²", "2").replace("**", "^")
    return u


def unit_factor(unit: str, kind: str) -> float:
    """Return the factor that converts a value in ``unit`` to SI for quantity ``kind``.

    Raises
    ------
    KeyError
        When ``unit`` is not a unit of ``kind``.
    """
    table = _UNITS[kind]
    u = _normalise(unit)
    for candidate in (u, u.replace("sec", "s"), u.replace("/sec", "/s")):
        if candidate in table:
            return table[candidate]
    raise KeyError(unit)


def units_of(kind: str) -> list[str]:
    """The unit names accepted for ``kind`` (for error messages)."""
    return [u if u else "(none)" for u in _UNITS[kind]]


def parse_quantity(value: object, kind: str, key: str = "value") -> float:
    """Parse a number (taken as SI) or a string with a unit into an SI float.

    Parameters
    ----------
    value
        ``248530``, ``"248.53 t"``, ``"30 gal"``, ``"2 %"`` …
    kind
        One of the keys of the unit table: ``"length"``, ``"velocity"``,
        ``"acceleration"``, ``"mass"``, ``"force"``, ``"stiffness"``, ``"damping"``,
        ``"frequency"``, ``"angular_frequency"``, ``"time"``, ``"current"``,
        ``"voltage"``, ``"energy"``, ``"ratio"``, ``"dimensionless"``.
    key
        Configuration key, used in the error message.

    Returns
    -------
    float
        The value in SI units (ratios as fractions: ``"2 %"`` → 0.02).

    Raises
    ------
    ConfigError
        When the value is not a number, has no known unit of this kind, or is not finite.
    """
    if kind not in _UNITS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    example = {
        "length": "0.01 or '1 cm'",
        "velocity": "0.5 or '50 kine'",
        "acceleration": "0.3 or '30 gal'",
        "mass": "248530 or '248.53 t'",
        "force": "1000 or '1 kN'",
        "stiffness": "3.4443e5 or '344.43 kN/m'",
        "damping": "2e5 or '200 kN*s/m'",
        "frequency": "1.0 or '1 Hz'",
        "angular_frequency": "6.283 or '1 Hz'",
        "time": "0.001 or '1 ms'",
        "current": "0 or '500 mA'",
        "voltage": "1.0 or '1 V'",
        "energy": "1000 or '1 kJ'",
        "ratio": "0.02 or '2 %'",
        "dimensionless": "a plain number",
    }[kind]
    name = kind.replace("_", " ")
    article = "an" if name[0] in "aeiou" else "a"
    expected = f"{article} {name} such as {example} (units: {', '.join(units_of(kind))})"
    if isinstance(value, bool):
        raise ConfigError(key, value, expected)
    if isinstance(value, int | float):
        number = float(value)
    elif isinstance(value, str):
        match = _QUANTITY.match(value)
        if match is None:
            raise ConfigError(key, value, expected)
        try:
            number = float(match.group(1)) * unit_factor(match.group(2), kind)
        except KeyError:
            raise ConfigError(key, value, expected) from None
    else:
        raise ConfigError(key, value, expected)
    if not math.isfinite(number):
        raise ConfigError(key, value, expected)
    return number


def to_unit(value_si: float, unit: str, kind: str) -> float:
    """Convert an SI value to ``unit`` (for reports): ``to_unit(0.011, "cm", "length")``."""
    return value_si / unit_factor(unit, kind)


def format_quantity(value_si: float, unit: str, kind: str, digits: int = 4) -> str:
    """Format an SI value in ``unit`` for a report: ``format_quantity(0.3, "gal", ...)`` →
    ``"30 gal"`` (``digits`` significant digits)."""
    return f"{to_unit(value_si, unit, kind):.{digits}g} {unit}"
