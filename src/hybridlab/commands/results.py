"""The commands that read a result file: ``hybridlab indices``, ``plot``, ``report`` and
``frf``.

``indices`` prints the evaluation indices of a criteria set (:mod:`hybridlab.analysis.criteria`),
with the relative errors against a reference result; ``plot`` writes the PNG figures
(:mod:`hybridlab.report.figures`); ``report`` the self-contained HTML report
(:mod:`hybridlab.report.html`); ``frf`` the H1 estimate of the frequency response between two
signals, with an optional rational fit and Bode plot (:mod:`hybridlab.identify`).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.analysis.indices import relative_errors
from hybridlab.engine.result import Result
from hybridlab.errors import HybridlabError
from hybridlab.outputs import check_folder_output


def register(sub: Any) -> None:
    """Add ``hybridlab indices``, ``plot``, ``report`` and ``frf``."""
    p = sub.add_parser("indices", help="evaluation indices or criteria of a result")
    p.add_argument("result", nargs="?", help="result file (HDF5); none with --criteria list")
    p.add_argument(
        "--criteria",
        metavar="NAME",
        help="criteria set (table-5.4, base-isolation, …; 'list' prints every set and "
        "the test methods it is for); default: the sets of the result's test method",
    )
    p.add_argument(
        "--reference",
        help="reference result file (HDF5): adds its indices and the relative errors (%%)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object: each index {"value": …, "unit": …} (a list for a batch)',
    )
    p.add_argument(
        "--member",
        metavar="B",
        type=int,
        default=0,
        help="batch member shown in the table (index from 0)",
    )
    p.set_defaults(func=cmd_indices)

    p = sub.add_parser("plot", help="write PNG figures of a result")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory; default next to the result")
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds figures already (never one that holds other "
        "files than hybridlab's report and figures)",
    )
    p.add_argument("--member", type=int, default=0, help="batch member to plot")
    p.add_argument(
        "--reference",
        metavar="REF",
        help="reference result (HDF5), e.g. the shake-table twin of an EFT test: adds the "
        "figures comparing the two",
    )
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser(
        "report", help="write a self-contained HTML report (indices, figures, config)"
    )
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("-o", "--output", help="directory of index.html; default next to the result")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the report of a folder (never one that holds other files than "
        "hybridlab's report and figures)",
    )
    p.add_argument("--reference", help="reference result to compute index errors against")
    p.add_argument("--member", type=int, default=0, help="batch member of the figures")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("frf", help="frequency response between two signals of a result")
    p.add_argument("result", help="result file (HDF5)")
    p.add_argument("--input", required=True, help="input signal name")
    p.add_argument("--output", required=True, help="output signal name")
    p.add_argument("--frequencies", default="0.5,1,2,3,5", help="Hz, comma-separated")
    p.add_argument("--nperseg", type=int, default=0, help="samples a Welch segment")
    p.add_argument("--fit", help="fit a NUM/DEN rational transfer function, e.g. 4/4")
    p.add_argument("--fit-min", type=float, default=0.5, help="fit band start (Hz)")
    p.add_argument("--fit-max", type=float, default=20.0, help="fit band end (Hz)")
    p.add_argument("--plot", help="write a Bode plot (PNG) here")
    p.add_argument(
        "--band", help="Hz, LOW,HIGH: the band the plot shows; default the excited band"
    )
    p.add_argument(
        "--min-coherence",
        type=float,
        default=0.8,
        help="points of lower coherence are greyed out in the plot (default 0.8)",
    )
    p.add_argument("--member", type=int, default=0, help="batch member")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_frf)


def _scalar_or_list(values: np.ndarray) -> float | list[float | None] | None:
    """JSON value(s) of an index; a non-finite value (not defined) is ``null``."""
    arr = np.asarray(values, dtype=float)
    out = [float(v) if np.isfinite(v) else None for v in arr.reshape(-1)]
    return out[0] if arr.size == 1 else out


def _list_criteria(sets: Sequence[tuple[str, str, tuple[str, ...]]]) -> int:
    """Print every criteria set with the test methods it is the default of."""
    width = max(len(name) for name, _, _ in sets)
    print(f"{'set':<{width}}  {'default for':<28}  title")
    for name, title, families in sets:
        print(f"{name:<{width}}  {', '.join(families) or '—':<28}  {title}")
    return 0


def cmd_indices(args: argparse.Namespace) -> int:
    from hybridlab.analysis import criteria as criteria_sets

    if args.criteria == "list":
        return _list_criteria(criteria_sets.listing())
    if args.result is None:
        raise HybridlabError("indices: expected a result file (HDF5), or --criteria list")
    result = Result.load(args.result)
    criteria = criteria_sets.get(args.criteria, result)
    units, descriptions = criteria.units, criteria.descriptions
    values = criteria_sets.evaluate(criteria, result)
    errors = {}
    if args.reference:
        twin = Result.load(args.reference)
        reference = criteria_sets.evaluate(criteria, twin)
        errors = relative_errors(values, reference)
        values.update(criteria_sets.evaluate_twin(criteria, result, twin))
    if args.json:

        def quantity(v: np.ndarray, unit: str) -> dict[str, object]:
            return {"value": _scalar_or_list(v), "unit": unit}

        out: dict[str, object] = {k: quantity(v, units[k]) for k, v in values.items()}
        if args.reference:
            out.update({f"reference_{k}": quantity(v, units[k]) for k, v in reference.items()})
            out.update({f"error_{k}": quantity(v, "%") for k, v in errors.items()})
        print(json.dumps(out, indent=2))
        return 0
    b = args.member
    if not 0 <= b < result.batch:
        raise HybridlabError(f"--member {b}: the result has batch members 0 to {result.batch - 1}")
    title = f"{criteria.title} of {args.result}"
    print(title + (f", batch member {b} of {result.batch}" if result.batch > 1 else ""))
    width = max(7, *(len(k) for k in values))
    header = f"{'index':<{width}} {'value':>11} {'unit':<7}"
    if args.reference:
        header += f" {'reference':>11} {'error %':>8}"
    print(header + "  description")
    for key, v in values.items():
        line = f"{key:<{width}} {float(v[b]):>11.4f} {units[key]:<7}"
        if args.reference:
            ref = reference.get(key)
            line += (
                f" {float(ref[min(b, ref.size - 1)]):>11.4f} {float(errors[key][b]):>8.2f}"
                if ref is not None
                else f" {'—':>11} {'—':>8}"
            )
        print(line + f"  {descriptions[key]}")
    if args.reference:
        mean = float(np.mean([errors[k][b] for k in errors]))
        print(f"mean error {mean:.2f} %")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    check_folder_output(out, writes="figures", force=args.force)
    from hybridlab.report.figures import write_figures

    result = Result.load(args.result)
    reference = Result.load(args.reference) if args.reference else None
    figures = write_figures(result, out, args.member, reference)
    for path in figures:
        print(f"wrote {path}")
    for note in figures.notes:
        print(f"note: {note}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    out = Path(args.output) if args.output else Path(args.result).with_suffix("")
    check_folder_output(out, writes="report", force=args.force)
    from hybridlab.report.html import write_report

    result = Result.load(args.result)
    reference = Result.load(args.reference) if args.reference else None
    page = write_report(
        result,
        out,
        source=Path(args.result),
        reference=reference,
        reference_path=Path(args.reference) if args.reference else None,
        member=args.member,
    )
    print(f"wrote {page}")
    return 0


def _frequencies(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise HybridlabError(
            f"--frequencies {text!r}: expected comma-separated numbers in Hz, e.g. 0.5,1,2,5"
        ) from None
    if values.size == 0 or np.any(values <= 0):
        raise HybridlabError(f"--frequencies {text!r}: expected positive frequencies in Hz")
    return values


def _fit_orders(text: str) -> tuple[int, int]:
    try:
        num, den = (int(v) for v in text.split("/"))
    except ValueError:
        raise HybridlabError(f"--fit {text!r}: expected NUM/DEN orders, e.g. 4/4") from None
    if num < 0 or den < 1:
        raise HybridlabError(f"--fit {text!r}: expected orders NUM >= 0 and DEN >= 1")
    return num, den


def cmd_frf(args: argparse.Namespace) -> int:
    from hybridlab.identify import estimate_frf, fit_transfer_function
    from hybridlab.report.frf import (
        analytic_overlay,
        excited_band,
        parse_band,
        ratio_unit,
    )

    result = Result.load(args.result)
    x, y = result[args.input][args.member], result[args.output][args.member]
    freqs = _frequencies(args.frequencies)
    if not 0.0 <= args.min_coherence <= 1.0:
        raise HybridlabError(f"--min-coherence {args.min_coherence}: expected 0 to 1")
    nperseg = args.nperseg or min(x.size, max(256, round(10.0 / result.dt)))
    frf = estimate_frf(x, y, result.dt, nperseg=nperseg)
    if np.any(freqs < frf.frequency[0]) or np.any(freqs > frf.frequency[-1]):
        raise HybridlabError(
            f"--frequencies: the estimate covers {frf.frequency[0]:.3g} to "
            f"{frf.frequency[-1]:.3g} Hz"
        )
    if args.band:
        band = parse_band(args.band)
        band_source = "set with --band"
        if band[1] < frf.frequency[0] or band[0] > frf.frequency[-1]:
            raise HybridlabError(
                f"--band {args.band}: the estimate covers {frf.frequency[0]:.3g} to "
                f"{frf.frequency[-1]:.3g} Hz"
            )
    else:
        band = excited_band(x, result.dt)
        band_source = "input PSD within 20 dB of its peak"
    unit = ratio_unit(result.units.get(args.output, ""), result.units.get(args.input, ""))
    h = frf.at(freqs)
    mag = 20 * np.log10(np.abs(h))
    phase = np.degrees(frf.phase_at(freqs))
    coh = np.interp(freqs, frf.frequency, np.atleast_2d(frf.coherence)[0])
    analytic = analytic_overlay(result, args.input, args.output, args.member)
    if analytic is not None:
        ha = analytic.response(freqs)
        mag_a = 20 * np.log10(np.abs(ha))
        phase_a = np.degrees(np.angle(ha))
        phase_a += 360.0 * np.round((phase - phase_a) / 360.0)  # the estimate's branch
    fit = None
    if args.fit:
        n_num, n_den = _fit_orders(args.fit)
        fit = fit_transfer_function(frf, n_num, n_den, f_range=(args.fit_min, args.fit_max))
    if args.plot:
        from hybridlab.report.frf import plot_bode

        plot_bode(
            frf,
            Path(args.plot),
            args.input,
            args.output,
            fit=fit,
            input_unit=result.units.get(args.input, ""),
            output_unit=result.units.get(args.output, ""),
            band=band,
            band_source=band_source,
            min_coherence=args.min_coherence,
            analytic=analytic,
        )
    if args.json:
        out: dict[str, object] = {
            "input": args.input,
            "output": args.output,
            "ratio": f"{args.output} / {args.input}",
            "unit": unit,
            "band_hz": list(band),
            "frequency_hz": freqs.tolist(),
            "magnitude_db": mag.tolist(),
            "phase_deg": phase.tolist(),
            "coherence": coh.tolist(),
        }
        if analytic is not None:
            out["analytic"] = {
                "label": analytic.label,
                "magnitude_db": mag_a.tolist(),
                "phase_deg": phase_a.tolist(),
            }
        if fit is not None:
            out["fit"] = {
                "numerator": list(map(float, fit.num)),
                "denominator": list(map(float, fit.den)),
                "poles": [[float(p.real), float(p.imag)] for p in fit.poles],
            }
        print(json.dumps(out, indent=2))
        return 0
    ratio = f"{args.output} / {args.input}" + (f" ({unit})" if unit else "")
    print(f"FRF {ratio} of {args.result} (H1, {nperseg}-sample segments)")
    print(f"  band {band[0]:.3g} to {band[1]:.3g} Hz ({band_source})")
    gain_head = f"gain (dB of {unit})" if unit else "gain (dB)"
    header = f"{'f (Hz)':>8} {gain_head:>{max(10, len(gain_head))}} {'phase (deg)':>12}"
    header += f" {'coherence':>10}"
    if analytic is not None:
        header += f" {'H_io (dB)':>10} {'H_io (deg)':>11}"
    print(header)
    width = max(10, len(gain_head))
    for i, (f, g, p, c) in enumerate(zip(freqs, mag, phase, coh, strict=True)):
        mark = "" if c >= args.min_coherence else "  (low coherence)"
        line = f"{f:>8.3f} {g:>{width}.3f} {p:>12.2f} {c:>10.3f}"
        if analytic is not None:
            line += f" {mag_a[i]:>10.3f} {phase_a[i]:>11.2f}"
        print(line + mark)
    print(
        "gain (dB) = 20 log10 |output/input|"
        + (f", in dB of {unit}" if unit else "")
        + "; phase of the output against the input (negative: it lags)"
    )
    if analytic is not None:
        print(f"H_io: {analytic.label}")
    if fit is not None:
        print(f"fitted {len(fit.num) - 1}/{len(fit.den) - 1} transfer function, poles (rad/s):")
        for p in fit.poles:
            fn = abs(p) / (2 * np.pi)
            print(
                f"  {p.real:+.4g} {p.imag:+.4g}j   ({fn:.3f} Hz, damping {-p.real / abs(p):.3f})"
            )
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
