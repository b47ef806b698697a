"""Physical units at the edges of hybridlab.

Everything inside the package is SI (m, s, kg, N, A, V, J). Values in configuration
files and on report labels carry the units the seed documents use: ``"30 gal"``,
``"248.53 t"``, ``"0.55 Hz"``, ``"150 kine"``, ``"200 kN*s/m"``, ``"6.32 kN/m/sec"``.

Units are read by `pint <https://pint.readthedocs.io>`_ from one module-level registry
(pint's default definitions plus the field units below), so every quantity is checked for
its dimension and unit prefixes are case-sensitive: ``"5 mN"`` is 0.005 N and ``"5 MN"``
is 5e6 N, ``"1 ms"`` is 1e-3 s and ``"1 Ms"`` 1e6 s. A *dimensional* quantity needs a
unit: a bare number (``mass = 248.53``) is refused, never taken as SI. Ratios and
dimensionless values take bare numbers (``0.02``) as well as ``"2 %"``.

The field units are exact definitions:

- 1 gal = 1 cm/s² = 0.01 m/s² (pint's own ``gal`` is the US gallon; here it is the Galileo)
- 1 g = 9.80665 m/s², standard gravity: the unit ``g`` is always the acceleration, never
  the gram (so ``"500 g"`` is refused as a mass; ``kg`` and ``mg`` are unaffected)
- 1 kine = 1 cm/s = 0.01 m/s
- 1 t = 1 tonne = 1 ton = 1000 kg (pint's own ``ton`` is the short ton)
- as a *force*, 1 tf = 1 tonf = 1000 kgf = 9806.65 N; as a *mass*, a value written in
  just ``tonf`` or ``tf`` is read as the mass whose weight is one tonne-force, i.e.
  1000 kg, because seed 000 Table 2.1 gives the slab mass as "26.853 tonf"
- ``sec`` is the second (``"6.32 kN/m/sec"``)

Accepted spellings beyond pint's own: ``·``/``⋅``/``×`` for ``*``, superscript powers
(``"cm/s²"``), a power written straight after a unit (``"m/s2"``). Two readings are
specific to a kind: a damping written ``"kN/m/sec"`` (the seed's "kN per m/sec") is read
as ``kN/(m/s)``, and ``Hz`` in an angular frequency is one cycle per second,
``1 Hz = 2π rad/s`` (an angular frequency needs an angle per time: ``"1 rad/s"``,
``"1 Hz"``, ``"60 rpm"``; a plain ``1/s`` is refused as ambiguous). A frequency refuses
angle units (``"1 rad/s"`` is an angular frequency).
"""

from __future__ import annotations

import functools
import math
import pickle
import re
from dataclasses import dataclass

import pint

from hybridlab._kernel_cache import cache_root
from hybridlab.errors import ConfigError

G_STANDARD = 9.80665
"""Standard gravity (m/s²)."""


def _build_registry() -> pint.UnitRegistry:
    """pint's registry with the units of the seeds added.

    pint parses its definition file on every start (about 1 s); its own disk cache
    (``cache_folder``, kept beside the compiled kernels in :func:`cache_root`) keeps the
    parsed file, so a command starts in a fraction of that. The cache's files are written
    in place, not atomically: a start that finds one half-written by a concurrent start
    parses the definitions itself.
    """
    # pint's default definitions load without redefinitions; "ignore" only lets the two
    # deliberate overrides below replace pint's meaning of "gal" and "ton" silently.
    try:
        ureg: pint.UnitRegistry = pint.UnitRegistry(
            on_redefinition="ignore", cache_folder=cache_root() / "pint"
        )
    except (OSError, EOFError, pickle.UnpicklingError):
        ureg = pint.UnitRegistry(on_redefinition="ignore")
    ureg.define("kine = centimeter / second")
    ureg.define("@alias galileo = gal")  # not the US gallon
    ureg.define("@alias metric_ton = ton")  # not the short ton
    ureg.define("@alias force_metric_ton = tonf")  # tf = g_0 * metric_ton, already in pint
    return ureg


