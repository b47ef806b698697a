"""The EFT commands (003): ``hybridlab stability FILE.toml`` and
``hybridlab identify servovalve RESULT.h5`` (registered by :mod:`hybridlab.commands.ifdl` and
:mod:`hybridlab.commands.identify`).

``stability FILE.toml``: the linear stability of an EFT test file's loop.

For the frame, servo-system and compensation of an ``[run] method = "eft"`` file: the
P-gain range of the three compensations (none, the exact inverse of the valve, 003's
lead), the frequency of the pole pair that goes unstable at the upper limit, the damping
of the natural velocity feedback ``c_nat`` and, at the file's gain, whether the loop is
stable and the damping ratio of the frame's mode (:mod:`hybridlab.analysis.eft`).

``identify servovalve RESULT.h5``: the fit of an identification test's result
(:mod:`hybridlab.identify.servovalve`): the 21-point flow curve of the stroke tests, or
``K_s``, ``f_v``, ``ζ_v`` and the delay of the valve sweep.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from hybridlab.errors import HybridlabError


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def eft_stability_report(path: str) -> dict[str, Any]:
    """The report of ``hybridlab stability FILE.toml`` for one test file (see the module)."""
    from hybridlab.analysis.eft import COMPENSATION_KINDS, EFTLoop, gain_range
    from hybridlab.config import load_test

    test = load_test(path)
    method = test.method
    if method.name != "eft" or method.batch != 1 or not hasattr(method, "frame"):
        raise HybridlabError(
            f"{path}: stability needs one (B = 1) effective force test of a [frame]"
        )
    hyd = method.side.plant.hydraulics
    comp = method.compensation
    frame = method.frame
    loop = EFTLoop(
        hyd, frame.mass, frame.restoring.linear_damping(), frame.restoring.stiffness,
        method.dt, comp.delay, comp.alpha, comp.epsilon,
    )  # fmt: skip
    in_file = {"none": "none", "linear": "003", "nonlinear": "003"}[comp.mode]
    out: dict[str, Any] = {}
    for kind in COMPENSATION_KINDS:
        r = gain_range(loop, kind)
        mode = loop.frame_mode(kind)
        out[kind] = {
            "gain_min": _finite(r.gain_min),
            "gain_max": _finite(r.gain_max),
            "unstable_frequency_hz": _finite(r.frequency_at_max),
            "stable_at_gain": bool(max(p.real for p in loop.poles(kind)) < 0),
            "frame_mode_damping_ratio": -mode.real / abs(mode),
        }
    out["file_compensation"] = in_file
    out["p_gain"] = hyd.p_gain
    out["epsilon"] = comp.epsilon
    out["natural_velocity_damping"] = hyd.natural_velocity_damping
    out["frame_frequency_hz"] = frame.natural_frequency
    out["frame_damping_ratio"] = frame.damping_ratio
    return out


UNITS = {
    "gain_min": "V/V",
    "gain_max": "V/V",
    "unstable_frequency_hz": "Hz",
    "frame_mode_damping_ratio": "",
    "natural_velocity_damping": "N*s/m",
}


def cmd_eft_stability(args: argparse.Namespace) -> int:
    """Print the report (text or JSON)."""
    rep = eft_stability_report(args.file)
    if args.json:
        rep["units"] = UNITS
        print(json.dumps(rep, indent=2))
        return 0
    print(
        f"EFT loop of {args.file}: frame {rep['frame_frequency_hz']:.3f} Hz, "
        f"{100 * rep['frame_damping_ratio']:.2f} %; G_p = {rep['p_gain']:g}, "
        f"epsilon = {100 * rep['epsilon']:+.1f} %; c_nat = "
        f"{rep['natural_velocity_damping'] / 1e3:.1f} kN*s/m"
    )
    for kind in ("none", "exact", "003"):
        r = rep[kind]
        lo = "-" if r["gain_min"] is None else f"{r['gain_min']:.3g}"
        hi = "-" if r["gain_max"] is None else f"{r['gain_max']:.3g}"
        fq = (
            "" if r["unstable_frequency_hz"] is None else f" ({r['unstable_frequency_hz']:.1f} Hz)"
        )
        state = "stable" if r["stable_at_gain"] else "UNSTABLE"
        print(
            f"  {kind:>5}: G_p from {lo} to {hi}{fq}; at the file's gain {state}, frame mode "
            f"{100 * r['frame_mode_damping_ratio']:.3f} % damped"
        )
    return 0


def eft_identification_fit(path: str) -> dict[str, Any]:
    """The fit of ``hybridlab identify servovalve`` for one result file (see the module)."""
    import numpy as np

    from hybridlab.engine.result import Result
    from hybridlab.identify.servovalve import fit_flow_curve, fit_servovalve

    result = Result.load(path)
    test = result.attributes.get("identification_test")
    if test not in ("flow_curve", "valve_sweep"):
        raise HybridlabError(f"{path}: not the result of a servovalve identification test")
    spool = result.signals.get("measured_spool_opening", result.signals["spool_opening"])
    if test == "flow_curve":
        stroke = result.signals.get(
            "measured_frame_displacement", result.signals["frame_displacement"]
        )
        fit = fit_flow_curve(stroke, spool, result.dt, float(result.attributes["piston_area"]))
        return {
            "test": test,
            "spool_opening": [float(x) for x in fit.spool],
            "flow": [float(q) for q in fit.flow],
            "flow_fraction": [float(q) for q in fit.flow / np.max(np.abs(fit.flow))],
            "samples": fit.samples,
        }
    valve = fit_servovalve(
        result.signals["stroke_command_voltage"][0],
        spool[0],
        result.dt,
        p_gain=float(result.attributes.get("p_gain", 1.0)),
    )
    return {
        "test": test,
        "valve_gain": valve.valve_gain,
        "valve_frequency": valve.frequency,
        "valve_damping": valve.damping,
        "delay": valve.delay,
    }


FIT_UNITS = {
    "spool_opening": "",
    "flow": "m^3/s",
    "flow_fraction": "",
    "valve_gain": "1/V",
    "valve_frequency": "Hz",
    "valve_damping": "",
    "delay": "s",
}


def cmd_eft_identify(args: argparse.Namespace) -> int:
    """Print the fit (text or JSON)."""
    fit = eft_identification_fit(args.result)
    if args.json:
        fit["units"] = {k: v for k, v in FIT_UNITS.items() if k in fit}
        print(json.dumps(fit, indent=2))
        return 0
    if fit["test"] == "flow_curve":
        print(f"no-load flow curve from {fit['samples']} samples (l/min):")
        for x, q in zip(fit["spool_opening"], fit["flow"], strict=True):
            print(f"  {100 * x:+6.0f} %  {q * 60e3:9.2f}")
        return 0
    print(
        f"servovalve Eq. (4): K_s = {fit['valve_gain']:.5f} /V, f_v = "
        f"{fit['valve_frequency']:.3f} Hz, zeta_v = {fit['valve_damping']:.4f}; "
        f"delay 2 zeta_v/omega_v = {1e3 * fit['delay']:.3f} ms"
    )
    return 0
