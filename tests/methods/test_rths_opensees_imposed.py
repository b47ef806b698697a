"""RTHS on an OpenSees model whose experimental DOF is displacement-imposed (the real
openseespy): hybridlab drives the DOF, reads the model's reaction and integrates the DOF's
own equation of motion by explicit Newmark (docs/opensees_in_the_loop.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from hybridlab.cli import main
from hybridlab.config import load_test
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Result
from hybridlab.errors import ConfigError
from hybridlab.structures.opensees_model import OpenSeesScript
from hybridlab.structures.rths_benchmark import reference_frame

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "rths_opensees_frame_imposed.toml"
FRAME_SCRIPT = ROOT / "examples" / "opensees" / "rths_benchmark_frame.py"
SPECIMEN = 1.19e6
"""The example's specimen stiffness (N/m)."""
TOLERANCE = 2.5e-4
"""NRMS of floors 1 and 3 against the exact response at 1024 Hz: the scheme's second-order
error is of the order of ``(ω₁ dt)²/12 = 5.3e-5`` for the frame's first mode (4.10 Hz with
the specimen); 7.7e-5 measured."""


def run(rate: int, seconds: float = 2.0) -> Result:
    """The example run virtually at ``rate`` (Hz) for ``seconds``."""
    dt = f"{1e3 / rate!r} ms"
    overrides = {"excitation": {"duration": f"{seconds} s"}, "run": {"dt": dt}}
    return run_virtual(load_test(EXAMPLE, overrides).method)


def exact(ag: np.ndarray, dt: float, specimen: float = SPECIMEN) -> np.ndarray:
    """Floor displacements (m) of the whole frame with the specimen's stiffness at floor 1,
    ``M ẍ + C ẋ + (K + k e₁e₁ᵀ) x = −M ι ẍ_g``, by scipy's ``lsim`` — exact for the ground
    acceleration linear between the samples, as OpenSees' ``Path`` series reads it."""
    frame = reference_frame(1)
    m_inv = np.linalg.inv(frame.mass)
    k = frame.stiffness.copy()
    k[0, 0] += specimen
    n = len(k)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ k, -m_inv @ frame.damping]])
    b = np.concatenate([np.zeros(n), -np.ones(n)])[:, None]
    t = np.arange(len(ag)) * dt
    _, y, _ = signal.lsim((a, b, np.eye(2 * n), np.zeros((2 * n, 1))), ag, t)
    return y[:, :n]


def nrms(x: np.ndarray, reference: np.ndarray) -> float:
    """``‖x − r‖₂ / ‖r‖₂`` over the run."""
    return float(np.sqrt(np.mean((x - reference) ** 2) / np.mean(reference**2)))


