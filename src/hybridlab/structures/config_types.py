"""TOML types of the numerical substructure: ``[structure] type = …``.

``sdof`` (000 Table 5.5), ``shear_building`` (masses, story stiffnesses, modal damping
ratios), ``from_frequencies`` (a shear building with given natural frequencies, 000
Tables 5.10/5.11), ``jds`` (two such frames joined by a damper, 000 §5.6) and ``fe`` (a
grillage truss of the small FE tool, optionally Guyan-reduced, 002 §2). The damper
(the experimental device) sits at ``damper_story``, or one device at each of a shear
building's ``device_stories``. ``rths_benchmark`` is the 3-DOF frame
of the RTHS benchmark (``case`` 1–4, the experimental DOF at floor 1). ``opensees`` is an
openseespy script (``script``, :mod:`hybridlab.structures.opensees_model`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field, part
from hybridlab.structures.builders import (
    couple,
    sdof,
    shear_building,
    shear_building_from_frequencies,
)
from hybridlab.structures.damping import modal_damping
from hybridlab.structures.fe.tables import GRILLAGE_FIELDS, linear_structure, read_grillage
from hybridlab.structures.linear import LinearStructure

_FRAME = {
    "total_mass": Field("mass"),
    "frequencies": Field("frequency", many=True),
    "damping_ratios": Field("ratio", many=True),
}


def _floor(key: str, floor: int, n: int) -> int:
    if not 1 <= floor <= n:
        raise ConfigError(key, floor, f"a floor number from 1 to {n}")
    return floor - 1


def _frame(v: Mapping[str, Any], key: str, device_floors: list[int] | None) -> LinearStructure:
    n = len(v["frequencies"])
    if len(v["damping_ratios"]) != n:
        raise ConfigError(
            f"{key}.damping_ratios", list(v["damping_ratios"]), f"{n} ratios (one per mode)"
        )
    return shear_building_from_frequencies(
        v["total_mass"], v["frequencies"], v["damping_ratios"], device_floors=device_floors
    )


@part(
    "structure",
    "sdof",
    {"mass": Field("mass"), "frequency": Field("frequency"), "damping_ratio": Field("ratio")},
)
def _sdof(v: dict[str, Any], ctx: Context) -> LinearStructure:
    return sdof(v["mass"], v["frequency"], v["damping_ratio"])


@part(
    "structure",
    "shear_building",
    {
        "masses": Field("mass", many=True),
        "stiffnesses": Field("stiffness", many=True),
        "damping_ratios": Field("ratio", many=True),
        "damper_story": Field("int", None),
        "device_stories": Field("int", None, many=True),
    },
)
def _shear(v: dict[str, Any], ctx: Context) -> LinearStructure:
    n = len(v["masses"])
    for name in ("stiffnesses", "damping_ratios"):
        if len(v[name]) != n:
            raise ConfigError(name, list(v[name]), f"{n} values (one a floor)")
    if (v["damper_story"] is None) == (v["device_stories"] is None):
        raise ConfigError(
            "damper_story", v["damper_story"], "one of damper_story or device_stories (a list)"
        )
    if v["device_stories"] is None:
        stories = [_floor("damper_story", v["damper_story"], n) + 1]
    else:  # several experimental devices, e.g. one per physical side, in device order
        stories = [_floor("device_stories", i, n) + 1 for i in v["device_stories"]]
    base = shear_building(v["masses"], v["stiffnesses"])
    c = modal_damping(base.mass, base.stiffness, v["damping_ratios"])
    return shear_building(v["masses"], v["stiffnesses"], damping=c, device_floors=stories)


@part("structure", "from_frequencies", {**_FRAME, "damper_story": Field("int")})
def _from_frequencies(v: dict[str, Any], ctx: Context) -> LinearStructure:
    story = _floor("damper_story", v["damper_story"], len(v["frequencies"])) + 1
    return _frame(v, "structure", [story])


@part(
    "structure",
    "jds",
    {
        "frame_a": Field("table"),
        "frame_b": Field("table"),
        "floor_a": Field("int"),
        "floor_b": Field("int"),
    },
)
def _jds(v: dict[str, Any], ctx: Context) -> LinearStructure:
    fa = ctx.read(v["frame_a"], "structure.frame_a", _FRAME)
    fb = ctx.read(v["frame_b"], "structure.frame_b", _FRAME)
    a = _frame(fa, "structure.frame_a", None)
    b = _frame(fb, "structure.frame_b", None)
    ia = _floor("structure.floor_a", v["floor_a"], a.n_dof)
    ib = _floor("structure.floor_b", v["floor_b"], b.n_dof)
    v["frame_a"], v["frame_b"] = fa, fb
    # the top floors of both frames, which the indices of 000 Tables 5.13–5.16 read
    n_a, n_b = a.n_dof, b.n_dof
    ctx.attributes["index_floors"] = {
        f"{n_a}R": f"floor_velocity_{n_a}",
        f"{n_b}R": f"floor_velocity_{n_a + n_b}",
    }
    return couple(a, b, ia, ib)


@part("structure", "fe", {**GRILLAGE_FIELDS, "device_node": Field("int", 0)})
def _fe(v: dict[str, Any], ctx: Context) -> LinearStructure:
    model = read_grillage(v, ctx)
    return linear_structure(model, v["reduce_to"], v["damping_ratio"], v["device_node"])


@part("structure", "rths_benchmark", {"case": Field("int", 1)})
def _rths_benchmark(v: dict[str, Any], ctx: Context) -> LinearStructure:
    from hybridlab.structures.rths_benchmark import reference_frame

    return reference_frame(v["case"])


_LAWS = ("linear", "bilinear", "bouc_wen")

_ELEMENT_LAWS = {
    "stiffnesses": Field("stiffness", many=True),
    "law": Field("str", "bilinear", choices=_LAWS),
    "yield_displacements": Field("length", None, many=True),
    "post_yield_ratios": Field("ratio", None, many=True),
    "bouc_wen_a": Field("dimensionless", 1.0),
    "bouc_wen_beta": Field("dimensionless", 0.5),
    "bouc_wen_gamma": Field("dimensionless", 0.5),
    "bouc_wen_n": Field("dimensionless", 2.0),
    "damping_ratio": Field("ratio"),
    "damping": Field("str", "rayleigh", choices=("rayleigh", "modal")),
    "rho_infinity": Field("dimensionless", 1.0),
    "hht_alpha": Field("dimensionless", 0.0),
    "newton_iterations": Field("int", 2),
}
_OPTIONS = ("rho_infinity", "hht_alpha", "newton_iterations")


def _laws(v: dict[str, Any], count: int, what: str) -> list[Any]:
    """One law per element (story) from the table's lists, ``count`` of them."""
    from hybridlab.devices.hysteretic import Bilinear, BoucWen
    from hybridlab.structures.nonlinear import Linear

    keys = ["stiffnesses"] if v["law"] == "linear" else [
        "stiffnesses", "yield_displacements", "post_yield_ratios"]  # fmt: skip
    for name in keys:
        if v[name] is None or len(v[name]) != count:
            given = None if v[name] is None else list(v[name])
            raise ConfigError(f"structure.{name}", given, f"{count} values (one a {what})")
    if v["law"] == "linear":
        return [Linear(k) for k in v["stiffnesses"]]
    rows = zip(v["stiffnesses"], v["yield_displacements"], v["post_yield_ratios"], strict=True)
    if v["law"] == "bilinear":
        return [Bilinear(k, xy, a) for k, xy, a in rows]
    shape = (v["bouc_wen_a"], v["bouc_wen_beta"], v["bouc_wen_gamma"], v["bouc_wen_n"])
    return [BoucWen(k, xy, a, *shape) for k, xy, a in rows]


