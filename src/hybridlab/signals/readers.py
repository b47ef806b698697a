"""Readers for ground-motion record files.

Every reader returns a :class:`~hybridlab.signals.motion.GroundMotion` in m/s² named
after the file stem, and raises :class:`~hybridlab.errors.DataFileError` with one line
``"<file>: <what is wrong>; expected <what would be accepted>"`` when the file is missing,
unreadable or not in the expected layout. Wrong arguments (a negative ``dt``, an unknown
units string) raise :class:`~hybridlab.errors.ConfigError`.

Layouts (see ``../shared/records/README.md``):

- PEER NGA ``.AT2`` — 4 header lines, the 4th ``NPTS=  1559, DT= .02000 SEC``; values in g
  (:func:`read_peer_at2`);
- the Peknold El Centro ``.dat`` — ``#`` comment lines stating
  ``"1559 points at equal spacing of 0.02 sec"`` and ``"The units are (g)"``, 8 values a
  row, the series followed by one extra ``0.0`` (:func:`read_peknold_dat`);
- two comma-separated rows, time (s) and acceleration (m/s²) (:func:`read_two_row_csv`);
- whitespace/comma columns, optionally with ``#``/``%`` comment lines; a comment such as
  ``"Acc. in cm/sec^2 and dt=0.005 sec."`` states units and step (:func:`read_columns`).

:func:`load_record` picks the reader from the layout.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from hybridlab.errors import ConfigError, DataFileError
from hybridlab.signals.motion import GroundMotion, _check_positive
from hybridlab.units import unit_factor, units_of

PathLike = str | Path

_AT2_HEADER = re.compile(
    r"NPTS\s*=\s*(?P<npts>\d+)\s*,?\s*DT\s*=\s*(?P<dt>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)",
    re.IGNORECASE,
)
_PEKNOLD_HEADER = re.compile(
    r"(?P<npts>\d+)\s+points\s+at\s+equal\s+spacing\s+of\s+"
    r"(?P<dt>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*s",
    re.IGNORECASE,
)
_PEKNOLD_UNITS = re.compile(r"units\s+are\s*\(?\s*(?P<units>[^()\s]+)\s*\)?", re.IGNORECASE)
_COMMENT_DT = re.compile(
    r"\bdt\s*=\s*(?P<dt>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?:s|sec|seconds?)?\b",
    re.IGNORECASE,
)
_COMMENT_UNITS = re.compile(
    r"\b(?:acc\.?|accel\.?|acceleration)\s+(?:in|units?(?:\s+of)?)\s+(?P<units>[A-Za-z][\w/^*²]*)",
    re.IGNORECASE,
)
_SPLIT = re.compile(r"[,\s]+")
_DT_TOLERANCE = 1e-6
"""Relative tolerance on the uniformity of a time row and on agreeing time steps."""


# --------------------------------------------------------------------------- helpers
def _fail(path: Path, problem: str, expected: str) -> DataFileError:
    return DataFileError(f"{path}: {problem}; expected {expected}")


def _read_lines(path: PathLike, expected: str) -> tuple[Path, list[str]]:
    """Return the file's lines; missing or unreadable files raise DataFileError."""
    file = Path(path)
    if not file.exists():
        raise _fail(file, "file not found", expected)
    if not file.is_file():
        raise _fail(file, "not a regular file", expected)
    try:
        raw = file.read_bytes()
    except OSError as err:
        raise _fail(file, f"cannot be read ({err.strerror})", expected) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    if "\x00" in text:
        raise _fail(file, "binary data", expected)
    return file, text.splitlines()


def _tokens(line: str) -> list[str]:
    return [tok for tok in _SPLIT.split(line.strip()) if tok]


def _to_float(token: str, file: Path, lineno: int, expected: str) -> float:
    try:
        value = float(token.replace("D", "E").replace("d", "e"))
    except ValueError:
        raise _fail(file, f"line {lineno}: {token!r} is not a number", expected) from None
    if not math.isfinite(value):
        raise _fail(file, f"line {lineno}: {token!r} is not a finite number", expected)
    return value


def _values(lines: list[tuple[int, str]], file: Path, expected: str) -> list[float]:
    """All numbers of the given ``(line number, text)`` pairs in reading order."""
    return [
        _to_float(tok, file, lineno, expected) for lineno, line in lines for tok in _tokens(line)
    ]


def _acc_factor(units: str, key: str = "units") -> float:
    """SI factor of an acceleration unit given as an argument (ConfigError if unknown)."""
    if not isinstance(units, str):
        raise ConfigError(
            key, units, f"an acceleration unit ({', '.join(units_of('acceleration'))})"
        )
    try:
        return unit_factor(units, "acceleration")
    except KeyError:
        raise ConfigError(
            key, units, f"an acceleration unit ({', '.join(units_of('acceleration'))})"
        ) from None


