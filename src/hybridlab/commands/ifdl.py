"""The commands of the IFDL shake-table test (000): ``hybridlab feasibility``,
``stability`` and ``tune``.

``feasibility FILE`` sweeps the input level on the ideal lab for the largest one within the
000 Table 5.1 limits (:mod:`hybridlab.analysis.feasibility`); ``stability`` reports the
compensated shaker loop of 000 Fig. 4.20 for the gain sets of Tables 5.2/5.3 (with an EFT
test file, the EFT loop of :mod:`hybridlab.commands.eft`); ``tune FILE`` searches the shaker
PID gains on the test's velocity command (000 §5.3, :mod:`hybridlab.analysis.shaker_tuning`:
each candidate is a run of the executor on the test's own rig with the Eq. (4.7) shaker).
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any

import numpy as np

from hybridlab.engine.executor import run_virtual
from hybridlab.errors import HybridlabError

if TYPE_CHECKING:
    from hybridlab.control.pid import PIDGains

_GAIN_SETS = ("table_5_2", "table_5_3_sdof", "table_5_3_jds")
_GAIN_NAMES = ("kg1", "kg2", "kp", "ki", "kd", "kdi")
GAIN_UNITS = {"kg1": "1", "kg2": "1", "kp": "V/kine", "ki": "V/cm", "kd": "V*s/kine"}
GAIN_UNITS |= {"kdi": "1/s"}
"""Units of the shaker gains (:mod:`hybridlab.control.pid`; ``"1"``: dimensionless)."""
_GAIN_HELP = {
    "kg1": ("the polarity gain K_g1", "dimensionless"),
    "kg2": ("the overall gain K_g2", "dimensionless"),
    "kp": ("the proportional gain K_p", "V/kine"),
    "ki": ("the integral gain K_i", "V/cm"),
    "kd": ("the derivative gain K_d", "V·s/kine"),
    "kdi": ("the stroke feedback gain K_di", "1/s"),
}
LOOP_UNITS = {
    "max_pole_modulus": "1",
    "gain_margin_db": "dB",
    "phase_crossover_hz": "Hz",
    "phase_margin_deg": "deg",
    "critical_kp": "V/kine",
    "h_io_1hz_db": "dB",
    "h_io_1hz_deg": "deg",
    "tracking_1hz_db": "dB",
    "tracking_1hz_deg": "deg",
}
"""Units of the fields of a loop summary (``stable`` is a flag and has none)."""


def register(sub: Any) -> None:
    """Add ``hybridlab feasibility``, ``stability`` and ``tune``."""
    json_help = 'print one JSON object, with a "units" object of the same shape'
    p = sub.add_parser("feasibility", help="largest input level within the Table 5.1 limits")
    p.add_argument("file", help="test file (TOML) with the ideal lab")
    p.add_argument(
        "--min-level",
        metavar="GAL",
        type=float,
        default=5.0,
        help="lowest peak input level (gal = cm/s²)",
    )
    p.add_argument(
        "--max-level",
        metavar="GAL",
        type=float,
        default=100.0,
        help="highest peak input level (gal = cm/s²)",
    )
    p.add_argument(
        "--levels",
        metavar="N",
        type=int,
        default=20,
        help="number of levels, evenly spaced (count)",
    )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_feasibility)

    p = sub.add_parser(
        "stability",
        help="stability of the compensated shaker loop, or of an EFT test's loop",
        description="Without FILE: the IFDL shaker loop of 000 Fig. 4.20 for the gain sets "
        "of Tables 5.2/5.3. With an EFT test file (003): the P-gain range (gain_min, "
        "gain_max) for no compensation, the exact valve inverse and 003's compensation, the "
        "frequency of the pole pair that crosses at the upper limit and the frame mode at the "
        "file's gain.",
    )
    p.add_argument("file", nargs="?", help='EFT test file (TOML, [run] method = "eft"); see above')
    p.add_argument(
        "--gains",
        default="all",
        choices=(*_GAIN_SETS, "all"),
        help="gain set of 000 Table 5.2/5.3 to report; the default, all, reports every set",
    )
    p.add_argument(
        "--dt", metavar="MS", type=float, default=1.0, help="sample time of the loop (ms)"
    )
    for name in _GAIN_NAMES:
        label, unit = _GAIN_HELP[name]
        p.add_argument(
            f"--{name}",
            metavar="X",
            type=float,
            help=f"replace {label} of the --gains set ({unit}; default: the set's value)",
        )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_stability)

    p = sub.add_parser("tune", help="tune the shaker PID gains on a test's velocity command")
    p.add_argument("file", help="test file (TOML) with the ideal lab")
    p.add_argument(
        "--min-gain-margin",
        metavar="DB",
        type=float,
        default=2.5,
        help="smallest gain margin a tuned set may have (dB)",
    )
    p.add_argument(
        "--max-evaluations",
        metavar="N",
        type=int,
        default=120,
        help="loop simulations the search may spend (count)",
    )
    p.add_argument(
        "--reference",
        default="raw",
        choices=("raw", "prefiltered"),
        help="velocity the shaker must track (m/s): raw = the test's velocity command, "
        "prefiltered = the command after the band-pass P of 000 Fig. 4.20 (no DC, no drift)",
    )
    p.add_argument(
        "--max-peak",
        metavar="DB",
        type=float,
        default=6.0,
        help="largest closed-loop gain |H_io| allowed from 0.1 Hz to 0.45/dt (dB)",
    )
    p.add_argument("--json", action="store_true", help=json_help)
    p.set_defaults(func=cmd_tune)


def cmd_feasibility(args: argparse.Namespace) -> int:
    from hybridlab.analysis.feasibility import DISPLAY, feasibility_sweep
    from hybridlab.config import load_test

    test = load_test(args.file)
    levels = np.linspace(args.min_level, args.max_level, args.levels) * 1e-2  # gal → m/s²
    feas = feasibility_sweep(test.method, levels)
    units = {name: (scale, unit) for name, (scale, unit, _) in DISPLAY.items()}
    if args.json:
        print(
            json.dumps(
                {
                    "max_level_gal": feas.max_level * 100,
                    "binding": feas.binding,
                    "level_at_limit_gal": {k: v * 100 for k, v in feas.level_at_limit.items()},
                    "levels_gal": (feas.levels * 100).tolist(),
                    "peaks_si": {k: v.tolist() for k, v in feas.peaks.items()},
                    "limits_si": {k: float(v) for k, v in feas.limits.items()},
                    "units": {
                        "max_level_gal": "gal",
                        "level_at_limit_gal": "gal",
                        "levels_gal": "gal",
                        "peaks_si": {k: DISPLAY[k][2] for k in feas.peaks},
                        "limits_si": {k: DISPLAY[k][2] for k in feas.limits},
                    },
                },
                indent=2,
            )
        )
        return 0
    print(f"Feasible input level of {args.file} (ideal lab, 000 Table 5.1 limits)")
    header = f"{'level (gal)':>12}" + "".join(
        f" {name.replace('_', ' ') + ' (' + units[name][1] + ')':>22}" for name in feas.peaks
    )
    print(header)
    for i, level in enumerate(feas.levels):
        row = f"{level * 100:>12.2f}"
        for name, values in feas.peaks.items():
            scale = units[name][0]
            mark = "*" if values[i] > feas.limits[name] else " "
            row += f" {values[i] * scale:>21.3f}{mark}"
        print(row)
    print(
        "limits: "
        + ", ".join(
            f"{n.replace('_', ' ')} {feas.limits[n] * units[n][0]:g} {units[n][1]}"
            for n in feas.limits
        )
        + "   (* = exceeded)"
    )
    for name, level in feas.level_at_limit.items():
        text = f"{level * 100:.2f} gal" if np.isfinite(level) else "not reached"
        print(f"  {name.replace('_', ' ')} reaches its limit at {text}")
    print(
        f"maximum input level {feas.max_level * 100:.2f} gal; binding constraint: "
        f"{feas.binding.replace('_', ' ')}"
    )
    return 0


def _loop_summary(gains: PIDGains, dt: float) -> dict[str, float | bool]:
    from hybridlab.analysis.shaker_loop_response import closed_loop_response, tracking_response
    from hybridlab.analysis.shaker_loop_stability import stability_report

    rep = stability_report(gains, dt)
    h = complex(closed_loop_response(np.array([1.0]), gains, dt)[0])
    tr = complex(tracking_response(np.array([1.0]), gains, dt)[0])
    return {
        "stable": bool(rep.stable),
        "max_pole_modulus": float(rep.max_pole_modulus),
        "gain_margin_db": float(rep.gain_margin_db),
        "phase_crossover_hz": float(rep.phase_crossover_hz),
        "phase_margin_deg": float(rep.phase_margin_deg),
        "critical_kp": float(rep.critical_kp),
        "h_io_1hz_db": 20 * float(np.log10(abs(h))),
        "h_io_1hz_deg": float(np.degrees(np.angle(h))),
        "tracking_1hz_db": 20 * float(np.log10(abs(tr))),
        "tracking_1hz_deg": float(np.degrees(np.angle(tr))),
    }


def _print_loop(name: str, gains: PIDGains, info: dict[str, float | bool]) -> None:
    g = gains
    print(
        f"{name}: Kg1 = {g.kg1:g}, Kg2 = {g.kg2:.4g}, Kp = {g.kp:.4g}, Ki = {g.ki:.4g}, "
        f"Kd = {g.kd:.4g}, Kdi = {g.kdi:.4g}"
    )
    print(
        f"  {'STABLE' if info['stable'] else 'UNSTABLE'}: largest closed-loop pole modulus "
        f"{info['max_pole_modulus']:.5f}; gain margin {info['gain_margin_db']:.2f} dB at "
        f"{info['phase_crossover_hz']:.2f} Hz; phase margin {info['phase_margin_deg']:.1f} deg"
    )
    print(f"  critical Kp (other gains fixed): {info['critical_kp']:.4g}")
    if not info["stable"] and name.startswith("table_5_3"):
        print(
            "  (the gains of 000 Table 5.3 were set on the facility; on the plain Eq. (4.7) "
            "model they are unstable — see docs/decisions.md, 'Table 5.3 gains')"
        )
    print(
        f"  at 1 Hz: command -> velocity {info['h_io_1hz_db']:.2f} dB, "
        f"{info['h_io_1hz_deg']:.1f} deg; pre-filtered command -> velocity "
        f"{info['tracking_1hz_db']:.2f} dB, {info['tracking_1hz_deg']:.1f} deg"
    )


def cmd_stability(args: argparse.Namespace) -> int:
    if args.file is not None:
        from hybridlab.commands.eft import cmd_eft_stability

        return cmd_eft_stability(args)
    from hybridlab.control.pid import PIDGains

    dt = args.dt * 1e-3
    if not dt > 0:
        raise HybridlabError(f"--dt {args.dt}: expected a positive sample time in ms")
    overrides = {n: getattr(args, n) for n in _GAIN_NAMES if getattr(args, n) is not None}
    if overrides and args.gains == "all":
        raise HybridlabError("gain overrides need one --gains set to start from, e.g. table_5_2")
    names = _GAIN_SETS if args.gains == "all" else (args.gains,)
    sets = {}
    for name in names:
        base = getattr(PIDGains, name)()
        values = {n: overrides.get(n, getattr(base, n)) for n in _GAIN_NAMES}
        sets[name + (" (modified)" if overrides else "")] = PIDGains(**values)
    report = {name: _loop_summary(gains, dt) for name, gains in sets.items()}
    if args.json:
        data: dict[str, Any] = {
            name: {**info, "gains": {n: float(getattr(sets[name], n)) for n in _GAIN_NAMES}}
            for name, info in report.items()
        }
        data["units"] = {name: {**LOOP_UNITS, "gains": GAIN_UNITS} for name in report}
        print(json.dumps(data, indent=2))
        return 0
    print(f"Shaker loop of 000 Fig. 4.20 on the Eq. (4.7) model, dt = {args.dt:g} ms")
    for name, gains in sets.items():
        _print_loop(name, gains, report[name])
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    from hybridlab.analysis.shaker_tuning import tune_shaker_gains, tuning_command, tuning_lab
    from hybridlab.config import load_test
    from hybridlab.control.pid import PIDGains

    test = load_test(args.file)
    method = test.method
    if method.batch != 1 or test.record_every != 1:
        raise HybridlabError(
            f"{args.file}: tune needs a B = 1 test recorded at every tick (batch "
            f"{method.batch}, one sample every {test.record_every} ticks)"
        )
    command = tuning_command(run_virtual(method, test.n_steps).signals, args.file)
    tuned = tune_shaker_gains(
        command,
        method.dt,
        min_gain_margin_db=args.min_gain_margin,
        max_evaluations=args.max_evaluations,
        reference=args.reference,
        max_peak_db=args.max_peak,
        lab=tuning_lab(method.dt, method.side),
    )
    start = _loop_summary(PIDGains.table_5_2(), method.dt)
    best = _loop_summary(tuned.gains, method.dt)
    if args.json:
        g = tuned.gains
        print(
            json.dumps(
                {
                    "gains": {
                        n: float(getattr(g, n)) for n in ("kg1", "kg2", "kp", "ki", "kd", "kdi")
                    },
                    "velocity_error_std": tuned.velocity_error_std,
                    "initial_error_std": tuned.initial_error_std,
                    "evaluations": tuned.evaluations,
                    "tuned": best,
                    "table_5_2": start,
                    "units": {
                        "gains": GAIN_UNITS,
                        "velocity_error_std": "m/s",
                        "initial_error_std": "m/s",
                        "tuned": LOOP_UNITS,
                        "table_5_2": LOOP_UNITS,
                    },
                },
                indent=2,
            )
        )
        return 0
    print(
        f"Shaker gains tuned on the velocity command of {args.file} (000 §5.3): "
        f"{tuned.evaluations} loop simulations, reference = {args.reference} command"
    )
    print(
        f"  velocity error std: Table 5.2 {tuned.initial_error_std * 100:.3f} kine -> tuned "
        f"{tuned.velocity_error_std * 100:.3f} kine"
    )
    _print_loop("Table 5.2", PIDGains.table_5_2(), start)
    _print_loop("tuned", tuned.gains, best)
    g = tuned.gains
    print("[controller] for a test file:")
    print('  type = "pid"\n  gains = "custom"')
    for n in _GAIN_NAMES:
        print(f"  {n} = {float(getattr(g, n)):.6g}")
    return 0
