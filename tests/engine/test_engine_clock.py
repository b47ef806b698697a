"""One clock: every part is discretised at ``[run] dt``, and a part at another is refused.

The discretisations are checked against scipy and the closed forms of the schemes at the
changed time step — RK4's fourth-order Taylor polynomial of ``hA``, ``expm(hA)`` of the
exact integrator and its zero-order-hold input map, the shaker's and the lead's
zero-order-hold and Tustin maps from ``scipy.signal``, the band-pass's −3 dB edges of
000 Eq. (4.10) — never against the code's earlier output.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hybridlab.config import load_test, prepare
from hybridlab.control.compensation import BENCHMARK_LEAD
from hybridlab.engine.clock import check_clock, clocked_parts
from hybridlab.engine.loop import prepare_run
from hybridlab.parts import PLUGINS_VARIABLE, PartError
from hybridlab.plants.ifdl import R

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _state_matrix(structure) -> np.ndarray:
    """``A = [[0, I], [−M⁻¹K, −M⁻¹C]]`` of ``M ẍ + C ẋ + K x = …`` (state ``[x, ẋ]``)."""
    n = structure.n_dof
    m_inv = np.linalg.inv(structure.mass)
    return np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-m_inv @ structure.stiffness, -m_inv @ structure.damping],
        ]
    )


def _every_part_at(method, dt: float) -> None:
    parts = clocked_parts(method)
    assert parts, "the method holds no clocked part"
    assert all(p.dt == pytest.approx(dt, rel=1e-12) for p in parts), parts


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_ifdl_lab_parts_follow_run_dt(dt: float) -> None:
    """IFDL with the servo shaker and its PID + band-pass compensator (000 Fig. 4.20)."""
    test = load_test(EXAMPLES / "ifdl_sdof_sine_lab.toml", {"run": {"dt": f"{dt * 1e3} ms"}})
    method = test.method
    _every_part_at(method, dt)
    member = method.members[0]

    # the numerical substructure: RK4 of ż = A z is z ← (Σ_{k≤4} (hA)^k / k!) z exactly
    integrator = member.numerical.integrators[0]
    ha = dt * _state_matrix(integrator.structure)
    taylor = sum(np.linalg.matrix_power(ha, k) / math.factorial(k) for k in range(5))
    np.testing.assert_allclose(integrator.maps.phi, taylor, rtol=1e-13, atol=1e-15)

    # the shaker: the ZOH transfer function of Eq. (4.7) at dt (any realisation)
    shaker = member.side.plant.shaker
    num, den = scipy.signal.ss2tf(shaker.A, shaker.B[:, None], shaker.C[None, :], [[shaker.D]])
    ref_num, ref_den, _ = scipy.signal.cont2discrete((shaker.num, shaker.den), dt, "zoh")
    np.testing.assert_allclose(den, ref_den, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(num[0], shaker.output_scale * ref_num[0], rtol=1e-9, atol=1e-12)

    # the rig's own sub-stepping reads dt from its row
    assert member.side.plant.parameters(1)[0, R.dt] == dt

    # the band-pass of 000 Eq. (4.10): −3 dB at 0.2 Hz and 40 Hz at fs = 1/dt
    compensator = member.compensator
    for band in (compensator.pre, compensator.post):
        _, h = scipy.signal.sosfreqz(band.sos, worN=[0.2, 40.0], fs=1.0 / dt)
        np.testing.assert_allclose(band.gain * np.abs(h), 10 ** (-3 / 20), rtol=1e-6)

    # the PID: trapezoid integral and backward difference, C(z) at z = e^{jωdt}
    pid = compensator.pid
    f = np.array([0.5, 5.0, 50.0])
    z = np.exp(2j * np.pi * f * dt)
    kp, ki, kd = (float(np.ravel(g)[0]) for g in (pid.kp, pid.ki, pid.kd))
    closed = kp + ki * dt / 2 * (z + 1) / (z - 1) + kd * (z - 1) / (z * dt)
    np.testing.assert_allclose(np.ravel(pid.frequency_response(f)), closed, rtol=1e-12)

    # the excitation: 5 gal at 1 Hz sampled at k dt for 10 s
    ag = np.ravel(method.excitation)
    assert ag.size == round(10.0 / dt) + 1
    k = np.arange(ag.size)
    np.testing.assert_allclose(ag, 0.05 * np.sin(2 * np.pi * 1.0 * k * dt), atol=1e-12)


def _benchmark_case1(dt: float) -> dict:
    """Case 1 of the RTHS benchmark with a sine in place of the record, at ``dt``."""
    config = tomllib.loads((EXAMPLES / "rths_benchmark_case1.toml").read_text())
    config["run"]["dt"] = f"{dt} s"
    config["excitation"] = {
        "type": "sine",
        "amplitude": "0.5 m/s^2",
        "frequency": "2 Hz",
        "duration": "0.5 s",
    }
    return config


@pytest.mark.parametrize("dt", [1 / 4096, 1 / 2048])
def test_rths_benchmark_parts_follow_run_dt(dt: float) -> None:
    """RTHS benchmark case 1: exact FOH structure, servo-hydraulic plant, lead + PI."""
    method = prepare(_benchmark_case1(dt), EXAMPLES).method
    _every_part_at(method, dt)
    member = method.members[0]

    # the exact integrator: Φ = e^{hA}; its input maps add up to the ZOH map ∫₀ʰ e^{As} ds b
    for numerical in (member.numerical, member.reference):
        integrator = numerical.integrators[0]
        a = _state_matrix(integrator.structure)
        np.testing.assert_allclose(
            integrator.maps.phi, scipy.linalg.expm(dt * a), rtol=1e-10, atol=1e-12
        )
        b_ground = np.concatenate(
            [np.zeros(integrator.structure.n_dof), -integrator.structure.influence]
        )
        _, bd, *_ = scipy.signal.cont2discrete(
            (a, b_ground[:, None], np.eye(a.shape[0]), np.zeros((a.shape[0], 1))), dt, "zoh"
        )
        np.testing.assert_allclose(
            integrator.maps.g0 + integrator.maps.g1, bd[:, 0], rtol=1e-9, atol=1e-15
        )

    # the plant: its RK4 sub-steps of dt / substeps read dt and substeps from its row
    plant = member.side.plant
    assert plant.parameters(1)[0, 0] == dt
    assert plant.parameters(1)[0, 1] == plant.substeps

    # the benchmark's lead G_T(s) = (A s + B)/(s + C) by Tustin at dt: (b0, b1, a1)
    big_a, big_b, big_c = BENCHMARK_LEAD
    b, a = scipy.signal.bilinear([big_a, big_b], [1.0, big_c], fs=1.0 / dt)
    np.testing.assert_allclose(
        member.compensator.row()[-3:], [b[0] / a[0], b[1] / a[0], a[1] / a[0]], rtol=1e-12
    )


def test_a_part_at_another_dt_is_refused_naming_it() -> None:
    """A run assembled from a method at 1 ms and a lab at 2 ms does not start."""
    method = load_test(EXAMPLES / "ifdl_sdof_sine_lab.toml").method
    other = load_test(EXAMPLES / "ifdl_sdof_sine_lab.toml", {"run": {"dt": "2 ms"}}).method
    method.members[0].side = other.members[0].side
    method.side = method.members[0].side
    with pytest.raises(PartError) as err:
        prepare_run(method)
    message = str(err.value)
    assert "method.side.plant (IFDLRig) holds dt = 0.002 s" in message
    assert "method.side.plant.shaker (VelocityModeShaker) holds dt = 0.002 s" in message
    assert "the method's dt = 0.001 s" in message
    assert "compensator" not in message  # the compensator is at the method's 1 ms


def test_the_check_names_the_member_and_reaches_parts_outside_the_package() -> None:
    """A member's part declared in any module outside the installed packages is checked;
    numpy arrays and the like are not parts; an equal dt up to rounding passes."""

    class Filter:
        def __init__(self, dt: float) -> None:
            self.dt = dt
            self.coefficients = np.array([dt, 2 * dt])

    class Method:
        def __init__(self, parts: list) -> None:
            self.dt = 1e-3
            self.members = parts

    @dataclass(slots=True)
    class SlottedLag:
        dt: float

    check_clock(Method([{"filter": Filter(1e-3 * (1 + 1e-15))}, SlottedLag(1e-3)]), 1e-3)
    with pytest.raises(PartError, match=r"method\.members\[0\] \(SlottedLag\) holds dt = 0\.002"):
        check_clock(Method([SlottedLag(2e-3)]), 1e-3)
    with pytest.raises(PartError, match=r"method\.members\[1\]\['filter'\] \(Filter\) holds "
                       r"dt = 0\.0005 s, but run\.dt = 0\.001 s"):  # fmt: skip
        check_clock(Method([{"filter": Filter(1e-3)}, {"filter": Filter(5e-4)}]), 1e-3)


@pytest.mark.slow
def test_a_plugin_part_at_its_own_dt_stops_hybridlab_run(tmp_path: Path) -> None:
    """``hybridlab run`` of a test whose specimen (declared in ``HYBRIDLAB_PARTS``) was built
    at 2 ms under ``run.dt = 1 ms``: exit 2, one line naming the part and both steps."""
    (tmp_path / "lagged.toml").write_text(
        """
[run]
method = "rths"
dt = "1 ms"
[structure]
type = "sdof"
mass = "10 t"
frequency = "2 Hz"
damping_ratio = "2 %"
[excitation]
type = "sine"
amplitude = "100 gal"
frequency = "2 Hz"
duration = "1 s"
[specimen]
type = "lagged_damper"
damping = "5 kN*s/m"
time_constant = "10 ms"
[lab]
type = "actuator"
"""
    )
    env = {
        **os.environ,
        PLUGINS_VARIABLE: str(Path(__file__).parent / "parts" / "lagged_damper.py"),
    }
    run = subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", "run", str(tmp_path / "lagged.toml"), "-o",
         str(tmp_path / "lagged.h5")],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    line = "side.specimen (LaggedDamper) holds dt = 0.002 s, but run.dt = 0.001 s"
    assert line in run.stderr and run.stderr.count("\n") == 1, run.stderr
    assert not (tmp_path / "lagged.h5").exists()
