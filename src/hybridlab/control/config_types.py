"""TOML types of the controllers: ``[controller] type = …``.

``pid``: the PID + band-pass shaker compensator of 000 Fig. 4.20, with the gain sets of
000 Tables 5.2/5.3 or custom gains (controller units kine, cm, V; see
:mod:`hybridlab.control.pid`), each gain overridable and batchable.
"""

from __future__ import annotations

from typing import Any

from hybridlab.control.filters import EQ_4_10_GAIN, EQ_4_10_SOS
from hybridlab.control.pid import PIDGains
from hybridlab.control.shaker_compensation import ShakerCompensator
from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field, part

_GAIN_NAMES = tuple(PIDGains.__dataclass_fields__)


@part(
    "controller",
    "pid",
    {
        "gains": Field(
            "str", "table_5_2", choices=("table_5_2", "table_5_3_sdof", "table_5_3_jds", "custom")
        ),
        **{name: Field("dimensionless", None) for name in _GAIN_NAMES},
        "prefilter": Field("str", "chebyshev", choices=("chebyshev", "eq_4_10")),
    },
)
def _pid(v: dict[str, Any], ctx: Context) -> ShakerCompensator:
    if v["gains"] == "custom":
        missing = [n for n in _GAIN_NAMES if v[n] is None]
        if missing:
            raise ConfigError(missing[0], "(missing)", "a gain (gains='custom')")
        chosen = {n: v[n] for n in _GAIN_NAMES}
    else:
        preset = getattr(PIDGains, v["gains"])()
        chosen = {n: (v[n] if v[n] is not None else getattr(preset, n)) for n in _GAIN_NAMES}
    v.update(chosen)
    prefilter = (EQ_4_10_SOS, EQ_4_10_GAIN) if v["prefilter"] == "eq_4_10" else None
    if prefilter is not None and abs(ctx.dt - 1e-3) > 1e-12:
        raise ConfigError("prefilter", "eq_4_10", "'chebyshev' (Eq. 4.10 is for 1 ms)")
    return ShakerCompensator(PIDGains(**chosen), ctx.dt, prefilter=prefilter)