@part(
    "structure",
    "nonlinear_shear_building",
    {"masses": Field("mass", many=True), **_ELEMENT_LAWS, "device_story": Field("int")},
)
def _nonlinear_shear(v: dict[str, Any], ctx: Context) -> Any:
    """A yielding shear building (:mod:`hybridlab.structures.nonlinear`): one story law a
    floor, the experimental device at ``device_story``; the integrator options of
    ``run.integrator`` ride along."""
    from hybridlab.structures.nonlinear import nonlinear_shear_building

    n = len(v["masses"])
    laws = _laws(v, n, "story")
    _floor("structure.device_story", v["device_story"], n)
    options = {key: v[key] for key in _OPTIONS}
    structure = nonlinear_shear_building(
        v["masses"], laws, v["damping_ratio"], v["damping"], [v["device_story"]], options
    )
    ctx.attributes["damping"] = structure.damping_note
    return structure


@part(
    "structure",
    "nonlinear_mdof",
    {
        "masses": Field("mass", many=True),
        "from_dofs": Field("int", many=True),
        "to_dofs": Field("int", many=True),
        **_ELEMENT_LAWS,
        "device_element": Field("int"),
    },
)
def _nonlinear_mdof(v: dict[str, Any], ctx: Context) -> Any:
    """A lumped-mass MDOF model whose element ``e`` joins DOF ``from_dofs[e]`` to DOF
    ``to_dofs[e]`` (1-based; 0 is the ground), with its law; the experimental device beside
    element ``device_element`` (1-based), deformed as it is."""
    from hybridlab.structures.nonlinear import nonlinear_mdof

    n = len(v["masses"])
    count = len(v["from_dofs"])
    if len(v["to_dofs"]) != count:
        raise ConfigError(
            "structure.to_dofs", list(v["to_dofs"]), f"{count} DOFs (one an element)"
        )
    for key, low in (("from_dofs", 1), ("to_dofs", 0)):
        for dof in v[key]:
            if not low <= dof <= n:
                raise ConfigError(f"structure.{key}", dof, f"a DOF from {low} to {n}")
    pairs = [(int(i) - 1, int(j) - 1) for i, j in zip(v["from_dofs"], v["to_dofs"], strict=True)]
    if any(i == j for i, j in pairs):
        raise ConfigError("structure.to_dofs", list(v["to_dofs"]), "DOFs other than from_dofs")
    if not 1 <= v["device_element"] <= count:
        raise ConfigError("structure.device_element", v["device_element"], f"1 to {count}")
    structure = nonlinear_mdof(
        v["masses"], pairs, _laws(v, count, "element"), v["damping_ratio"], v["damping"],
        [v["device_element"] - 1], {key: v[key] for key in _OPTIONS},
    )  # fmt: skip
    ctx.attributes["damping"] = structure.damping_note
    return structure


@part("structure", "opensees", {"script": Field("path")})
def _opensees(v: dict[str, Any], ctx: Context) -> Any:
    from hybridlab.structures.opensees_model import OpenSeesScript

    return OpenSeesScript(v["script"])