def _file_acc_factor(units: str, file: Path, expected: str) -> float:
    """SI factor of an acceleration unit stated in a file (DataFileError if unknown)."""
    try:
        return unit_factor(units, "acceleration")
    except KeyError:
        raise _fail(file, f"unknown acceleration unit {units!r} in the header", expected) from None


def _file_dt(token: str, file: Path, expected: str) -> float:
    try:
        dt = float(token)
    except ValueError:
        raise _fail(file, f"time step {token!r} is not a number", expected) from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise _fail(file, f"time step {token!r} is not positive", expected)
    return dt


def _motion(
    file: Path, dt: float, values: np.ndarray | list[float], factor: float
) -> GroundMotion:
    return GroundMotion(dt, np.asarray(values, dtype=np.float64) * factor, file.stem)


# --------------------------------------------------------------------------- readers
def read_peer_at2(path: PathLike) -> GroundMotion:
    """Read a PEER NGA ``.AT2`` acceleration file.

    Layout: 4 header lines, the 4th holding ``NPTS= <n>, DT= <dt> SEC``; then ``n``
    values in g, any number a row. Values are converted with 1 g = 9.80665 m/s².

    Parameters
    ----------
    path
        The ``.AT2`` file.

    Returns
    -------
    GroundMotion
        ``dt`` from the header (s), acceleration (m/s²), named after the file stem.

    Raises
    ------
    DataFileError
        Missing file, no ``NPTS=…, DT=…`` on line 4, a non-numeric value, or a value count
        different from ``NPTS``.
    """
    expected = "a PEER AT2 file (4 header lines, line 4 'NPTS= n, DT= dt SEC', values in g)"
    file, lines = _read_lines(path, expected)
    if len(lines) < 4:
        raise _fail(file, f"only {len(lines)} lines", expected)
    match = _AT2_HEADER.search(lines[3])
    if match is None:
        raise _fail(file, f"line 4 {lines[3].strip()[:60]!r} has no NPTS/DT", expected)
    npts = int(match["npts"])
    dt = _file_dt(match["dt"], file, expected)
    values = _values(list(enumerate(lines[4:], start=5)), file, expected)
    if len(values) != npts or npts == 0:
        raise _fail(file, f"{len(values)} values but the header states NPTS={npts}", expected)
    return _motion(file, dt, values, _file_acc_factor("g", file, expected))


def read_columns(
    path: PathLike,
    dt: float,
    column: int | None = 0,
    units: str = "m/s^2",
    comment: str = "#%",
) -> GroundMotion:
    """Read one column of a whitespace- or comma-separated text file.

    Lines whose first non-blank character is one of ``comment`` are skipped, as is text
    after a comment character within a line; blank lines are skipped.

    Parameters
    ----------
    path
        The text file.
    dt
        Time step (s), > 0.
    column
        Zero-based column to read; every data row must have the same number of values.
        ``None`` reads all values row after row (a single series wrapped over several
        values a row, such as ``elcentro_1940_s00e_cmps2.dat``).
    units
        Units of the values, any acceleration unit of :func:`hybridlab.units.unit_factor`
        (``"m/s^2"``, ``"cm/s^2"``, ``"gal"``, ``"g"``).
    comment
        Characters that start a comment.

    Returns
    -------
    GroundMotion
        Acceleration (m/s²), named after the file stem.

    Raises
    ------
    ConfigError
        ``dt`` not positive, unknown ``units``, negative ``column``.
    DataFileError
        Missing file, no data, a non-numeric value, rows of different lengths, or
        ``column`` beyond the last column.
    """
    step = _check_positive("dt", dt, "s")
    factor = _acc_factor(units)
    if column is not None and (
        isinstance(column, bool) or not isinstance(column, int | np.integer) or column < 0
    ):
        raise ConfigError("column", column, "a column index ≥ 0 or None")
    expected = (
        "numeric text columns"
        if column is None
        else f"numeric text columns with a column {column} (counting from 0)"
    )
    file, lines = _read_lines(path, expected)
    rows: list[tuple[int, list[float]]] = []
    for lineno, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text[0] in comment:
            continue
        for char in comment:
            text = text.split(char, 1)[0]
        tokens = _tokens(text)
        if tokens:
            rows.append((lineno, [_to_float(tok, file, lineno, expected) for tok in tokens]))
    if not rows:
        raise _fail(file, "no numeric data", expected)
    if column is None:
        values = [v for _, row in rows for v in row]
        return _motion(file, step, values, factor)
    width = len(rows[0][1])
    for lineno, row in rows:
        if len(row) != width:
            raise _fail(
                file,
                f"line {lineno} has {len(row)} values, line {rows[0][0]} has {width}",
                f"{expected} and the same number of values on every row "
                "(column=None reads a series wrapped over rows)",
            )
    if column >= width:
        raise _fail(file, f"{width} column(s), no column {column}", expected)
    return _motion(file, step, [row[column] for _, row in rows], factor)


