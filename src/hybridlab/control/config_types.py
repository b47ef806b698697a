"""TOML types of the controllers: ``[controller] type = …``.

``pid``: the PID + band-pass shaker compensator of 000 Fig. 4.20, with the gain sets of
000 Tables 5.2/5.3 or custom gains (controller units kine, cm, V; see
:mod:`hybridlab.control.pid`), each gain overridable and batchable.

``[compensator] type = …`` (actuator RTHS, :mod:`hybridlab.control.compensation`):
``none``, ``benchmark`` (the RTHS benchmark's PI + phase lead), ``phase_lead``,
``extrapolation``, ``inverse``, ``derivative_feedforward`` and ``adaptive``, each with an
optional PI feedback (``feedback``, ``kp``, ``ki`` in 1/s) and the plant's DC ``gain``;
``rls``, the RLS inverse model of the multi-axial benchmark (:mod:`hybridlab.control.rls`):
``preset = "marths"`` gives each actuator its own ``θ₀``, ``P₀`` (``actuator = 1`` or ``2``
picks one set for every device, as a single-axis RTHS needs), ``"custom"`` takes
``theta0`` (n weights) and ``covariance`` (n × n values, row by row).
"""

from __future__ import annotations

from typing import Any

from hybridlab.control.compensation import (
    Adaptive,
    Compensator,
    DerivativeFeedforward,
    Extrapolation,
    Identity,
    Inverse,
    PhaseLead,
    RLSInverse,
    taylor_coefficients,
)
from hybridlab.control.filters import EQ_4_10_GAIN, EQ_4_10_SOS
from hybridlab.control.pid import PIDGains
from hybridlab.control.rls import MARTHS_P0, MARTHS_THETA0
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


_PI = {
    "feedback": Field("bool", False),
    "kp": Field("dimensionless", 0.0),
    "ki": Field("dimensionless", 0.0),
    "converters": Field("bool", True),
    "gain": Field("dimensionless", 1.0),
}
"""Common keys of the RTHS compensators (``ki`` in 1/s, ``gain`` the plant's DC gain)."""


def _common(v: dict[str, Any], ctx: Context) -> dict[str, Any]:
    """The :class:`Compensator` settings of the keys every form has."""
    return {"dt": ctx.dt, **{k: v[k] for k in _PI}}


@part("compensator", "none", {"converters": Field("bool", False)})
def _no_compensator(v: dict[str, Any], ctx: Context) -> Compensator | None:
    return Identity(ctx.dt) if v["converters"] else None


@part("compensator", "benchmark", {})
def _benchmark_compensator(v: dict[str, Any], ctx: Context) -> Compensator:
    return PhaseLead.benchmark(ctx.dt)


@part(
    "compensator",
    "phase_lead",
    {**_PI, "lead_time": Field("time"), "alpha": Field("dimensionless")},
)
def _phase_lead(v: dict[str, Any], ctx: Context) -> Compensator:
    t, alpha = v["lead_time"], v["alpha"]
    if not (t > 0 and 0 < alpha < 1):
        raise ConfigError("alpha", alpha, "0 < alpha < 1 and a positive lead_time")
    pole = 1.0 / (alpha * t)  # (T s + 1)/(α T s + 1) = (s/α + pole)/(s + pole)
    return PhaseLead(**_common(v, ctx), lead=(1.0 / alpha, pole, pole))


@part(
    "compensator",
    "extrapolation",
    {**_PI, "delay": Field("time"), "order": Field("int", 3), "node_spacing": Field("time", 0.0)},
)
def _extrapolation(v: dict[str, Any], ctx: Context) -> Compensator:
    return Extrapolation(
        **_common(v, ctx), delay=v["delay"], order=v["order"], node_spacing=v["node_spacing"]
    )


@part("compensator", "inverse", {**_PI, "delay": Field("time")})
def _inverse(v: dict[str, Any], ctx: Context) -> Compensator:
    return Inverse(**_common(v, ctx), delay=v["delay"])


@part("compensator", "derivative_feedforward", {**_PI, "delay": Field("time")})
def _derivative(v: dict[str, Any], ctx: Context) -> Compensator:
    return DerivativeFeedforward(**_common(v, ctx), delay=v["delay"])


@part(
    "compensator",
    "adaptive",
    {
        **_PI,
        "delay": Field("time"),
        "bound_factor": Field("dimensionless", 2.0),
        "forgetting": Field("dimensionless", 0.9995),
        "filter_frequency": Field("frequency", 20.0),
        "warmup": Field("time", 0.5),
    },
)
def _adaptive(v: dict[str, Any], ctx: Context) -> Compensator:
    f = v["bound_factor"]
    if not f > 1:
        raise ConfigError("bound_factor", f, "a factor above 1")
    if not v["gain"] > 0:
        raise ConfigError("gain", v["gain"], "a positive plant gain")
    bounds = tuple((a / f, a * f) for a in taylor_coefficients(v["delay"], v["gain"]))
    return Adaptive(
        **_common(v, ctx),
        delay=v["delay"],
        bounds=bounds,
        forgetting=v["forgetting"],
        filter_frequency=v["filter_frequency"],
        warmup=round(v["warmup"] / ctx.dt),
    )


@part(
    "compensator",
    "rls",
    {
        "preset": Field("str", "marths", choices=("marths", "custom")),
        "actuator": Field("int", 0),
        "theta0": Field("dimensionless", None, many=True),
        "covariance": Field("dimensionless", None, many=True),
        "filter_frequency": Field("frequency", 20.0),
        "filter_order": Field("int", 4),
        "signal_scale": Field("dimensionless", 1000.0),
    },
)
def _rls(v: dict[str, Any], ctx: Context) -> RLSInverse | tuple[RLSInverse, ...]:
    """One RLS compensator, or one per actuator (``preset = "marths"``, ``actuator = 0``)."""
    if v["preset"] == "custom":
        if v["theta0"] is None or v["covariance"] is None:
            raise ConfigError("compensator.theta0", "(missing)", "theta0 and covariance")
        n = len(v["theta0"])
        cov = list(v["covariance"])
        if len(cov) != n * n:
            raise ConfigError("compensator.covariance", cov, f"{n * n} values (n × n)")
        sets = [(tuple(v["theta0"]), tuple(tuple(cov[i * n : (i + 1) * n]) for i in range(n)))]
    else:
        sets = list(zip(MARTHS_THETA0, MARTHS_P0, strict=True))
        if v["actuator"] not in (0, 1, 2):
            raise ConfigError("compensator.actuator", v["actuator"], "0 (each its own), 1 or 2")
        if v["actuator"]:
            sets = [sets[v["actuator"] - 1]]
    built = tuple(
        RLSInverse(
            ctx.dt,
            converters=False,
            theta0=theta,
            covariance=cov,
            filter_frequency=v["filter_frequency"],
            filter_order=v["filter_order"],
            signal_scale=v["signal_scale"],
        )
        for theta, cov in sets
    )
    return built[0] if len(built) == 1 else built
