"""TOML types of the sides across a link: ``[lab] type = …`` (:mod:`hybridlab.net`).

- ``remote``: one of the labs of :mod:`hybridlab.plants.config_types` served by
  ``hybridlab lab serve`` in another process or on another machine
  (:mod:`hybridlab.net.remote`);
- ``openfresco_target``: one of these behind an OpenFresco predictor–corrector target
  (``ECSpeedgoat``/``ECxPCtarget``-style; :mod:`hybridlab.net.openfresco`).
- ``udp_frames``: a lab's own real-time controller exchanging raw UDP frames of a declared
  byte layout (:mod:`hybridlab.net.udp_frames`).
- ``multi_site``: several of these in one test, one table each under ``[lab.sides.NAME]``
  (an in-process side's own ``specimen`` table in it), in the order of the structure's
  devices (:mod:`hybridlab.net.multi_site`).

The side modules are imported by the builders, so that importing this module to register
the types opens no socket library.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from hybridlab.contracts import linked
from hybridlab.errors import ConfigError
from hybridlab.registry import Context, Field, part, read_ramp_time


@part(
    "lab",
    "remote",
    {
        "rig": Field("table"),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "deadline": Field("time", None),
        "max_lost": Field("int", 5),
        "secret_env": Field("str", ""),
        "secret_file": Field("str", ""),
    },
    pure=False,
)
def _remote(v: dict[str, Any], ctx: Context) -> Any:
    """A lab served by ``hybridlab lab serve`` (:mod:`hybridlab.net.remote`); ``rig`` is
    the served lab's own ``[lab]`` table; ``deadline`` defaults to ``run.dt``; the secret
    is read from the environment variable ``secret_env`` names, or from ``secret_file``
    (relative to the test file; readable by its owner only)."""
    from hybridlab.net.remote import RemoteLab, secret_from_env, secret_from_file

    if v["rig"].get("type") == "remote":
        raise ConfigError("lab.rig.type", "remote", "the type of the served lab")
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    deadline = ctx.dt if v["deadline"] is None else v["deadline"]
    if v["secret_env"] and v["secret_file"]:
        raise ConfigError("lab.secret_file", v["secret_file"], "no file when secret_env is set")
    secret: bytes | None
    if v["secret_file"]:
        path = Path(v["secret_file"]).expanduser()
        secret = secret_from_file(path if path.is_absolute() else ctx.base_dir / path)
    else:
        secret = secret_from_env(v["secret_env"])
    return RemoteLab(rig, v["host"], v["port"], ctx.dt, deadline, v["max_lost"], secret)


@part(
    "lab",
    "openfresco_target",
    {
        "rig": Field("table"),
        "output": Field("str", many=True),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "transport": Field("str", "tcp", choices=("tcp", "udp")),
        "deadline": Field("time", None),
        "max_lost": Field("int", 3),
        "relative_control": Field("str", (), many=True),
        "relative_daq": Field("str", (), many=True),
    },
    pure=False,
)
def _openfresco_target(v: dict[str, Any], ctx: Context) -> Any:
    """The FE side of an OpenFresco predictor–corrector target
    (:mod:`hybridlab.net.openfresco`); ``rig`` is the target's physical side (its
    commands are the trial control points), ``output`` names its channels in daq order;
    ``deadline`` (to reach each target) defaults to ten FE steps."""
    from hybridlab.net.openfresco import OpenFrescoTarget

    if v["rig"].get("type") in ("remote", "openfresco_target"):
        raise ConfigError("lab.rig.type", v["rig"].get("type"), "the type of the target's lab")
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    deadline = 10 * ctx.dt if v["deadline"] is None else v["deadline"]
    return OpenFrescoTarget(
        rig, list(v["output"]), v["host"], v["port"], v["transport"], deadline, v["max_lost"],
        ctx.dt, tuple(v["relative_control"]), tuple(v["relative_daq"]),
    )  # fmt: skip


@part(
    "lab",
    "udp_frames",
    {
        "rig": Field("table"),
        "layout": Field("str", ""),
        "frames": Field("table", {}),
        "host": Field("str", "127.0.0.1"),
        "port": Field("int"),
        "local_port": Field("int", 0),
        "deadline": Field("time", None),
        "on_lost": Field("str", "hold", choices=("hold", "trip")),
        "max_lost": Field("int", 5),
        "watchdog": Field("time", 0.05),
    },
    pure=False,
)
def _udp_frames(v: dict[str, Any], ctx: Context) -> Any:
    """A controller exchanging raw UDP frames (:mod:`hybridlab.net.udp_frames`); ``rig`` is
    the controlled rig's ``[lab]`` table; the frames are the file ``layout`` (relative to
    the test file, e.g. ``controllers/ifdl_shaker.toml``) or the inline table ``frames``
    (:mod:`hybridlab.net.layout`); ``deadline`` defaults to ``run.dt``."""
    from hybridlab.net.layout import read_layout
    from hybridlab.net.udp_frames import UdpFramesLab

    if v["rig"].get("type") in ("remote", "udp_frames"):
        raise ConfigError("lab.rig.type", v["rig"]["type"], "the type of the controlled rig")
    if bool(v["layout"]) == bool(v["frames"]):
        raise ConfigError("lab.layout", v["layout"] or "(missing)",
                          "either a layout file (layout = 'controllers/….toml') or an inline "
                          "[lab.frames] table")  # fmt: skip
    rig = dataclasses.replace(ctx, config={**ctx.config, "lab": v["rig"]}).build("lab")
    source = v["frames"] or v["layout"]
    layout = read_layout(source, rig.command_channels, rig.truth_channels, ctx.base_dir,
                         "lab.frames" if v["frames"] else "lab.layout")  # fmt: skip
    deadline = ctx.dt if v["deadline"] is None else v["deadline"]
    return UdpFramesLab(rig, layout, v["host"], v["port"], v["local_port"], ctx.dt, deadline,
                        v["on_lost"], v["max_lost"], v["watchdog"])  # fmt: skip


@part("lab", "multi_site", {"sides": Field("table")}, pure=False)
def _multi_site(v: dict[str, Any], ctx: Context) -> Any:
    """Several physical sides in one test (:mod:`hybridlab.net.multi_site`): each table of
    ``sides`` is a ``[lab]`` table of its own, with the ``specimen`` table of an
    in-process side."""
    from hybridlab.net.multi_site import MultiSite

    sides = {}
    for name, table in v["sides"].items():
        key = f"lab.sides.{name}"
        if not isinstance(table, dict):
            raise ConfigError(key, table, "a [lab] table of the side")
        if table.get("type") == "multi_site":
            raise ConfigError(f"{key}.type", "multi_site", "the type of one physical side")
        lab = {k: value for k, value in table.items() if k != "specimen"}
        side = dataclasses.replace(ctx, config={**ctx.config, "lab": lab}).build("lab")
        if "specimen" in table:
            own = dataclasses.replace(ctx, config={**ctx.config, "specimen": table["specimen"]})
            side = side.with_specimen(own.build("specimen"))
        elif not linked(side):
            raise ConfigError(f"{key}.specimen", "(missing)", "the specimen of an in-process side")
        sides[name] = side
    return MultiSite(sides, ctx.dt, read_ramp_time(ctx))
