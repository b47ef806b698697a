"""``hybridlab check FILE``: the pre-test check of a test's physical side.

Reads every sensor at rest, plays a small band-limited identification signal through the
transfer system and compares its gain and delay with the test file's model
(:mod:`hybridlab.analysis.pretest`). Writes the recording (HDF5, registered in the run
catalogue as a ``check``) and a one-page report beside it; exits with status
:data:`EXIT_CHECK_FAILED` naming every failed item.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

EXIT_CHECK_FAILED = 1
"""Exit status of a check with a failed item."""


def register(sub: Any) -> None:
    """Add ``hybridlab check``."""
    p = sub.add_parser(
        "check",
        help="pre-test check: sensors at rest, then the transfer system against its model",
        description="Connect to the physical side of FILE (any [lab] type), read every "
        "sensor at rest (offset, noise RMS, drift, range against the limits), then play a "
        "small band-limited white noise on the transfer system's drive and compare its "
        "gain and delay with the test file's model. Exit status 1 names each failed item.",
    )
    p.add_argument("file", help="test file (TOML)")
    p.add_argument(
        "-o",
        "--output",
        help="recording (HDF5); the report goes in the folder of the same name without "
        "the suffix (default: out/<name of FILE>_check.h5)",
    )
    p.add_argument("--force", action="store_true", help="replace an earlier check's output")
    p.add_argument("--rest-time", default="2 s", metavar="TIME", help="length of the rest phase")
    p.add_argument(
        "--identification-time",
        default="8 s",
        metavar="TIME",
        help="length of the identification signal",
    )
    p.add_argument("--band", default="0.5,20", metavar="LOW,HIGH", help="band of the signal (Hz)")
    p.add_argument(
        "--fraction",
        default="10 %",
        metavar="SHARE",
        help="largest share of each limit the check may use; the run trips at it",
    )
    p.add_argument(
        "--amplitude",
        metavar="RMS",
        help="RMS of the signal with the drive's unit, e.g. '0.1 V' (default: the model's "
        "largest use of a limit at half of --fraction)",
    )
    p.add_argument(
        "--max-gain-mismatch",
        type=float,
        default=1.0,
        metavar="DB",
        help="largest gain difference from the model at a well-coherent frequency",
    )
    p.add_argument(
        "--max-delay-mismatch",
        default="1 ms",
        metavar="TIME",
        help="largest phase-delay difference from the model at a well-coherent frequency",
    )
    p.add_argument(
        "--delay-tolerance",
        metavar="TIME",
        help="how far the delay may lie from the compensator's (default: 20 %% of it, at "
        "least one sample)",
    )
    p.add_argument(
        "--drive", metavar="CHANNEL", help="command channel driven (default: the first)"
    )
    p.add_argument(
        "--response",
        metavar="CHANNEL",
        help="channel identified (default: the drive's response, e.g. shaker_relative_velocity "
        "for shaker_command_voltage, actuator_displacement for its command)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the identification signal")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_check)


def _band(text: str) -> tuple[float, float]:
    from hybridlab.errors import HybridlabError

    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise HybridlabError(f"--band {text!r}: expected LOW,HIGH in Hz, e.g. 0.5,20") from None
    return lo, hi


def cmd_check(args: argparse.Namespace) -> int:
    from hybridlab.analysis.pretest import CheckSettings, run_check
    from hybridlab.catalogue import catalogue_entry
    from hybridlab.catalogue.entry import Entry
    from hybridlab.outputs import check_folder_output, check_result_output, run_inputs
    from hybridlab.report.pretest import write_check_report
    from hybridlab.units import parse_quantity

    test_file = Path(args.file)
    out = Path(args.output) if args.output else Path("out") / f"{test_file.stem}_check.h5"
    check_result_output(out, inputs=run_inputs(args.file), force=args.force)
    folder = out.with_suffix("")
    check_folder_output(folder, writes="report", force=args.force)
    tolerance = args.delay_tolerance
    settings = CheckSettings(
        rest_time=parse_quantity(args.rest_time, "time", "--rest-time"),
        identification_time=parse_quantity(
            args.identification_time, "time", "--identification-time"
        ),
        band=_band(args.band),
        fraction=parse_quantity(args.fraction, "ratio", "--fraction"),
        amplitude=args.amplitude,
        max_gain_mismatch=args.max_gain_mismatch,
        max_delay_mismatch=parse_quantity(args.max_delay_mismatch, "time", "--max-delay-mismatch"),
        delay_tolerance=None
        if tolerance is None
        else parse_quantity(tolerance, "time", "--delay-tolerance"),
        drive=args.drive,
        response=args.response,
        seed=args.seed,
    )
    report = run_check(test_file, settings)
    result = report.result
    assert result is not None
    out.parent.mkdir(parents=True, exist_ok=True)
    result.save(out)
    page = write_check_report(report, folder, test_file)

    def entry() -> Entry:
        made = Entry.of_result(out, result, test_file, kind="check")
        return dataclasses.replace(made, indices=check_indices(report))

    line = catalogue_entry(entry)
    if args.json:
        print(json.dumps(as_json(report, out, page), indent=2))
    else:
        _print(report, args.file, out, page)
    if line:  # beside one JSON object on stdout, on stderr
        print(line, file=sys.stderr if args.json or line.startswith("hybridlab:") else sys.stdout)
    for failure in report.failures:
        print(f"hybridlab: check failed: {failure}", file=sys.stderr)
    return 0 if report.passed else EXIT_CHECK_FAILED


def check_indices(report: Any) -> dict[str, tuple[Any, str]]:
    """What the catalogue keeps of a check: its failed items, delay and mismatches, and
    each channel's offset and noise RMS."""
    import numpy as np

    def one(value: float | None) -> Any:
        return np.array([np.nan if value is None else value])

    good = [p for p in report.points if p.gain_mismatch is not None]
    out: dict[str, tuple[Any, str]] = {
        "failed_items": (one(len(report.failures)), ""),
        "delay": (one(report.delay), "s"),
        "model_delay": (one(report.model_delay), "s"),
    }
    if good:
        worst_gain = max(good, key=lambda p: abs(p.gain_mismatch))
        worst_delay = max(good, key=lambda p: abs(p.delay_mismatch))
        out["gain_mismatch"] = (one(worst_gain.gain_mismatch), "dB")
        out["delay_mismatch"] = (one(worst_delay.delay_mismatch), "s")
    for c in report.channels:
        out[f"offset_{c.name}"] = (one(c.offset), c.unit)
        out[f"noise_{c.name}"] = (one(c.noise_rms), c.unit)
    return out


