"""``hybridlab identify MODEL RESULT.h5``: fit a device model to a test's result.

``mr``: the Gavin (000 §4.3.2) and Bingham (001 Eq. 1) MR damper models from a component
test (:func:`hybridlab.commands.semi_active.cmd_identify_mr`); ``servovalve``: the no-load
flow curve or the servovalve of Eq. (4) from an EFT identification test (003,
:func:`hybridlab.commands.eft.cmd_eft_identify`).
"""

from __future__ import annotations

from typing import Any

from hybridlab.commands.eft import cmd_eft_identify
from hybridlab.commands.semi_active import cmd_identify_mr


def register(sub: Any) -> None:
    """Add ``hybridlab identify mr`` and ``hybridlab identify servovalve``."""
    ident = sub.add_parser("identify", help="identify a device model from a result")
    what = ident.add_subparsers(dest="model", required=True, metavar="MODEL")
    mr = what.add_parser(
        "mr",
        help="Gavin (000 §4.3.2) and Bingham (001 Eq. 1) MR damper models",
        description="Fits the Gavin model by the four steps of 000 §4.3.2 and the Bingham "
        "model of 001 Eq. (1) to a component-test result with one constant current per "
        "batch member (examples/mr_identification.toml); prints the parameters in SI and "
        "the energy each test absorbs, measured and modelled (000 Table 4.3).",
        formatter_class=ident.formatter_class,
    )
    mr.add_argument("data", help="result file of a component test (HDF5)")
    mr.add_argument("--reference-current", type=float, default=0.25, help="current of step 1 (A)")
    mr.add_argument("--json", action="store_true", help="print one JSON object")
    mr.set_defaults(func=cmd_identify_mr)
    valve = what.add_parser(
        "servovalve",
        help="flow curve or servovalve of an EFT identification test (003)",
        description="Fits the result of a [run] method = 'servovalve_identification' test: "
        "the 21-point no-load flow curve (flow_curve) or Eq. (4)'s K_s, f_v, zeta_v and its "
        "low-frequency delay (valve_sweep), from the measured signals.",
        formatter_class=ident.formatter_class,
    )
    valve.add_argument("result", help="result file (HDF5) of an identification test")
    valve.add_argument(
        "--json", action="store_true", help='print one JSON object, with a "units" object'
    )
    valve.set_defaults(func=cmd_eft_identify)