_UREG = _build_registry()


@dataclass(frozen=True)
class _Kind:
    si: str
    """The SI unit, as shown in reports and messages."""
    units: tuple[str, ...]
    """Common units, listed in error messages (any unit of the dimension is read)."""
    example: str
    """Example values, for error messages."""


_KINDS: dict[str, _Kind] = {
    "length": _Kind("m", ("m", "cm", "mm", "um", "km"), "'1 cm' or '0.01 m'"),
    "velocity": _Kind("m/s", ("m/s", "cm/s", "mm/s", "kine"), "'50 kine' or '0.5 m/s'"),
    "acceleration": _Kind(
        "m/s^2", ("m/s2", "m/s^2", "cm/s2", "cm/s^2", "gal", "g"), "'30 gal' or '0.3 m/s^2'"
    ),
    "mass": _Kind("kg", ("kg", "t", "tonne", "ton", "tonf", "tf"), "'248.53 t' or '248530 kg'"),
    "force": _Kind("N", ("N", "kN", "MN", "kgf", "tf", "tonf"), "'1 kN' or '1000 N'"),
    "stiffness": _Kind(
        "N/m", ("N/m", "kN/m", "kN/cm", "N/mm", "kN/mm"), "'344.43 kN/m' or '3.4443e5 N/m'"
    ),
    "damping": _Kind(
        "N*s/m",
        ("N*s/m", "N/(m/s)", "kN*s/m", "kN/m/sec", "kN/(m/s)", "kN*s/cm", "kN/kine"),
        "'200 kN*s/m' or '2e5 N*s/m'",
    ),
    "frequency": _Kind("Hz", ("Hz", "kHz"), "'1 Hz'"),
    "angular_frequency": _Kind("rad/s", ("rad/s", "Hz"), "'6.283 rad/s' or '1 Hz'"),
    "time": _Kind("s", ("s", "sec", "ms", "min"), "'1 ms' or '0.001 s'"),
    "current": _Kind("A", ("A", "mA"), "'500 mA' or '0.5 A'"),
    "voltage": _Kind("V", ("V", "mV"), "'1 V' or '1000 mV'"),
    "energy": _Kind("J", ("J", "kJ", "kN*m", "N*m"), "'1 kJ' or '1000 J'"),
    "density": _Kind("kg/m^3", ("kg/m^3", "t/m^3"), "'2700 kg/m^3'"),
    "pressure": _Kind("Pa", ("Pa", "kPa", "MPa", "psi", "bar"), "'20 MPa' or '3000 psi'"),
    "area": _Kind("m^2", ("m^2", "cm^2", "mm^2", "in^2"), "'7.54e-3 m^2' or '11.7 in^2'"),
    "volume": _Kind("m^3", ("m^3", "l", "cm^3", "in^3"), "'1.92 l' or '1.92e-3 m^3'"),
    "flow_rate": _Kind("m^3/s", ("m^3/s", "l/min", "l/s"), "'341 l/min'"),
    "leakage": _Kind("m^3/(s*Pa)", ("m^3/(s*Pa)", "l/(min*MPa)"), "'5e-11 m^3/(s*Pa)'"),
    "ratio": _Kind("", ("(none)", "%"), "0.02 or '2 %'"),
    "dimensionless": _Kind("", ("(none)",), "1.5"),
}

SI_UNIT: dict[str, str] = {kind: spec.si for kind, spec in _KINDS.items()}

_BARE_NUMBER_KINDS = frozenset({"ratio", "dimensionless"})

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
_SUPERSCRIPTS = str.maketrans({"²": "^2", "³": "^3", "·": "*", "⋅": "*", "×": "*"})
_POWER_AFTER_UNIT = re.compile(r"(?<=[A-Za-z])([0-9]+)(?![\w.])")  # "s2" -> "s^2"
_GRAVITY = re.compile(r"(?<!\w)g(?!\w)")  # the unit "g" alone, not "kg" or "mg"
_PER_LENGTH_PER_TIME = re.compile(r"^(?P<force>[^/()]+)/(?P<length>\w+)/(?P<time>\w+)$")


