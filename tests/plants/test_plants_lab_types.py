"""Where the ``[lab]`` types register: every builder in a config-types module of its family
— ``plants`` for the labs in this process, ``net`` for the sides across a link — and none
in a kernel module (docs/engine.md, "Layers")."""

from __future__ import annotations

import hybridlab.config  # noqa: F401  (imports every family: registers every type)
from hybridlab.registry import PARTS

LINKED = {"remote", "openfresco_target", "udp_frames", "multi_site"}
"""The sides across a link (:mod:`hybridlab.net`)."""


def builders() -> dict[str, str]:
    """The module of each ``[lab]`` type's builder, by type."""
    return {name: spec.build.__module__ for name, spec in PARTS["lab"].items()}


def test_every_lab_builder_lives_in_a_config_types_module_of_its_family() -> None:
    where = builders()
    assert {"ideal", "ifdl", "shake_table", "numerical", "eft_actuator"} <= set(where)
    for name, module in where.items():
        family, leaf = module.split(".")[1], module.rsplit(".", 1)[1]
        assert leaf.endswith("config_types"), f"[lab] type {name!r} is built in {module}"
        expected = "net" if name in LINKED else "plants"
        assert family == expected, f"[lab] type {name!r} registers in {module}"


def test_the_sides_across_a_link_register_in_net() -> None:
    net = {name for name, module in builders().items() if module == "hybridlab.net.config_types"}
    assert net == LINKED