def read_peknold_dat(path: PathLike) -> GroundMotion:
    """Read the Peknold-version El Centro ``.dat`` file.

    Layout: ``#`` comment lines, one stating ``"<n> points at equal spacing of <dt> sec"``
    and optionally ``"The units are (g)"`` (g when absent); then the ``n`` values, 8 a row,
    optionally followed by one terminating ``0.0`` (``n + 1`` values in the file).

    Parameters
    ----------
    path
        The ``.dat`` file.

    Returns
    -------
    GroundMotion
        ``dt`` from the header (s), the ``n`` values in m/s², named after the file stem.

    Raises
    ------
    DataFileError
        Missing file, no "points at equal spacing" statement, unknown units, a non-numeric
        value, or a value count other than ``n`` or ``n`` plus a trailing zero.
    """
    expected = (
        "'#' comment lines stating '<n> points at equal spacing of <dt> sec', then n values "
        "(plus an optional trailing 0.0)"
    )
    file, lines = _read_lines(path, expected)
    comments = [line.strip()[1:] for line in lines if line.strip().startswith("#")]
    data = [(i, line) for i, line in enumerate(lines, start=1) if not line.strip().startswith("#")]
    header = " ".join(comments)
    match = _PEKNOLD_HEADER.search(header)
    if match is None:
        raise _fail(file, "no 'points at equal spacing of … sec' comment", expected)
    npts = int(match["npts"])
    dt = _file_dt(match["dt"], file, expected)
    unit_match = _PEKNOLD_UNITS.search(header)
    factor = _file_acc_factor(unit_match["units"] if unit_match else "g", file, expected)
    values = _values(data, file, expected)
    if len(values) == npts + 1 and values[-1] == 0.0:
        values = values[:-1]
    if len(values) != npts or npts == 0:
        raise _fail(file, f"{len(values)} values but the header states {npts} points", expected)
    return _motion(file, dt, values, factor)


def read_two_row_csv(path: PathLike, units: str = "m/s^2") -> GroundMotion:
    """Read a file of two comma-separated rows: time (s) and acceleration.

    The time step is ``dt = (t_{N−1} − t_0)/(N − 1)``, rounded to 12 significant digits;
    every step ``t_{k+1} − t_k`` must equal it within a relative 1e-6. The motion's time
    origin is the first sample (``t_0`` is usually 0).

    Parameters
    ----------
    path
        The text file (``vrths_*_accel_noscaling.txt``).
    units
        Units of the acceleration row (default m/s²).

    Returns
    -------
    GroundMotion
        Acceleration (m/s²), named after the file stem.

    Raises
    ------
    ConfigError
        Unknown ``units``.
    DataFileError
        Missing file, not exactly two data rows, rows of different lengths, a non-numeric
        value, fewer than two samples, or a non-increasing or non-uniform time row.
    """
    factor = _acc_factor(units)
    expected = "two comma-separated rows: uniformly increasing time (s), then acceleration"
    file, lines = _read_lines(path, expected)
    data = [(i, line) for i, line in enumerate(lines, start=1) if line.strip()]
    if len(data) != 2:
        raise _fail(file, f"{len(data)} non-empty rows", expected)
    (line_t, text_t), (line_a, text_a) = data
    time = np.array([_to_float(tok, file, line_t, expected) for tok in _tokens(text_t)])
    acc = np.array([_to_float(tok, file, line_a, expected) for tok in _tokens(text_a)])
    if time.size != acc.size:
        raise _fail(file, f"{time.size} times but {acc.size} accelerations", expected)
    if time.size < 2:
        raise _fail(file, f"{time.size} sample(s)", expected)
    dt = float(f"{(time[-1] - time[0]) / (time.size - 1):.12g}")
    if dt <= 0.0:
        raise _fail(file, "time row does not increase", expected)
    steps = np.diff(time)
    worst = int(np.argmax(np.abs(steps - dt)))
    if abs(steps[worst] - dt) > _DT_TOLERANCE * dt:
        raise _fail(
            file,
            f"time step {steps[worst]:g} s between samples {worst} and {worst + 1} "
            f"differs from the mean step {dt:g} s",
            expected,
        )
    return _motion(file, dt, acc, factor)


# --------------------------------------------------------------------------- dispatcher
def _comment_text(lines: list[str], chars: str = "#%") -> str:
    return " ".join(
        line.strip()[1:] for line in lines if line.strip() and line.strip()[0] in chars
    )