def node_partition(
    ag: np.ndarray, dt: float, top_force: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """The coupling written from its equations (Belytschko & Mullen 1978's node partition):
    floor 1 by explicit Newmark (γ = ½, β = 0) with the specimen's force ``k d``, floors
    2–3 by Newmark's average acceleration with floor 1 at its predicted displacement and
    velocity; ``top_force[i]`` (N), if given, held at floor 3 over the step to ``t_i``
    against its motion (its start acceleration jumps by ``−Δf/m₃``). Returns the floor
    displacements and floor 1's reaction and command."""
    frame = reference_frame(1)
    k, c, m = frame.stiffness, frame.damping, np.diag(frame.mass)
    inner = slice(1, 3)
    k_ii, c_ii, m_ii = k[inner, inner], c[inner, inner], np.diag(m[inner])
    solve = np.linalg.inv(m_ii + dt / 2 * c_ii + dt * dt / 4 * k_ii)
    x, v, a = np.zeros(3), np.zeros(3), np.zeros(3)
    n = len(ag)
    out = {"x": np.zeros((n, 3)), "reaction": np.zeros(n), "command": np.zeros(n)}
    held = np.zeros(n) if top_force is None else top_force
    for i in range(1, n):
        a[2] -= (held[i] - held[i - 1]) / m[2]
        d = x[0] + dt * v[0] + dt * dt / 2 * a[0]  # commanded at tick i − 1
        v_pred = v[0] + dt * a[0]
        x_guess = x[inner] + dt * v[inner] + dt * dt / 4 * a[inner]
        v_guess = v[inner] + dt / 2 * a[inner]
        load = -m[inner] * ag[i] - k[inner, 0] * d - c[inner, 0] * v_pred
        load[1] -= held[i]
        a_inner = solve @ (load - c_ii @ v_guess - k_ii @ x_guess)
        x[inner] = x_guess + dt * dt / 4 * a_inner
        v[inner] = v_guess + dt / 2 * a_inner
        a[inner] = a_inner
        reaction = k[0, 0] * d + k[0, inner] @ x[inner]
        reaction += c[0, 0] * v_pred + c[0, inner] @ v[inner] + m[0] * ag[i]
        accel = -(reaction + SPECIMEN * d) / m[0]
        x[0], v[0], a[0] = d, v[0] + dt / 2 * (a[0] + accel), accel
        out["x"][i] = x
        out["reaction"][i] = reaction
        out["command"][i] = x[0] + dt * v[0] + dt * dt / 2 * a[0]
    return out


def test_the_imposed_frame_converges_to_the_exact_response_at_second_order() -> None:
    errors = {}
    for rate in (1024, 2048):
        result = run(rate)
        ag = result.signals["ground_acceleration"][0]
        x = exact(ag, 1.0 / rate)
        for i in (1, 3):
            y = result.signals[f"floor_displacement_{i}"][0]
            errors[rate, i] = nrms(y, x[:, i - 1])
    assert np.abs(x[:, 2]).max() > 1e-3  # the frame moves by millimetres
    for i in (1, 3):
        assert errors[1024, i] <= TOLERANCE, errors
        assert 3.5 <= errors[1024, i] / errors[2048, i] <= 4.5, errors
    # the check can fail: a 1 % stiffer specimen moves floor 1 by far more than the tolerance
    ag = ag[::2]
    dt = 1.0 / 1024
    stiffer = exact(ag, dt, 1.01 * SPECIMEN)[:, 0]
    assert nrms(stiffer, exact(ag, dt)[:, 0]) > 10 * TOLERANCE


def test_the_imposed_frame_is_the_node_partition_of_its_equations() -> None:
    result = run(1024, seconds=1.0)
    ag = result.signals["ground_acceleration"][0]
    reference = node_partition(ag, 1.0 / 1024)
    for i in range(3):
        x, y = result.signals[f"floor_displacement_{i + 1}"][0], reference["x"][:, i]
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), i
    for name, key in (("model_reaction_1", "reaction"), ("displacement_command_1", "command")):
        x, y = result.signals[name][0], reference[key]
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), name


def test_the_reaction_of_a_single_dof_is_its_spring_damper_and_ground_load(
    tmp_path: Path,
) -> None:
    """One node of mass m on a spring k and a damper c to the ground, displacement-imposed
    (and a spare free node, without which OpenSees has no equation to solve):
    its reaction is ``k d + c ṽ + m ẍ_g`` (the elements' force less the ground motion's
    load ``−m ẍ_g``), and its acceleration ``−(R + f)/m``."""
    m, k, c, dt = 250.0, 4.0e5, 800.0, 1e-3
    script = tmp_path / "sdof.py"
    script.write_text(
        "import openseespy.opensees as ops\n"
        "ops.model('basic', '-ndm', 1, '-ndf', 1)\n"
        "ops.node(0, 0.0)\nops.fix(0, 1)\nops.node(1, 0.0)\n"
        f"ops.mass(1, {m})\n"
        "ops.node(2, 0.0)\nops.mass(2, 1.0)\n"  # a free DOF: OpenSees needs an equation
        f"ops.uniaxialMaterial('Elastic', 1, {k}, {c})\n"
        "ops.element('zeroLength', 1, 0, 1, '-mat', 1, '-dir', 1)\n"
        "ops.timeSeries('Path', 1, '-dt', dt, '-values', *ground_acceleration, 0.0)\n"
        "ops.pattern('UniformExcitation', 1, 1, '-accel', 1)\n"
        "ops.constraints('Transformation')\nops.numberer('Plain')\n"
        "ops.system('FullGeneral')\nops.algorithm('Linear')\n"
        "ops.integrator('Newmark', 0.5, 0.25)\nops.analysis('Transient')\n"
        "experimental_dofs = [(1, 1, 'displacement')]\n"
    )
    steps = 60
    ag = 2.0 * np.sin(np.arange(steps + 1) * 0.3)
    force = 3.0e3 * np.cos(np.arange(steps + 1) * 0.2)
    sub = OpenSeesScript(script).start(dt, ag)
    checked = 0
    for i in range(1, steps + 1):
        d, v_pred, _ = sub.device(0)
        sub.advance(force[i : i + 1])
        assert sub.ops.nodeDisp(1, 1) == d
        expected = k * d + c * v_pred + m * ag[i]
        assert sub.reaction[0] == pytest.approx(expected, rel=1e-12, abs=1e-9)
        assert sub.state[2, 0] == pytest.approx(-(expected + force[i]) / m, rel=1e-12)
        checked += abs(d) > 1e-6
    assert checked > steps // 2  # the DOF moved


