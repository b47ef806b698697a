"""Every physical side implements :class:`hybridlab.contracts.PhysicalSide`.

Checked twice: by mypy (this file is in ``[tool.mypy] files``: the assignments of the
classes to ``type[PhysicalSide]`` below fail the type check when a class lacks a member or
has one of another type), and here at run time, member by member, against the protocol's
own signatures — so that a side whose method takes its arguments in another order, under
other names or with other defaults fails a test too.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
import pytest

from hybridlab.contracts import Channel, LinkedPhysicalSide, PhysicalSide, linked
from hybridlab.net.multi_site import MultiSite
from hybridlab.net.openfresco import OpenFrescoTarget
from hybridlab.net.remote import RemoteLab
from hybridlab.net.udp_frames import UdpFramesLab
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab

IN_PROCESS: tuple[type[PhysicalSide], ...] = (VirtualLab,)
ACROSS_A_LINK: tuple[type[LinkedPhysicalSide], ...] = (
    RemoteLab,
    UdpFramesLab,
    OpenFrescoTarget,
    MultiSite,
)


def protocol_members(protocol: type) -> dict[str, Any]:
    """The protocol's members, its bases' included: name → the protocol's definition
    (a function, a property, or ``None`` for an annotated attribute)."""
    members: dict[str, Any] = {}
    for cls in reversed(protocol.__mro__):
        if not getattr(cls, "_is_protocol", False) or cls.__module__ == "typing":
            continue
        for name in inspect.get_annotations(cls):
            members.setdefault(name, None)
        for name, value in cls.__dict__.items():
            if not name.startswith("_") and (callable(value) or isinstance(value, property)):
                members[name] = value
    return members


def mismatches(cls: type, protocol: type) -> list[str]:
    """What ``cls`` lacks or declares otherwise than ``protocol``; empty when it conforms.

    A method must take the protocol's parameters first, in its order, with its names,
    kinds and defaults; it may take more only with defaults. A property of the protocol
    may be a property or a class attribute of ``cls`` (an instance attribute is checked
    on an instance, :func:`test_the_sides_built_have_every_attribute`)."""
    wrong = []
    for name, declared in protocol_members(protocol).items():
        if declared is None or isinstance(declared, property):
            continue
        own = getattr(cls, name, None)
        if not callable(own):
            wrong.append(f"{cls.__name__}.{name}: missing")
            continue
        want = list(inspect.signature(declared).parameters.values())
        have = list(inspect.signature(own).parameters.values())
        for i, p in enumerate(want):
            q = have[i] if i < len(have) else None
            if q is None or (q.name, q.kind, q.default) != (p.name, p.kind, p.default):
                wrong.append(f"{cls.__name__}.{name}: parameter {i} is {q}, expected {p}")
        for q in have[len(want) :]:
            if q.default is inspect.Parameter.empty and q.kind not in (
                inspect.Parameter.VAR_POSITIONAL,
                inspect.Parameter.VAR_KEYWORD,
            ):
                wrong.append(f"{cls.__name__}.{name}: extra parameter {q} without a default")
    return wrong


@pytest.mark.parametrize("cls", IN_PROCESS, ids=lambda c: c.__name__)
def test_an_in_process_side_conforms(cls: type) -> None:
    assert mismatches(cls, PhysicalSide) == []
    assert cls.remote is False  # type: ignore[attr-defined]


@pytest.mark.parametrize("cls", ACROSS_A_LINK, ids=lambda c: c.__name__)
def test_a_side_across_a_link_conforms(cls: type) -> None:
    assert mismatches(cls, LinkedPhysicalSide) == []
    assert cls.remote is True  # type: ignore[attr-defined]


def test_the_check_names_what_a_side_gets_wrong() -> None:
    class Reordered(VirtualLab):
        def events(self, n_ticks: int, state: np.ndarray) -> list:  # type: ignore[override]
            return []

        def limits(self, given: dict[str, float], strict: bool) -> list:  # type: ignore[override]
            return []

    wrong = mismatches(Reordered, PhysicalSide)
    assert [w.split(":")[0] for w in wrong] == [
        "Reordered.limits",
        "Reordered.events",
        "Reordered.events",
    ]
    assert "without a default" in wrong[0]
    # a side in process is not one across a link: it has no session to open
    assert "VirtualLab.open: missing" in mismatches(VirtualLab, LinkedPhysicalSide)


def test_the_sides_built_have_every_attribute() -> None:
    lab = VirtualLab(IdealActuator(1e-3))
    remote = RemoteLab(lab, "127.0.0.1", 1, 1e-3, 0.5, 3)
    for side, protocol in ((lab, PhysicalSide), (remote, LinkedPhysicalSide)):
        for name in protocol_members(protocol):
            assert hasattr(side, name), f"{type(side).__name__} has no {name}"
        for name in ("command_channels", "measurement_channels", "truth_channels", "sensed"):
            channels = getattr(side, name)
            assert isinstance(channels, tuple)
            assert all(isinstance(c, Channel) for c in channels)
        p, size = side.compiled(2)
        assert p.shape[0] == 2 and size >= 0
    assert not linked(lab) and linked(remote)
    assert remote.truth_channels == lab.truth_channels
    assert remote.with_specimen(None) is remote