def _is_two_row_csv(lines: list[str]) -> bool:
    data = [line for line in lines if line.strip()]
    if len(data) != 2 or "," not in data[0] or data[0].strip()[0] in "#%":
        return False
    tokens = _tokens(data[0])
    if len(tokens) < 3:
        return False
    try:
        first = np.array([float(tok) for tok in tokens[:50]])
    except ValueError:
        return False
    return bool(np.all(np.diff(first) > 0.0))


def _agree_dt(file: Path, stated: float, given: float | None) -> None:
    if given is None:
        return
    step = _check_positive("dt", given, "s")
    if abs(step - stated) > _DT_TOLERANCE * stated:
        raise _fail(
            file,
            f"the file states dt = {stated:g} s but dt = {step:g} s was given",
            "no dt argument or the file's dt",
        )


def _agree_units(file: Path, stated: str, given: str | None) -> None:
    if given is None:
        return
    if not math.isclose(_acc_factor(given), unit_factor(stated, "acceleration"), rel_tol=1e-12):
        raise _fail(
            file,
            f"the file states units {stated!r} but units={given!r} was given",
            "no units argument or the file's units",
        )


def _single_series(column: int | None, layout: str) -> None:
    if column not in (0, None):
        raise ConfigError("column", column, f"0 or None: a {layout} file holds one series")


def load_record(
    path: PathLike,
    *,
    dt: float | None = None,
    column: int | None = 0,
    units: str | None = None,
) -> GroundMotion:
    """Read a ground-motion file, choosing the reader from its layout.

    Detection, in order:

    1. extension ``.AT2`` or a 4th line ``NPTS=…, DT=…`` → :func:`read_peer_at2` (g);
    2. ``#`` comments stating ``"<n> points at equal spacing of <dt> sec"`` →
       :func:`read_peknold_dat`;
    3. exactly two comma-separated rows whose first increases → :func:`read_two_row_csv`;
    4. otherwise text columns (:func:`read_columns`): ``dt`` and units are taken from a
       ``#``/``%`` comment such as ``"Acc. in cm/sec^2 and dt=0.005 sec."`` when present,
       else from the arguments (``dt`` is then required; units default to m/s²).

    A ``dt`` or ``units`` given for a file that states its own must agree with it.

    Parameters
    ----------
    path
        The record file.
    dt
        Time step (s) for files that do not state one.
    column
        Column of a multi-column file (0-based), or ``None`` for a series wrapped over
        rows; single-series layouts accept only 0 or ``None``.
    units
        Acceleration units for files that do not state them (``"cm/s^2"``, ``"g"``, …).

    Returns
    -------
    GroundMotion
        Acceleration (m/s²), named after the file stem.

    Raises
    ------
    DataFileError
        Any failure of the chosen reader; a plain column file without ``dt``; a ``dt`` or
        ``units`` that contradicts the file.
    ConfigError
        Invalid ``dt``, ``units`` or ``column`` arguments.
    """
    expected = "a ground-motion record (AT2, Peknold .dat, two-row csv or text columns)"
    file, lines = _read_lines(path, expected)
    if file.suffix.lower() == ".at2" or (len(lines) >= 4 and _AT2_HEADER.search(lines[3])):
        _single_series(column, "PEER AT2")
        motion = read_peer_at2(file)
        _agree_dt(file, motion.dt, dt)
        _agree_units(file, "g", units)
        return motion
    comments = _comment_text(lines)
    if _PEKNOLD_HEADER.search(_comment_text(lines, "#")):
        _single_series(column, "Peknold .dat")
        motion = read_peknold_dat(file)
        unit_match = _PEKNOLD_UNITS.search(_comment_text(lines, "#"))
        _agree_dt(file, motion.dt, dt)
        _agree_units(file, unit_match["units"] if unit_match else "g", units)
        return motion
    if _is_two_row_csv(lines):
        _single_series(column, "two-row csv")
        motion = read_two_row_csv(file, units if units is not None else "m/s^2")
        _agree_dt(file, motion.dt, dt)
        return motion
    dt_match = _COMMENT_DT.search(comments)
    unit_match = _COMMENT_UNITS.search(comments)
    step = dt
    if dt_match is not None:
        stated_dt = _file_dt(dt_match["dt"], file, expected)
        _agree_dt(file, stated_dt, dt)
        step = stated_dt
    unit = units if units is not None else "m/s^2"
    if unit_match is not None:
        stated_units = unit_match["units"]
        _file_acc_factor(stated_units, file, "a known acceleration unit in the comment")
        _agree_units(file, stated_units, units)
        unit = stated_units
    if step is None:
        raise _fail(
            file,
            "text columns without a time step (no 'dt=… sec' comment)",
            "a dt argument, e.g. load_record(path, dt=0.02)",
        )
    return read_columns(file, step, column=column, units=unit, comment="#%")
