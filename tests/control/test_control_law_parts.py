"""Semi-active control laws declare themselves: the generated dispatch reaches each
declared kind's own kernel, every ``[control_law]`` type builds a declared kind, and an
undeclared kind fails when the test is assembled, naming it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import load_test
from hybridlab.control.law_kind import Q_FORM, STATE_SIZE, Q, SemiActiveLaw, law
from hybridlab.control.semi_active import LAWS, control_law_current, law_current, passive_current
from hybridlab.parts import PartError
from hybridlab.registry import PARTS, Context

DT = 1e-3
RNG = np.random.default_rng(18)
EXAMPLE = Path(__file__).parents[2] / "examples" / "pns_loading_test.toml"


def test_dispatch_reaches_each_declared_kinds_own_kernel() -> None:
    """For every declared kind the dispatch returns exactly what that kind's own kernel
    returns at one input and leaves the state as it does; the ``(current, desired force)``
    pairs are pairwise different, so no branch can stand in for another. The row is
    random past the head, the stroke and velocity positive (every law's desired force is
    then non-zero), the Bingham inverse, a large ``I_max``."""
    for _ in range(3):
        q = RNG.uniform(0.5, 2.0, Q_FORM + 16)
        q[Q.i_max], q[Q.inverse], q[Q.clipped], q[Q.driver_pole] = 50.0, 1.0, 0.0, 0.0
        s = RNG.uniform(0.5, 2.0, STATE_SIZE)
        own = {}
        for name, kind in LAWS.kinds.items():
            mine, theirs = s.copy(), s.copy()
            own[name] = kind.kernels["current"](q, theirs, 0, 0.01, 0.2, 1.5, 900.0)
            got = control_law_current(LAWS.code(name), q, mine, 0, 0.01, 0.2, 1.5, 900.0)
            assert got == own[name], name
            np.testing.assert_array_equal(mine, theirs, err_msg=name)
        values = list(own.values())
        assert len(set(values)) == len(values), own


REQUIRED = {
    "square": {"high": "2 A", "frequency": "1 Hz"},
    "pns": {"stiffness": "-20 kN/m", "damping": "3 kN*s/m"},
    "viscous": {"damping": "3 kN*s/m"},
    "skyhook": {"damping": "3 kN*s/m"},
    "lqr": {"alpha_d": 1e4, "alpha_v": 1e2, "alpha_a": 1.0, "r": 1e-8},
    "energy": {"coefficient": 30.0},
}
"""The required keys of the TOML types that have any (the test's own values)."""
KIND = {"viscous": "pns"}
"""The TOML types that build a kind of another name."""


@pytest.mark.parametrize("name", sorted(PARTS["control_law"]))
def test_every_toml_type_builds_its_declared_kind(name: str) -> None:
    """Each ``[control_law] type`` builds a model of the declared kind of that name, whose
    rows start with that kind's code, hold the head and the declared fields, and step."""
    ctx = Context({"control_law": {"type": name, **REQUIRED.get(name, {})}}, Path("."), dt=DT)
    model = ctx.build("control_law")
    kind = LAWS.of(model)
    assert kind.name == KIND.get(name, name) == model.kind
    rows = model.parameters(3)
    assert rows.shape == (3, Q_FORM + sum(int(f.size) for f in kind.parameters))
    assert np.all(rows[:, Q.law] == LAWS.code(kind.name)) and np.all(rows[:, Q.dt] == DT)
    assert all(f.unit for f in kind.parameters)
    current, _ = law_current(0, rows[0], np.zeros(STATE_SIZE), 0.01, 0.2, 0.5, 100.0)
    assert 0.0 <= current <= rows[0, Q.i_max]


@dataclass
class Undeclared(SemiActiveLaw):
    """A law class that never declared itself."""

    c_d: float = 0.0


def test_an_undeclared_law_fails_when_the_test_is_assembled() -> None:
    method = load_test(EXAMPLE).method.members[0]
    method.law = Undeclared(DT, c_d=1e3)
    with pytest.raises(PartError, match=r"^Undeclared is not a declared control_law part"):
        method.compiled()


def test_a_kind_declared_after_the_dispatch_fails_naming_it() -> None:
    declare = law("late_passive", (("current", "A"),), current=passive_current)
    with pytest.raises(PartError, match=r"control_law 'late_passive' \(Late\) is declared"):
        declare(type("Late", (SemiActiveLaw,), {}))
    assert "late_passive" not in LAWS.kinds
