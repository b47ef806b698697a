"""The 10-story example against openseespy on the same model.

OpenSees' model: ``ndm = 1`` nodes, a ``zeroLength`` element per story with ``Steel01``
(``F_y = k x_y``, ``E₀ = k``, ``b = a``: kinematic hardening, the bilinear law) or the
``BoucWen`` material (its ``z`` in metres: ``γ, β`` divided by ``x_yⁿ``), lumped masses,
Rayleigh damping on the initial stiffness through modes 1 and 2 (computed here from the
eigenvalues), ``UniformExcitation`` of the same samples. References: OpenSees'
``CentralDifference`` and ``KRAlphaExplicit`` at the example's dt where OpenSees has the
scheme and the material is exact per step (Steel01); otherwise (CR, and every scheme on
Bouc–Wen, whose OpenSees material takes one backward-Euler step of ``z`` per time step)
Newmark's average acceleration with Newton iterations to 1e-12 at dt/10.
"""

from __future__ import annotations

import ctypes
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from hybridlab.config import load_test
from hybridlab.devices.hysteretic import BoucWen
from hybridlab.integrators.nonlinear import NonlinearIntegrator

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FILES = {
    "bilinear": EXAMPLES / "nonlinear_shear_building_elcentro.toml",
    "bouc_wen": EXAMPLES / "nonlinear_shear_building_elcentro_bouc_wen.toml",
}
RHO = 0.9
BUNDLED = (
    "libquadmath.so.0",
    "libgfortran.so.4",
    "libgomp.so.1",
    "libblas.so.3",
    "liblapack.so.3",
)
"""The libraries openseespy's Linux wheel ships in ``openseespylinux/lib``, in load order."""


def opensees():  # type: ignore[no-untyped-def]
    """openseespy, its Linux wheel's bundled BLAS/LAPACK loaded first by path."""
    spec = importlib.util.find_spec("openseespylinux")
    if spec is not None and spec.submodule_search_locations:
        lib = Path(next(iter(spec.submodule_search_locations))) / "lib"
        for name in BUNDLED:
            if (lib / name).is_file():
                ctypes.CDLL(str(lib / name), mode=ctypes.RTLD_GLOBAL)
    import openseespy.opensees as ops

    return ops


def example(law: str):  # type: ignore[no-untyped-def]
    test = load_test(FILES[law]).method
    member = test.members[0] if hasattr(test, "members") else test
    return member.numerical.structure, member.excitation[0], member.dt


def opensees_run(structure, ag: np.ndarray, dt: float, scheme: str, refine: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Floor displacements (N + 1, n) of OpenSees' model at the example's samples."""
    ops = opensees()
    n = structure.n_dof
    m = np.diag(structure.mass)
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i in range(n):
        ops.node(i + 1, 0.0)
        ops.mass(i + 1, m[i])
    for e, law in enumerate(structure.laws):
        p = law.parameters()
        k, a, xy = p[0], p[1], p[2]
        if isinstance(law, BoucWen):
            amp, beta, gamma, power = p[3], p[4], p[5], p[6]
            ops.uniaxialMaterial(
                "BoucWen", e + 1, a, k, power, gamma / xy**power, beta / xy**power, amp,
                0.0, 0.0, 0.0,
            )  # fmt: skip
        else:
            ops.uniaxialMaterial("Steel01", e + 1, k * xy, k, a)
        ops.element("zeroLength", e + 1, e, e + 1, "-mat", e + 1, "-dir", 1, "-doRayleigh", 1)
    w = np.sqrt(scipy.linalg.eigh(structure.stiffness, structure.mass, eigvals_only=True)[:2])
    zeta = 0.02
    ops.rayleigh(2 * zeta * w[0] * w[1] / (w[0] + w[1]), 0.0, 2 * zeta / (w[0] + w[1]), 0.0)
    h = dt / refine
    t = np.arange(ag.size) * dt
    fine = np.interp(np.arange((ag.size - 1) * refine + 1) * h, t, ag)
    ops.timeSeries("Path", 1, "-dt", h, "-values", *fine.tolist())
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    if scheme == "newmark":
        ops.system("BandGeneral")
        ops.test("NormDispIncr", 1e-12, 50)
        ops.algorithm("Newton")
        ops.integrator("Newmark", 0.5, 0.25)
    elif scheme == "central-difference":
        ops.system("BandGeneral")
        ops.algorithm("Linear")
        ops.integrator("CentralDifference")
    else:
        ops.system("FullGeneral")
        ops.algorithm("Linear")
        ops.integrator("KRAlphaExplicit", RHO)
    ops.analysis("Transient")
    out = np.zeros((ag.size, n))
    for k in range(1, ag.size):
        assert ops.analyze(refine, h) == 0
        out[k] = [ops.nodeDisp(i + 1, 1) for i in range(n)]
    ops.wipe()
    return out


def drifts(x: np.ndarray) -> dict[str, np.ndarray]:
    return {"first story": x[:, 0], "top story": x[:, -1] - x[:, -2]}


def nrms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


@pytest.mark.records
@pytest.mark.slow
@pytest.mark.parametrize("law", ["bilinear", "bouc_wen"])
def test_top_and_first_story_drifts_agree_with_opensees(records_dir: Path, law: str) -> None:
    structure, ag, dt = example(law)
    newmark = opensees_run(structure, ag, dt, "newmark", 10)
    yields = np.abs(np.diff(np.hstack([np.zeros((ag.size, 1)), newmark]), axis=1)).max(0)
    xy = np.array([law.parameters()[2] for law in structure.laws])
    assert np.sum(yields > 1.2 * xy) >= 5  # the record yields several stories
    for scheme in ("cr", "kr-alpha", "central-difference"):
        x, _, _, _ = NonlinearIntegrator(structure, dt, scheme, rho_infinity=RHO).simulate(ag)
        same = law == "bilinear" and scheme != "cr"
        ref = opensees_run(structure, ag, dt, scheme, 1) if same else newmark
        for name, d in drifts(x).items():
            r = drifts(ref)[name]
            assert nrms(d, r) < 0.01, (scheme, name, nrms(d, r))
            assert abs(np.abs(d).max() / np.abs(r).max() - 1.0) < 0.01, (scheme, name)
    # the comparison resolves 1 %: the record 1 % stronger is twice as far off
    top = drifts(newmark)["top story"]
    ok, _, _, _ = NonlinearIntegrator(structure, dt, "central-difference").simulate(ag)
    wrong, _, _, _ = NonlinearIntegrator(structure, dt, "central-difference").simulate(1.01 * ag)
    assert nrms(drifts(wrong)["top story"], top) > 2 * nrms(drifts(ok)["top story"], top)
