"""RTHS with an OpenSees model (the real openseespy) as the numerical substructure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError
from hybridlab.methods.rths_opensees import OpenSeesRTHS

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "rths_opensees_frame.toml"
SHORT = {"excitation": {"duration": "2 s"}}


def native_twin(tmp_path: Path) -> Path:
    """The example with the native benchmark frame integrated by Newmark's average
    acceleration, the integrator the example's script gives OpenSees."""
    text = EXAMPLE.read_text()
    text = text.replace('dt = "0.9765625 ms"', 'dt = "0.9765625 ms"\nintegrator = "newmark"')
    text = text.replace(
        'type = "opensees"\nscript = "opensees/rths_benchmark_frame.py"',
        'type = "rths_benchmark"\ncase = 1',
    )
    path = tmp_path / "native.toml"
    path.write_text(text)
    return path


def test_an_opensees_frame_equals_the_native_substructure(tmp_path: Path) -> None:
    opensees = load_test(EXAMPLE, SHORT).method
    assert isinstance(opensees.members[0], OpenSeesRTHS)
    native = load_test(native_twin(tmp_path), SHORT).method
    a, b = run_virtual(opensees), run_virtual(native)
    assert a.n_steps == b.n_steps == native.n_steps
    peak = np.abs(b.signals["floor_displacement_3"]).max()
    assert peak > 1e-3  # the frame moves by millimetres
    for name in (
        "floor_displacement_1",
        "floor_displacement_2",
        "floor_displacement_3",
        "floor_velocity_1",
        "specimen_force",
        "displacement_command_1",
    ):
        x, y = a.signals[name][0], b.signals[name][0]
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), name


def test_the_force_is_held_over_the_step(tmp_path: Path) -> None:
    """Without the acceleration's jump at each new force (OpenSees' own carried
    acceleration) the two part by far more than 1e-9: the check above can fail."""
    test = load_test(EXAMPLE, SHORT).method.members[0]
    test.open()
    sub = test.substructure
    ops = sub.ops
    x = []
    f = 1e3 * np.sin(np.arange(200) * 0.05)
    for k in range(1, 200):  # OpenSees stepped plainly: loads set, analyze(1, dt)
        ops.updateParameter(9_000_001, -f[k])
        ops.analyze(1, sub.dt)
        x.append(ops.nodeDisp(1, 1))
    test.open()
    y = []
    for k in range(1, 200):
        test.substructure.advance(f[k : k + 1])
        y.append(test.substructure.device(0)[0])
    assert np.abs(np.array(x) - np.array(y)).max() > 1e-4 * np.abs(y).max()


def test_the_real_time_run_steps_the_same_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--realtime`` paces the same ticks: its samples are the virtual run's, and it ends
    with the timing verdict (whether it kept real time is measured by
    ``benchmarks/opensees_in_loop.py``, not here)."""
    out = tmp_path / "rt.h5"
    argv = ["run", str(EXAMPLE), "--realtime", "--duration", "0.5 s", "--allow-overruns"]
    assert main([*argv, "-o", str(out), "--quiet"]) == 0
    assert "timing verdict:" in capsys.readouterr().out
    paced = Result.load(out)
    virtual = run_virtual(load_test(EXAMPLE, {"run": {"duration": "0.5 s"}}).method)
    assert paced.n_steps == virtual.n_steps > 400
    for name in ("floor_displacement_3", "specimen_force"):
        np.testing.assert_array_equal(paced.signals[name], virtual.signals[name])


def test_a_script_without_experimental_dofs_is_refused(tmp_path: Path) -> None:
    script = tmp_path / "model.py"
    script.write_text(
        (ROOT / "examples" / "opensees" / "rths_benchmark_frame.py")
        .read_text()
        .replace("experimental_dofs = [(1, 1)]", "")
    )
    path = tmp_path / "t.toml"
    path.write_text(EXAMPLE.read_text().replace("opensees/rths_benchmark_frame.py", str(script)))
    with pytest.raises(ConfigError, match="experimental_dofs"):
        load_test(path, SHORT)


def test_removing_the_specimen_from_a_script_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "t.toml"
    script = str(ROOT / "examples" / "opensees" / "rths_benchmark_frame.py")
    text = EXAMPLE.read_text().replace("opensees/rths_benchmark_frame.py", script)
    path.write_text(text.replace("[lab]", "[partition]\nremove_specimen = true\n\n[lab]"))
    with pytest.raises(ConfigError, match="remove_specimen"):
        load_test(path, SHORT)


def test_an_experimental_dof_without_a_nodal_mass_is_refused(tmp_path: Path) -> None:
    """The held force's jump needs the DOF's nodal mass (docs/opensees_in_the_loop.md)."""
    script = tmp_path / "model.py"
    script.write_text(
        (ROOT / "examples" / "opensees" / "rths_benchmark_frame.py")
        .read_text()
        .replace("ops.mass(i + 1, M[i, i])", "ops.mass(i + 1, M[i, i] if i else 0.0)")
    )
    path = tmp_path / "t.toml"
    path.write_text(EXAMPLE.read_text().replace("opensees/rths_benchmark_frame.py", str(script)))
    with pytest.raises(ConfigError, match="nodal mass"):
        load_test(path, SHORT)