def test_one_model_with_a_dof_in_each_mode_is_their_node_partition(tmp_path: Path) -> None:
    """Floor 1 displacement-imposed, floor 3 force-imposed, in one model."""
    dt, steps = 1.0 / 1024, 600
    ag = np.sin(np.arange(steps + 1) * 2 * np.pi * 2.5 * dt)
    top = 2.0e3 * np.sin(np.arange(steps + 1) * 2 * np.pi * 1.5 * dt)
    top[0] = 0.0
    text = FRAME_SCRIPT.read_text().replace(
        "experimental_dofs = [(1, 1)]", 'experimental_dofs = [(1, 1, "displacement"), (3, 1)]'
    )
    script = tmp_path / "mixed.py"
    script.write_text(text)
    sub = OpenSeesScript(script).start(dt, ag)
    x = np.zeros((steps + 1, 3))
    for i in range(1, steps + 1):
        d, _, _ = sub.device(0)
        sub.advance(np.array([SPECIMEN * d, top[i]]))
        x[i] = sub.response_state()[0]
    reference = node_partition(ag, dt, top_force=top)["x"]
    assert np.abs(reference[:, 2]).max() > 1e-4
    assert np.abs(x - reference).max() <= 1e-9 * np.abs(reference).max()


def script_with(tmp_path: Path, dofs: str, constraints: str = "Transformation") -> Path:
    """The example frame's script with ``experimental_dofs = dofs`` and its constraints."""
    text = FRAME_SCRIPT.read_text()
    text = text.replace("experimental_dofs = [(1, 1)]", f"experimental_dofs = {dofs}")
    text = text.replace('ops.constraints("Transformation")', f'ops.constraints("{constraints}")')
    script = tmp_path / "model.py"
    script.write_text(text)
    path = tmp_path / "t.toml"
    source = EXAMPLE.read_text().replace("opensees/rths_benchmark_frame_imposed.py", str(script))
    path.write_text(source)
    return path


@pytest.mark.parametrize(
    ("dofs", "constraints", "message"),
    [
        ('[(9, 1, "displacement")]', "Transformation", "nodes of the model"),
        ('[(1, 2, "displacement")]', "Transformation", "a DOF of node 1, 1 to 1"),
        ('[(1, 1, "displacement"), (1, 1, "force")]', "Transformation", "each .node, dof. once"),
        ('[(1, 1, "velocity")]', "Transformation", 'mode "force" or "displacement"'),
        ('[(1, 1, "displacement")]', "Plain", "constraints..Transformation"),
        ('[(1, 1, "displacement")]', "Lagrange", "leaves its velocity as set"),
    ],
)
def test_a_bad_choice_of_experimental_dofs_is_refused(
    tmp_path: Path, dofs: str, constraints: str, message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        load_test(script_with(tmp_path, dofs, constraints), {"excitation": {"duration": "1 s"}})


def test_a_coupling_delay_with_an_imposed_dof_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = script_with(tmp_path, '[(1, 1, "displacement")]')
    path.write_text(path.read_text().replace("[lab]", "[partition]\ncoupling_delay = 1\n\n[lab]"))
    assert main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coupling_delay" in err[0] and "displacement-imposed" in err[0]


def test_the_real_time_run_steps_the_same_imposed_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rt.h5"
    argv = ["run", str(EXAMPLE), "--realtime", "--duration", "0.25 s", "--allow-overruns"]
    assert main([*argv, "-o", str(out), "--quiet"]) == 0
    assert "timing verdict:" in capsys.readouterr().out
    paced = Result.load(out)
    virtual = run_virtual(load_test(EXAMPLE, {"run": {"duration": "0.25 s"}}).method)
    assert paced.n_steps == virtual.n_steps > 200
    for name in ("floor_displacement_3", "specimen_force", "model_reaction_1"):
        np.testing.assert_array_equal(paced.signals[name], virtual.signals[name])