def as_json(report: Any, out: Path, page: Path) -> dict[str, object]:
    """The check as one JSON object (SI units, named in ``units``)."""
    return {
        "passed": report.passed,
        "failures": report.failures,
        "notes": report.notes,
        "side_type": report.side_type,
        "drive": report.drive.name,
        "response": report.response.name,
        "amplitude": report.amplitude,
        "channels": [
            {
                "name": c.name,
                "unit": c.unit,
                "offset": c.offset,
                "noise_rms": c.noise_rms,
                "expected_noise_rms": c.expected_noise,
                "stated_noise_rms": c.stated_noise,
                "resolution": c.resolution,
                "drift": c.drift,
                "peak": c.peak,
            }
            for c in report.channels
        ],
        "frequencies": [
            {
                "frequency": p.frequency,
                "coherence": p.coherence,
                "gain_db": p.gain_db,
                "delay": p.delay,
                "model_gain_db": p.model_gain_db,
                "model_delay": p.model_delay,
            }
            for p in report.points
        ],
        "delay": report.delay,
        "model_delay": report.model_delay,
        "compensator": report.compensator,
        "compensated_delay": list(report.compensated) if report.compensated else None,
        "recording": str(out),
        "report": str(page),
        "units": {
            "amplitude": report.drive.unit,
            "channels": "the channel's unit; drift per second",
            "frequency": "Hz",
            "gain_db": f"dB of {report.response.unit}/{report.drive.unit}",
            "delay": "s",
        },
    }


def _print(report: Any, file: str, out: Path, page: Path) -> None:
    verdict = "passed" if report.passed else f"FAILED ({len(report.failures)} items)"
    print(f"{file}: pre-test check of {report.title} ({report.side_type} side): {verdict}")
    print("  at rest: channel, offset, noise RMS (expected), drift /s")
    for c in report.channels:
        expected = "" if c.expected_noise is None else f" ({c.expected_noise:.4g})"
        print(
            f"    {c.name:<30} {c.offset:>11.4g} {c.noise_rms:>11.4g}{expected} "
            f"{c.drift:>11.4g} {c.unit}"
        )
    print(
        f"  {report.drive.name} -> {report.response.name}: RMS {report.amplitude:.4g} "
        f"{report.drive.unit}, {report.settings.band[0]:g} to {report.settings.band[1]:g} Hz"
    )
    print("    f (Hz)  coherence  gain (dB)  model  delay (ms)  model")
    for p in report.points:
        mg = "—" if p.model_gain_db is None else f"{p.model_gain_db:.2f}"
        md = "—" if p.model_delay is None else f"{p.model_delay * 1e3:.2f}"
        print(
            f"    {p.frequency:>6.3g} {p.coherence:>10.3f} {p.gain_db:>10.2f} {mg:>6} "
            f"{p.delay * 1e3:>11.2f} {md:>6}"
        )
    model = "" if report.model_delay is None else f" (model {report.model_delay * 1e3:.2f} ms)"
    print(f"  delay {report.delay * 1e3:.2f} ms{model}; compensator: {report.compensator}")
    for note in report.notes:
        print(f"  note: {note}")
    print(f"  wrote {out} and {page}")
