"""``hybridlab compare`` (two results signal by signal, 001 Table 3; or, with ``--plane``,
any number of base-isolation runs in the planes of 001 Figs. 12–17) and the command
function of ``hybridlab identify mr`` (MR damper models from a component-test result,
registered by :mod:`hybridlab.commands.identify`)."""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from typing import Any

from hybridlab.errors import HybridlabError


def register(sub: Any) -> None:
    """Add ``hybridlab compare``."""
    p = sub.add_parser(
        "compare",
        help="two results signal by signal, or control laws in the 001 planes (--plane)",
        description="For every signal two results have in common: the correlation "
        "coefficient (001 Table 3), the peaks max|a|, max|b| and the RMS values with the "
        "relative differences (b − a)/a — e.g. an RTHS against the pure numerical "
        "simulation of the same test file ([lab] type = 'numerical'). With --plane peak|rms "
        "and two or more shake-table RTHS results (e.g. one per control law): the peak or "
        "RMS isolation-layer displacement against the absolute acceleration, one point per "
        "result and one panel per ground motion (batch member), the origin marked as "
        "better (001 Figs. 12–17).",
    )
    p.add_argument("results", nargs="+", metavar="RESULT", help="result files (HDF5)")
    p.add_argument(
        "--member", type=int, default=0, help="batch member compared (not with --plane)"
    )
    p.add_argument(
        "--plane",
        choices=("peak", "rms"),
        help="draw the 001 plane of peak or RMS values of all RESULTs",
    )
    p.add_argument(
        "-o",
        "--output",
        help="--plane: the PNG to write (default: plane_<peak|rms>.png next to the first RESULT)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_compare)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def cmd_compare(args: argparse.Namespace) -> int:
    """``hybridlab compare A.h5 B.h5``."""
    from hybridlab.analysis.compare import compare_results
    from hybridlab.engine.result import Result

    if args.plane is not None:
        return cmd_compare_plane(args)
    if args.output is not None:
        raise HybridlabError("-o: only with --plane (two results are compared as a table)")
    if len(args.results) != 2:
        raise HybridlabError(
            f"compare: expected two results (or --plane and two or more), got {len(args.results)}"
        )
    if args.member < 0:
        raise HybridlabError(f"--member {args.member}: expected 0 or more")
    first, second = args.results
    rows = compare_results(Result.load(first), Result.load(second), args.member)
    if args.json:
        out = {r.name: {k: _finite(v) if isinstance(v, float) else v
                        for k, v in r.as_dict().items()} for r in rows}  # fmt: skip
        print(json.dumps({"first": first, "second": second, "signals": out}))
        return 0
    print(f"A = {first}\nB = {second}")
    print(f"{'signal':32s} {'corr':>8s} {'peak A':>11s} {'peak B':>11s} {'Δpeak':>8s} "
          f"{'rms A':>11s} {'rms B':>11s} {'Δrms':>8s}  unit")  # fmt: skip
    for r in rows:
        print(
            f"{r.name:32s} {r.correlation:8.4f} {r.peak_a:11.4g} {r.peak_b:11.4g} "
            f"{100 * r.peak_difference:7.2f}% {r.rms_a:11.4g} {r.rms_b:11.4g} "
            f"{100 * r.rms_difference:7.2f}%  {r.unit}"
        )
    return 0


def plane_points(paths: list[str], plane: str) -> tuple[list[Any], list[str]]:
    """The :class:`~hybridlab.report.damper.PlanePoint` of every result (labelled by its
    file name) and the panel titles (the ground motion of each batch member).

    Raises
    ------
    HybridlabError
        When a result is not a base-isolation run or the batches differ.
    """
    from hybridlab.analysis.base_isolation import response_criteria
    from hybridlab.engine.result import Result
    from hybridlab.report.damper import PlanePoint, excitation_label

    points: list[PlanePoint] = []
    titles: list[str] = []
    for path in paths:
        result = Result.load(path)
        try:
            values = response_criteria(result)
        except HybridlabError as err:
            raise HybridlabError(f"{path}: not a base-isolation result ({err})") from None
        if not titles:
            titles = [
                excitation_label(result.config, result.batch, b).lstrip(" —") or "run"
                for b in range(result.batch)
            ]
        elif result.batch != len(titles):
            raise HybridlabError(
                f"{path}: {result.batch} batch members, the first result has {len(titles)}; "
                "expected the same ground motions in every result"
            )
        points.append(PlanePoint(Path(path).stem, values[f"x_{plane}"], values[f"a_{plane}"]))
    return points, titles


def cmd_compare_plane(args: argparse.Namespace) -> int:
    """``hybridlab compare A.h5 B.h5 … --plane peak|rms``: 001 Figs. 12–17."""
    import matplotlib.pyplot as plt

    from hybridlab.report.damper import plane_figure

    if len(args.results) < 2:
        raise HybridlabError("--plane: expected two results or more, e.g. one per control law")
    out = (
        Path(args.output)
        if args.output
        else Path(args.results[0]).with_name(f"plane_{args.plane}.png")
    )
    if out.suffix.lower() != ".png":
        raise HybridlabError(f"-o {out}: expected a .png file name")
    if not out.parent.is_dir():
        raise HybridlabError(f"-o {out}: the folder {out.parent} does not exist")
    points, titles = plane_points(args.results, args.plane)
    fig = plane_figure(points, args.plane, titles)
    partial = out.with_name(f".{out.name}.{os.getpid()}.partial.png")
    try:
        fig.savefig(partial, dpi=110)
        os.replace(partial, out)
    except OSError as err:
        partial.unlink(missing_ok=True)
        raise HybridlabError(f"-o {out}: cannot write ({err.strerror or err})") from None
    finally:
        plt.close(fig)
    if args.json:
        rows = {p.label: {"displacement_cm": [float(v) for v in p.displacement],
                          "acceleration_m_s2": [float(v) for v in p.acceleration]}
                for p in points}  # fmt: skip
        print(json.dumps({"plane": args.plane, "ground_motions": titles, "runs": rows,
                          "figure": str(out)}))  # fmt: skip
        return 0
    word = "peak" if args.plane == "peak" else "RMS"
    print(f"{word} isolation displacement [cm] / absolute acceleration [m/s²]")
    print(f"{'run':24s} " + " ".join(f"{t[:22]:>22s}" for t in titles))
    for p in points:
        cells = " ".join(
            f"{x:10.3f} / {a:9.3f}" for x, a in zip(p.displacement, p.acceleration, strict=True)
        )
        print(f"{p.label:24s} {cells}")
    print(f"wrote {out}")
    return 0


def cmd_identify_mr(args: argparse.Namespace) -> int:
    """``hybridlab identify mr DATA.h5``."""
    from hybridlab.engine.result import Result
    from hybridlab.identify.mr import fit_bingham, fit_gavin, loading_tests_from_result

    tests = loading_tests_from_result(Result.load(args.data))
    gavin = fit_gavin(tests, args.reference_current)
    out: dict[str, Any] = {
        "gavin": {
            "f0_a": gavin.f0_a,
            "f0_b": gavin.f0_b,
            "d0": gavin.d0,
            "v0": gavin.v0,
            "k0": gavin.k0,
            "c0": gavin.c0,
        },
        "tests": [
            {
                "current": float(i),
                "yield_level": float(f0),
                "energy_measured": float(em),
                "energy_model": float(ef),
            }
            for i, f0, em, ef in zip(
                gavin.currents,
                gavin.yield_levels,
                gavin.energy_measured,
                gavin.energy_model,
                strict=True,
            )
        ],
    }
    if len({t.current for t in tests}) >= 3:
        c2, c1, c0, c = fit_bingham(tests)
        out["bingham"] = {"c2": c2, "c1": c1, "c0": c0, "damping": c}
    if args.json:
        print(json.dumps(out))
        return 0
    g = out["gavin"]
    print(f"Gavin model (000 Eq. 4.1/4.3), four steps of 000 §4.3.2 ({len(tests)} tests):")
    print(f"  f0_a = {g['f0_a']:.6g} N/A   f0_b = {g['f0_b']:.6g} N")
    print(f"  d0 = {g['d0'] * 100:.5g} cm   v0 = {g['v0'] * 100:.5g} kine")
    print(f"  k0 = {g['k0']:.5g} N/m   c0 = {g['c0']:.6g} N·s/m")
    print("  current (A)   f0 (kN)   energy measured (J)   model (J)   error")
    for t in out["tests"]:
        err = (t["energy_model"] - t["energy_measured"]) / t["energy_measured"]
        print(
            f"  {t['current']:10.3f} {t['yield_level'] / 1e3:9.4f} "
            f"{t['energy_measured']:20.4g} {t['energy_model']:11.4g} {100 * err:7.2f}%"
        )
    if "bingham" in out:
        b = out["bingham"]
        print("Bingham model (001 Eq. 1):")
        print(
            f"  F = ({b['c2'] / 1e3:.4g} I² + {b['c1'] / 1e3:.4g} I + {b['c0'] / 1e3:.4g}) "
            f"sign(v) + {b['damping'] / 1e3:.4g} v   (kN, A, m/s)"
        )
    return 0
