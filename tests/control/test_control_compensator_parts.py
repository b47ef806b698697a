"""Compensators declare themselves: the generated dispatch reaches each declared kind's
own kernel, every TOML type builds a declared kind, and an undeclared or late kind fails
when the test is assembled, naming it (``docs/engine.md``, "Adding a part")."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from hybridlab.config import load_test
from hybridlab.control.compensation import (
    COMPENSATORS,
    PhaseLead,
    compensator_feedforward,
    compensator_record,
    compensator_step,
)
from hybridlab.control.compensator_kind import C_FORM, S_FORM, C, Compensator, S, compensator
from hybridlab.engine.result import Result
from hybridlab.parts import PLUGINS_VARIABLE, PartError
from hybridlab.registry import PARTS, Context

FIXTURE = Path(__file__).parent / "parts" / "difference_lead.py"
DT = 1e-3
RNG = np.random.default_rng(18)


def _inputs() -> tuple[np.ndarray, np.ndarray, float, float, float, float]:
    """One parameter row and state wide enough for every kind, and ``(d, v, a, x_m)``.

    The first two fields are 2 (an rls fit of two weights behind a 2nd-order filter; an
    extrapolation of order 2 over 2 samples), so that every kernel reads a valid row."""
    p = RNG.uniform(0.5, 2.0, C_FORM + 64)
    p[C_FORM], p[C_FORM + 1] = 2.0, 2.0
    s = RNG.uniform(0.5, 2.0, S_FORM + 64)
    return p, s, 0.013, -0.21, 1.7, 0.011


def test_dispatch_reaches_each_declared_kinds_own_kernel() -> None:
    """For every declared kind the dispatch returns exactly what that kind's own
    feed-forward kernel returns and leaves the state as that kernel does, and records the
    output as its own record kernel (or not at all); the kernels' outputs at one input are
    pairwise different, so no branch can stand in for another."""
    for tick in (0.0, 5000.0):  # the adaptive form's start, and after its warm-up
        p, s, d, v, a, xm = _inputs()
        s[S.tick] = tick
        own = {}
        for name, kind in COMPENSATORS.kinds.items():
            code = COMPENSATORS.code(name)
            mine, theirs = s.copy(), s.copy()
            own[name] = kind.kernels["feedforward"](p, theirs, d, v, a, xm)
            assert compensator_feedforward(code, p, mine, d, v, a, xm) == own[name], name
            np.testing.assert_array_equal(mine, theirs, err_msg=name)
            before = mine.copy()
            compensator_record(code, p, mine, 0.125)
            if "record" in kind.kernels:
                kind.kernels["record"](p, theirs, 0.125)
                assert not np.array_equal(mine, before), f"{name}: its record changed nothing"
            np.testing.assert_array_equal(mine, theirs, err_msg=name)
        values = list(own.values())
        assert len(set(values)) == len(values), own


def test_kind_codes_and_fields_come_from_the_declarations() -> None:
    assert list(COMPENSATORS.codes) == sorted(COMPENSATORS.kinds)
    assert sorted(COMPENSATORS.codes.values()) == list(range(len(COMPENSATORS.kinds)))
    for name, kind in COMPENSATORS.kinds.items():
        assert issubclass(kind.model, Compensator), name
        assert all(f.unit for f in kind.parameters), name


REQUIRED = {
    "phase_lead": {"lead_time": "20 ms", "alpha": 0.3},
    "extrapolation": {"delay": "10 ms", "order": 2},
    "inverse": {"delay": "10 ms"},
    "derivative_feedforward": {"delay": "10 ms"},
    "adaptive": {"delay": "10 ms"},
    "rls": {"actuator": 1},
    "none": {"converters": True},
}
"""The keys of the TOML types that need any (the test's own values)."""
KIND = {"benchmark": "phase_lead"}
"""The TOML types that build a kind of another name."""


@pytest.mark.parametrize("name", sorted(set(PARTS["compensator"]) - {"difference_lead"}))
def test_every_toml_type_builds_its_declared_kind(name: str) -> None:
    """Each ``[compensator] type`` builds a model of the declared kind of that name, whose
    row starts with the head and that kind's code, holds one value per declared field, and
    whose state is the head and the kind's own."""
    ctx = Context({"compensator": {"type": name, **REQUIRED.get(name, {})}}, Path("."), dt=DT)
    model = ctx.build("compensator")
    kind = COMPENSATORS.of(model)
    assert kind.name == KIND.get(name, name) == model.form
    row = model.row()
    assert row[C.kind] == COMPENSATORS.code(kind.name) and row[C.dt] == DT
    sizes = [f.size for f in kind.parameters]
    if all(isinstance(n, int) for n in sizes):
        assert row.size == C_FORM + sum(sizes)
    assert model.state_size == S_FORM + kind.state_of(model)
    s = np.zeros(model.state_size)
    assert np.isfinite(compensator_step(row, s, 1e-3, 0.0, 0.0, 0.0))


@dataclass
class Undeclared(Compensator):
    """A compensator class that never declared itself."""

    delay: float = 0.0


def _rths(tmp_path: Path, compensator: str, extra: str = "") -> Path:
    """An SDOF RTHS on an ideal actuator with ``[compensator] type = compensator``."""
    path = tmp_path / "test.toml"
    path.write_text(
        f"""
[run]
method = "rths"
dt = "1 ms"
duration = "2 s"
[structure]
type = "sdof"
mass = "10 t"
frequency = "2 Hz"
damping_ratio = "2 %"
[excitation]
type = "sine"
amplitude = "200 gal"
frequency = "2 Hz"
duration = "2 s"
[specimen]
type = "linear_spring"
stiffness = "2e5 N/m"
[lab]
type = "actuator"
[compensator]
type = "{compensator}"
{extra}
"""
    )
    return path


def test_an_undeclared_compensator_fails_when_the_test_is_assembled(tmp_path: Path) -> None:
    method = load_test(_rths(tmp_path, "inverse", 'delay = "5 ms"')).method.members[0]
    method.compensator = Undeclared(DT, delay=0.005)
    with pytest.raises(PartError, match=r"^Undeclared is not a declared compensator part"):
        method.compiled()


def test_a_subclass_of_a_declared_kind_is_not_that_kind() -> None:
    """A kind is its exact class: a subclass has not declared its own kernel."""

    @dataclass
    class Tweaked(PhaseLead):
        pass

    with pytest.raises(PartError, match=r"^Tweaked is not a declared compensator part"):
        Tweaked(DT).row()


@njit(cache=True)
def late_feedforward(
    p: np.ndarray, s: np.ndarray, d: float, v: float, a: float, xm: float
) -> float:  # fmt: skip
    return d


def test_a_kind_declared_after_the_dispatch_fails_naming_it() -> None:
    declare = compensator("late_lead", (("advance", "1"),), feedforward=late_feedforward)
    with pytest.raises(PartError, match=r"compensator 'late_lead' \(Late\) is declared after"):
        declare(type("Late", (Compensator,), {}))
    assert "late_lead" not in COMPENSATORS.kinds


def test_only_a_compensator_class_can_be_a_kind() -> None:
    declare = compensator("plain", (), feedforward=late_feedforward)
    with pytest.raises(PartError, match=r"compensator 'plain': Plain is not a Compensator"):
        declare(type("Plain", (), {}))


@pytest.mark.slow
def test_a_compensator_added_in_one_file_runs_from_toml(tmp_path: Path) -> None:
    """The fixture's difference lead, named in HYBRIDLAB_PARTS, in an RTHS test on an
    ideal actuator: every recorded command is ``(d_k + r (d_k − d_{k−1}))/gain`` of the
    recorded targets, ``r = τ/Δt``, and it leads the target."""
    tau, gain = 0.012, 1.25
    path = _rths(tmp_path, "difference_lead", f'delay = "{tau * 1e3} ms"\ngain = {gain}')
    out = tmp_path / "lead.h5"
    env = {**os.environ, PLUGINS_VARIABLE: str(FIXTURE)}
    run = subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", "run", str(path), "-o", str(out)],
        capture_output=True, text=True, env=env, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    signals = Result.load(out).signals
    d, u = signals["target_displacement_1"][0], signals["displacement_command_1"][0]
    previous = np.concatenate(([0.0], d[:-1]))
    expected = (d + tau / DT * (d - previous)) / gain
    assert np.abs(d).max() > 1e-3
    np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-15)
    assert np.abs(u - d / gain).max() > 0.05 * np.abs(d).max()  # the lead is there


def test_the_worked_example_in_the_docs_is_the_fixture() -> None:
    """``docs/engine.md`` "Compensators" shows the fixture file in full, as it is."""
    page = (Path(__file__).parents[2] / "docs" / "engine.md").read_text()
    shown = page.split("### Compensators", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert shown == FIXTURE.read_text()
