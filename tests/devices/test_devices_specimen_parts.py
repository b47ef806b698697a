"""Specimens declare themselves: the generated dispatch reaches each declared kind's own
kernel, every TOML type builds a declared kind, and an undeclared or late kind fails when
the run is assembled, naming it (``docs/engine.md``, "Adding a part")."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from hybridlab.devices.specimen import SPECIMENS, specimen_commit, specimen_force
from hybridlab.devices.specimen_kind import specimen
from hybridlab.engine.result import Result
from hybridlab.parts import NONE, PLUGINS_VARIABLE, PartError
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.registry import PARTS, Context

FIXTURE = Path(__file__).parent / "parts" / "cubic_spring.py"
RNG = np.random.default_rng(18)
WIDEST = max(k.parameter_size for k in SPECIMENS.kinds.values())
DEEPEST = max(k.state_size for k in SPECIMENS.kinds.values())


def _inputs() -> tuple[np.ndarray, np.ndarray, float, float, float]:
    """One parameter row and state wide enough for every kind, and ``(x, v, current)``."""
    p = RNG.uniform(0.5, 2.0, WIDEST)
    s = RNG.uniform(0.5, 2.0, DEEPEST)
    s[2] = 1.0  # the wake oscillator's "started" flag: its force reads q from s[0]
    return p, s, 0.013, -0.21, 1.7


def test_dispatch_reaches_each_declared_kinds_own_kernel() -> None:
    """For every declared kind the dispatch returns exactly what that kind's own force
    kernel returns, and commits the state exactly as its own commit kernel; the kernels'
    forces at one input are pairwise different, so no branch can stand in for another."""
    for _ in range(3):
        p, s, x, v, current = _inputs()
        own = {}
        for name, kind in SPECIMENS.kinds.items():
            code = SPECIMENS.code(name)
            own[name] = kind.kernels["force"](p, s.copy(), x, v, current)
            assert specimen_force(code, p, s.copy(), x, v, current) == own[name], name
            mine, theirs = s.copy(), s.copy()
            specimen_commit(code, p, mine, x, v, current, 1e-3)
            if "commit" in kind.kernels:
                kind.kernels["commit"](p, theirs, x, v, current, 1e-3)
                assert not np.array_equal(theirs, s), f"{name}: its commit changed nothing"
            np.testing.assert_array_equal(mine, theirs, err_msg=name)
        values = list(own.values())
        assert len(set(values)) == len(values), own
        assert specimen_force(NONE, p, s, x, v, current) == 0.0


def test_kind_codes_and_sizes_come_from_the_declarations() -> None:
    """Codes are the declared names in sorted order, one per kind; the packed row has the
    declared fields, each with a unit."""
    assert list(SPECIMENS.codes) == sorted(SPECIMENS.kinds)
    assert sorted(SPECIMENS.codes.values()) == list(range(len(SPECIMENS.kinds)))
    for name, kind in SPECIMENS.kinds.items():
        assert SPECIMENS.state_size(SPECIMENS.code(name)) == kind.state_size
        assert all(f.unit for f in kind.parameters), name


REQUIRED = {
    "viscous": {"damping": "2 kN*s/m"},
    "linear_spring": {"stiffness": "1 MN/m"},
    "kelvin_voigt": {"stiffness": "1 MN/m", "damping": "1 kN*s/m"},
    "taylor_damper": {"c": "1 kN*s/m"},
    "shock_absorber": {"c_positive": "1 kN*s/m", "c_negative": "3 kN*s/m"},
    "coulomb_friction": {"force": "100 N"},
    "bouc_wen": {"stiffness": "1 MN/m", "yield_displacement": "2 mm"},
    "bilinear": {"stiffness": "1 MN/m", "yield_displacement": "2 mm"},
}
"""The required keys of the TOML types that have any (the test's own values)."""


@pytest.mark.parametrize("name", sorted(PARTS["specimen"]))
def test_every_toml_type_builds_its_declared_kind(name: str) -> None:
    """Each ``[specimen] type`` builds a model of the declared kind of that name, whose lab
    packs its declared parameter row and state."""
    ctx = Context({"specimen": {"type": name, **REQUIRED.get(name, {})}}, Path("."), dt=1e-3)
    model = ctx.build("specimen")
    kind = SPECIMENS.of(model)
    assert kind.name == name
    lab = VirtualLab(IdealActuator(1e-3), model)
    plain = VirtualLab(IdealActuator(1e-3))
    p, state = lab.compiled(2)
    assert state - plain.compiled(2)[1] == kind.state_size
    assert p.shape[1] - plain.compiled(2)[0].shape[1] == kind.parameter_size - 1


class Undeclared:
    """A model that never declared itself a specimen."""

    def __init__(self, stiffness: float) -> None:
        self.stiffness = stiffness


def test_an_undeclared_model_fails_when_the_lab_is_assembled() -> None:
    lab = VirtualLab(IdealActuator(1e-3), Undeclared(1e6))
    with pytest.raises(PartError, match=r"^Undeclared is not a declared specimen part"):
        lab.compiled(1)


@njit(cache=True)
def late_force(p: np.ndarray, s: np.ndarray, x: float, v: float, current: float) -> float:
    return p[0] * x


def test_a_kind_declared_after_the_dispatch_fails_naming_it() -> None:
    """The compiled callers of the dispatch could not reach a kind declared now."""
    declare = specimen("late_spring", (("stiffness", "N/m"),), force=late_force)
    with pytest.raises(PartError, match=r"specimen 'late_spring' \(Late\) is declared after"):
        declare(type("Late", (), {}))
    assert "late_spring" not in SPECIMENS.kinds


def test_a_declaration_without_a_force_kernel_is_refused() -> None:
    with pytest.raises(PartError, match=r"specimen 'broken': declares no 'force' kernel"):
        specimen("broken", (("stiffness", "N/m"),), commit=late_force)


@pytest.mark.slow
def test_a_specimen_added_in_one_file_runs_from_toml(tmp_path: Path) -> None:
    """The fixture's cubic spring, named in HYBRIDLAB_PARTS, in an RTHS test on an ideal
    actuator: the recorded force is ``k x + k₃ x³`` of the recorded stroke."""
    k, k3 = 2.0e5, 4.0e9
    (tmp_path / "cubic.toml").write_text(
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
type = "cubic_spring"
stiffness = "{k} N/m"
cubic_stiffness = {k3}
[lab]
type = "actuator"
"""
    )
    env = {**os.environ, PLUGINS_VARIABLE: str(FIXTURE)}
    out = tmp_path / "cubic.h5"
    run = subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", "run", str(tmp_path / "cubic.toml"), "-o",
         str(out)],
        capture_output=True, text=True, env=env, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    signals = Result.load(out).signals
    x, f = signals["actuator_displacement"][0], signals["specimen_force"][0]
    assert np.abs(x).max() > 5e-3  # the cubic term is ≥ 10 % of the force at the peak
    np.testing.assert_allclose(f, k * x + k3 * x**3, rtol=1e-12, atol=1e-9)


def test_a_missing_plugin_file_is_one_line_naming_it(tmp_path: Path) -> None:
    example = Path(__file__).parents[2] / "examples" / "ifdl_sdof_sine.toml"
    env = {**os.environ, PLUGINS_VARIABLE: "/nonexistent/parts.py"}
    run = subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", "run", str(example), "-o",
         str(tmp_path / "x.h5")],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    assert "HYBRIDLAB_PARTS: no file '/nonexistent/parts.py'" in run.stderr


def test_the_worked_example_in_the_docs_is_the_fixture() -> None:
    """``docs/engine.md`` "Adding a part" shows the fixture file in full, as it is."""
    page = (Path(__file__).parents[2] / "docs" / "engine.md").read_text()
    shown = page.split("## Adding a part", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert shown == FIXTURE.read_text()