class _NotOfKind(Exception):
    """A unit string that is not a unit of the requested kind."""


def _normalise(unit: str) -> str:
    """Unify the ways of writing products and powers; keep the case (prefixes differ)."""
    u = unit.strip().translate(_SUPERSCRIPTS)
    u = _POWER_AFTER_UNIT.sub(r"^\1", u)
    return _GRAVITY.sub("standard_gravity", u)


def _powers(unit: pint.Unit) -> tuple[float, float]:
    """Powers of radian (in the root units) and of hertz (as written) in ``unit``."""
    _, root = _UREG.get_root_units(unit)
    # pint types an exponent as any number, complex included: its real part is the power
    radian = float(dict(_UREG.Quantity(1.0, root).unit_items()).get("radian", 0.0).real)
    hertz = 0.0
    for name, power in _UREG.Quantity(1.0, unit).unit_items():
        candidates = _UREG.parse_unit_name(name)
        if candidates and candidates[0][1] == "hertz":
            hertz += float(power.real)
    return radian, hertz


def _parse_units(text: str, kind: str) -> pint.Unit:
    try:
        unit = _UREG.parse_units(text)
    except Exception:  # pint raises several kinds (undefined unit, syntax, scale factor…)
        raise _NotOfKind(text) from None
    target = _UREG.parse_units(_KINDS[kind].si)
    if unit.dimensionality != target.dimensionality:
        raise _NotOfKind(text)
    return unit


@functools.lru_cache(maxsize=1024)
def _si_factor(unit: str, kind: str) -> float:
    """SI value of one ``unit`` of ``kind``; raises ``_NotOfKind``."""
    spec = _KINDS[kind]
    text = _normalise(unit)
    if not text:
        if kind in _BARE_NUMBER_KINDS:
            return 1.0
        raise _NotOfKind(unit)
    if kind == "mass" and text in ("tonf", "tf"):
        text = "t"  # 000 Table 2.1: "26.853 tonf" is a mass of 26.853 t
    try:
        parsed = _parse_units(text, kind)
    except _NotOfKind:
        match = _PER_LENGTH_PER_TIME.match(text.replace(" ", ""))
        if kind != "damping" or match is None:
            raise
        # the seed's "kN/m/sec" is "kN per (m/sec)"
        parsed = _parse_units(f"{match['force']}/({match['length']}/{match['time']})", kind)
    radian, hertz = _powers(parsed)
    si = _UREG.parse_units(spec.si)
    if _UREG.Quantity(0.0, parsed).to(si).magnitude != 0.0:
        raise _NotOfKind(unit)  # a logarithmic or offset unit (dB, degC), not a scale
    factor = float(_UREG.Quantity(1.0, parsed).to(si).magnitude)
    if kind == "angular_frequency":
        # an angle per time; a hertz is one cycle (2π rad) per second
        if radian + hertz != 1:
            raise _NotOfKind(unit)
        return factor * (2.0 * math.pi) ** hertz
    if radian != 0 and kind != "dimensionless":
        raise _NotOfKind(unit)  # e.g. "1 rad/s" is not a frequency in Hz
    return factor


def unit_factor(unit: str, kind: str) -> float:
    """Return the factor that converts a value in ``unit`` to SI for quantity ``kind``.

    ``unit_factor("kine", "velocity") == 0.01``; ``unit_factor("Hz", "angular_frequency")``
    is 2π. Any unit of the kind's dimension is accepted (prefixes are case-sensitive).

    Raises
    ------
    KeyError
        When ``unit`` is not a unit of ``kind`` (unknown, or another dimension).
    """
    if kind not in _KINDS:
        raise KeyError(kind)
    if not isinstance(unit, str):
        raise KeyError(unit)
    try:
        return _si_factor(unit, kind)
    except _NotOfKind:
        raise KeyError(unit) from None


