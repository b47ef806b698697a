"""The ``hybridlab`` command.

``hybridlab run FILE.toml [-o OUT.h5]``, ``hybridlab indices OUT.h5 [--reference REF.h5]
[--json]``, ``hybridlab plot OUT.h5 [-o DIR]``, ``hybridlab report OUT.h5 [-o DIR]``.
A user mistake prints one line ``hybridlab: error: …`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hybridlab import __version__
from hybridlab.analysis.indices import (
    INDEX_DESCRIPTIONS,
    INDEX_UNITS,
    relative_errors,
    table_5_4_indices,
)
from hybridlab.config import load_test
from hybridlab.engine.result import Result
from hybridlab.engine.virtual import run_virtual
from hybridlab.errors import HybridlabError

EXIT_USAGE = 2


def _progress(k: int, n: int) -> None:
    print(f"  … {k}/{n} steps ({100 * k / n:.0f} %)", file=sys.stderr, flush=True)


def cmd_run(args: argparse.Namespace) -> int:
    test = load_test(args.file)
    out = Path(args.output) if args.output else Path("out") / (Path(args.file).stem + ".h5")
    n = test.n_steps
    every = n // 10 if n * test.method.batch >= 50_000 and not args.quiet else 0
    result = run_virtual(
        test.method, n, config=test.config_text, progress=_progress, progress_every=every
    )
    result.save(out)
    m = test.method
    wall = result.timing["wall_time"]
    print(
        f"{args.file}: {m.name.upper()} hybrid test, {m.structure.n_dof}-DOF structure, "
        f"{result.n_steps} samples at dt = {result.dt * 1e3:g} ms "
        f"({result.n_steps * result.dt:.2f} s), batch {result.batch}"
    )
    rate = result.n_steps * result.batch / max(wall, 1e-9)
    print(f"  ran in {wall:.2f} s ({rate:,.0f} steps/s)")
    peak = {k: float(np.max(np.abs(result[k]))) for k in ("slab_displacement", "damper_force")}
    print(
        f"  peak slab displacement {peak['slab_displacement'] * 100:.3f} cm, "
        f"peak damper force {peak['damper_force'] / 1e3:.3f} kN, "
        f"peak shaker force {np.max(np.abs(result['shaker_force'])) / 1e3:.3f} kN"
    )
    for e in result.events:
        print(f"  event at {e.time:.3f} s: {e.kind}: {e.message}")
    print(f"  wrote {out}")
    return 0


def _scalar_or_list(values: np.ndarray) -> float | list[float]:
    arr = np.asarray(values, dtype=float)
    return float(arr[0]) if arr.size == 1 else [float(v) for v in arr]


def cmd_indices(args: argparse.Namespace) -> int:
    result = Result.load(args.result)
    values = table_5_4_indices(result)
    errors = {}
    if args.reference:
        reference = table_5_4_indices(Result.load(args.reference))
        errors = relative_errors(values, reference)
    if args.json:
        out: dict[str, object] = {k: _scalar_or_list(v) for k, v in values.items()}
        if args.reference:
            out.update({f"reference_{k}": _scalar_or_list(v) for k, v in reference.items()})
            out.update({f"error_{k}": _scalar_or_list(v) for k, v in errors.items()})
        print(json.dumps(out, indent=2))
        return 0
    b = args.member
    if not 0 <= b < result.batch:
        raise HybridlabError(f"--member {b}: the result has batch members 0 to {result.batch - 1}")
    title = f"Evaluation indices (000 Table 5.4) of {args.result}"
    print(title + (f", batch member {b} of {result.batch}" if result.batch > 1 else ""))
    header = f"{'index':<7} {'value':>11} {'unit':<7}"
    if args.reference:
        header += f" {'reference':>11} {'error %':>8}"
    print(header + "  description")
    for key, v in values.items():
        line = f"{key:<7} {float(v[b]):>11.4f} {INDEX_UNITS[key]:<7}"
        if args.reference:
            ref = reference.get(key)
            line += (
                f" {float(ref[min(b, ref.size - 1)]):>11.4f} {float(errors[key][b]):>8.2f}"
                if ref is not None
                else f" {'—':>11} {'—':>8}"
            )
        print(line + f"  {INDEX_DESCRIPTIONS[key]}")
    if args.reference:
        mean = float(np.mean([errors[k][b] for k in errors]))
        print(f"mean error {mean:.2f} %")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from hybridlab.report.figures import write_figures

    result = Result.load(args.result)
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    for path in write_figures(result, out, args.member):
        print(f"wrote {path}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from hybridlab.report.html import write_report

    result = Result.load(args.result)
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    print(f"wrote {write_report(result, out, source=Path(args.result).name)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hybridlab`` command."""
    parser = argparse.ArgumentParser(
        prog="hybridlab", description="Real-time hybrid tests: run, evaluate, plot."
    )
    parser.add_argument("--version", action="version", version=f"hybridlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run a test described by a TOML file")
    p.add_argument("file", help="test file (TOML)")
    p.add_argument("-o", "--output", help="result file (HDF5); default out/<name>.h5")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("indices", help="evaluation indices of 000 Table 5.4")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("--reference", help="reference result to compute errors against")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--member", type=int, default=0, help="batch member for the table")
    p.set_defaults(func=cmd_indices)

    p = sub.add_parser("plot", help="write PNG figures of a result")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory; default next to the result")
    p.add_argument("--member", type=int, default=0, help="batch member to plot")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("report", help="write an HTML report (indices, figures, config)")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory; default next to the result")
    p.set_defaults(func=cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HybridlabError as err:
        print(f"hybridlab: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hybridlab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
