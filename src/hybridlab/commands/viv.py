"""``hybridlab viv-calibrate``: the damping error of a force-feedback loop per ``ω_n`` (004).

Runs 004's frequency-response tests on the file's rig and controller — sine software forces
from 2 to 8 rad/s for each natural frequency of its ``[calibration]`` table — measures the
achieved damping ratio (004 Eq. 7, energy form) and prints the line
``ζ_s − ζ_c = a ω_mod + b`` for each ``ω_n``, the slope and intercept of the corrected
command ``ζ_c = ζ_target − (a ω_mod + b)`` (:mod:`hybridlab.analysis.damping_error`).
"""

from __future__ import annotations

import argparse
import json
import tomllib
from pathlib import Path
from typing import Any

from hybridlab.errors import DataFileError


def register(sub: Any) -> None:
    """Add ``hybridlab viv-calibrate``."""
    p = sub.add_parser(
        "viv-calibrate",
        help="damping-error line per natural frequency of a force-feedback loop (004)",
        description="Frequency-response tests of FILE.toml's force-feedback loop (software "
        "forces from 2 to 8 rad/s, or its [calibration] table) and the line "
        "zeta_s - zeta_c = a*omega_mod + b of the achieved damping for each natural "
        "frequency: the a and b of 004's corrected command.",
    )
    p.add_argument("file", help='test file (TOML) with [run] method = "force_feedback"')
    p.add_argument(
        "--model",
        action="store_true",
        help="read the line off the sampled loop model instead of running the tests",
    )
    p.add_argument(
        "--json", action="store_true", help='print one JSON object, with a "units" object'
    )
    p.set_defaults(func=cmd_viv_calibrate)


UNITS = {"natural_frequency": "rad/s", "slope": "s", "intercept": "", "residual": ""}


def calibrate_report(path: str, model: bool = False) -> dict[str, Any]:
    """The report of ``hybridlab viv-calibrate`` (see the module)."""
    from hybridlab.analysis.damping_error import calibration_runs, single_line

    file = Path(path)
    if not file.is_file():
        raise DataFileError(f"{path}: no such test file")
    try:
        config = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None
    lines = calibration_runs(config, file.parent, model=model)
    a, b = single_line(lines)
    return {
        "source": "model" if model else "frequency-response runs",
        "lines": [
            {
                "natural_frequency": line.natural_frequency,
                "slope": line.slope,
                "intercept": line.intercept,
                "residual": line.residual,
            }
            for line in lines
        ],
        "single_line": {"slope": a, "intercept": b},
    }


def cmd_viv_calibrate(args: argparse.Namespace) -> int:
    """Print the lines (text or JSON)."""
    rep = calibrate_report(args.file, model=args.model)
    if args.json:
        rep["units"] = UNITS
        print(json.dumps(rep, indent=2))
        return 0
    print(f"damping error zeta_s - zeta_c = a*omega_mod + b ({rep['source']}, {args.file})")
    for line in rep["lines"]:
        print(
            f"  omega_n = {line['natural_frequency']:6.3f} rad/s:  a = {line['slope']:.6f} s,"
            f"  b = {line['intercept']:+.6f}  (largest residual {line['residual']:.1e})"
        )
    one = rep["single_line"]
    print(f"  one line for all:  a = {one['slope']:.6f} s,  b = {one['intercept']:+.6f}")
    return 0