def units_of(kind: str) -> list[str]:
    """Common units of ``kind`` (for error messages); any unit of its dimension is read."""
    return list(_KINDS[kind].units)


def _expected(kind: str) -> str:
    spec = _KINDS[kind]
    if kind == "dimensionless":
        return f"a plain number such as {spec.example}"
    name = kind.replace("_", " ")
    article = "an" if name[0] in "aeiou" else "a"
    if kind in _BARE_NUMBER_KINDS:
        return f"{article} {name} such as {spec.example}"
    return f"{article} {name} with a unit such as {spec.example} (units: {', '.join(spec.units)})"


def parse_quantity(value: object, kind: str, key: str = "value") -> float:
    """Parse a string with a unit (or, for ratios, a plain number) into an SI float.

    Parameters
    ----------
    value
        ``"248.53 t"``, ``"30 gal"``, ``"5 mN"``, ``"2 %"``, ``0.02`` …
    kind
        ``"length"``, ``"velocity"``, ``"acceleration"``, ``"mass"``, ``"force"``,
        ``"stiffness"``, ``"damping"``, ``"frequency"``, ``"angular_frequency"``,
        ``"time"``, ``"current"``, ``"voltage"``, ``"energy"``, ``"density"``, ``"ratio"``,
        ``"dimensionless"``. All but the last two need a unit: a bare number is refused.
    key
        Configuration key, used in the error message.

    Returns
    -------
    float
        The value in SI units (ratios as fractions: ``"2 %"`` → 0.02).

    Raises
    ------
    ConfigError
        When the value is not a number, has no unit of this kind (none, an unknown one or
        one of another dimension), or is not finite.
    """
    if kind not in _KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    expected = _expected(kind)
    if isinstance(value, bool):
        raise ConfigError(key, value, expected)
    if isinstance(value, int | float):
        if kind not in _BARE_NUMBER_KINDS:
            raise ConfigError(key, value, expected)
        number = float(value)
    elif isinstance(value, str):
        match = _QUANTITY.match(value)
        if match is None:
            raise ConfigError(key, value, expected)
        try:
            number = float(match.group(1)) * _si_factor(match.group(2), kind)
        except _NotOfKind:
            raise ConfigError(key, value, expected) from None
    else:
        raise ConfigError(key, value, expected)
    if not math.isfinite(number):
        raise ConfigError(key, value, expected)
    return number


def parse_in(value: object, si_unit: str, key: str = "value") -> float:
    """Parse a quantity of the dimension of ``si_unit`` (any SI unit string: ``"m"``,
    ``"m/s"``, ``"N/s"``; ``""`` for a plain number) into that unit.

    For values whose kind is known only at run time, such as the limit of a named channel
    (``"20 mm"`` for a channel in ``m``, ``"50 kN/s"`` for the rate of one in ``N``).

    Raises
    ------
    ConfigError
        When the value has no unit of that dimension or is not finite.
    """
    expected = (
        f"a value in {si_unit} or another unit of its dimension" if si_unit else ("a plain number")
    )
    if isinstance(value, int | float) and not isinstance(value, bool) and not si_unit:
        number = float(value)
    else:
        match = _QUANTITY.match(value) if isinstance(value, str) else None
        if match is None:
            raise ConfigError(key, value, expected)
        try:
            unit = _UREG.parse_units(_normalise(match.group(2)) or "dimensionless")
            target = _UREG.parse_units(si_unit or "dimensionless")
            number = float(_UREG.Quantity(float(match.group(1)), unit).to(target).magnitude)
        except Exception:  # pint raises several kinds (undefined unit, dimensionality…)
            raise ConfigError(key, value, expected) from None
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
