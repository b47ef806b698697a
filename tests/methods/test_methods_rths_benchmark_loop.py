"""The RTHS benchmark's loop timing and its sample controller, against the definition.

``benchmark_loop`` below is a plain numpy/scipy transcription of the benchmark's discrete
loop as ``../shared/benchmarks/rths_benchmark.md`` defines it — exact (zero-order hold)
discretisations of the numerical substructure, the reference frame and the control plant,
Tustin forms of ``G_T`` and ``G_c`` with the A/D and D/A, and the measured force entering
the numerical substructure through a unit delay — written from the equations, without
the project's kernels. The project's runs of the example files must reproduce its J1–J9.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from hybridlab.analysis.rths import rths_benchmark_criteria
from hybridlab.config import load_test
from hybridlab.control.compensation import Compensator, PhaseLead, compensator_step
from hybridlab.engine.executor import run_virtual
from hybridlab.signals.records import records_folder

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CASE_1 = EXAMPLES / "rths_benchmark_case1.toml"
RECORDS = records_folder()  # the folder the example files read their records from
FS = 4096.0  # Hz
DT = 1.0 / FS

# -- the definition (rths_benchmark.md), typed from its text -------------------------------
K = np.array(
    [
        [26054883.8796, -23133938.8771, 5937035.4633],
        [-23133938.8771, 32560774.1864, -14419970.7772],
        [5937035.4633, -14419970.7772, 9267275.5062],
    ]
)
CASES = {
    1: (1000.0, [[14084.275745299876, -7873.031460913151, 440.4514988426247],
                 [-7873.031460913151, 14943.622937895665, -6348.672096305331],
                 [440.4514988426247, -6348.672096305331, 7223.101316804461]]),
    2: (1100.0, [[11817.42262041908, -6606.215423308698, 369.6755622296918],
                 [-6606.215423308698, 12538.57756973086, -5327.047373791856],
                 [369.6755622296918, -5327.047373791856, 6060.319809850064]]),
    3: (1300.0, [[9635.014363361863, -5386.025774196529, 301.43864014406876],
                 [-5386.025774196529, 10223.006811768844, -4343.084702116766],
                 [301.43864014406876, -4343.084702116766, 4941.298824869293]]),
    4: (1000.0, [[8450.565447179924, -4723.818876547891, 264.27089930557526],
                 [-4723.818876547891, 8966.173762737399, -3809.203257783199],
                 [264.27089930557526, -3809.203257783199, 4333.8607900826755]]),
}  # fmt: skip
ME, KE, ZE = 29.13, 1.19e6, 0.0097  # specimen: kg, N/m, –
A1B0, A2, A3, BETA1, BETA2, GAIN = 2.1283e13, 4.2297e6, 3.3, 425.0, 9.9976e4, 1.0261
LEAD = (50.83163360273612, 8570.397339444286, 8570.397339444286)  # G_T = (A s + B)/(s + C)
PI = (2.0, 95.0)  # G_c = 2 + 95/s
RANGE, STEP = 3.8, 2.0**-18  # converters: ±range, quantisation step

REBUILD = {  # case 1, El Centro 40 %, nominal plant, no noise: the distributed loop
    "J2": 10.15, "J3": 10.76, "J4": 35.95, "J5": 17.57,
    "J6": 32.23, "J7": 32.35, "J8": 14.81, "J9": 14.75,
}  # fmt: skip
RMS = ("J2", "J4", "J6", "J7")
PEAK = ("J3", "J5", "J8", "J9")
NO_NOISE = {"displacement_noise": "0 m", "force_noise": "0 N"}


def _zoh(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``ż = a z + b w`` with ``w`` held over one sample."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a, b
    e = scipy.linalg.expm(block * DT)
    return e[:n, :n], e[:n, n:]


def _frame(mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray, whole: np.ndarray):
    """``z = [x, ẋ]`` of ``mass ẍ + damping ẋ + stiffness x = −whole ι ẍ_g − e₁ f``;
    inputs ``[ẍ_g, f]``."""
    inv = np.linalg.inv(mass)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-inv @ stiffness, -inv @ damping]])
    b = np.zeros((6, 2))
    b[3:, 0] = -inv @ whole @ np.ones(3)
    b[3:, 1] = -inv[:, 0]
    return _zoh(a, b)


def _tustin(num: list[float], den: list[float]) -> tuple[np.ndarray, np.ndarray]:
    b, a, _ = scipy.signal.cont2discrete((num, den), DT, method="bilinear")
    return np.ravel(b), np.ravel(a)


def _ad(v: np.ndarray) -> np.ndarray:
    return np.round(np.clip(v, -RANGE, RANGE) / STEP) * STEP


def _da(v: np.ndarray) -> np.ndarray:
    return np.clip(np.round(v / STEP) * STEP, -RANGE, RANGE)


def elcentro(records: Path) -> np.ndarray:
    """The benchmark's El Centro at 40 %, linearly interpolated to 4096 Hz (m/s²)."""
    rows = (records / "vrths_elcentro_accel_noscaling.txt").read_text().split()
    t, acc = (np.array([float(v) for v in row.split(",")]) for row in rows)
    n = math.floor(t[-1] * FS + 1e-9) + 1
    return 0.4 * np.interp(np.arange(n) * DT, t, acc)


def benchmark_loop(
    ag: np.ndarray,
    cases: list[int],
    lead_pole: float = LEAD[2],
    noise: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict:
    """The benchmark's discrete loop for each case (one column each), without noise unless
    ``noise`` gives the samples ``(n_x, n_f)`` (shape ``(n, cases)``, m and N) added to the
    measured displacement and force.

    Tick ``k``: read ``y_k`` (numerical floors), ``r_k`` (reference), ``x_m,k`` and ``f_k``
    (the plant at ``t_k``); ``y_p = DA(G_T(AD(y_k,1)))``, ``u_k = DA(G_c(AD(y_p − x_m,k)))``;
    then the numerical substructure steps with ``[ẍ_g,k, f_{k−1}]`` (the unit delay), the
    reference with ``ẍ_g,k`` and the plant with ``u_k`` held.
    """
    ce = 2.0 * ZE * math.sqrt(KE * ME)
    e1 = np.zeros((3, 3))
    e1[0, 0] = 1.0
    num, ref = [], []
    for case in cases:
        m = CASES[case][0] * np.eye(3)
        c = np.array(CASES[case][1])
        num.append(_frame(m - ME * e1, c - ce * e1, K - KE * e1, m))
        ref.append(_frame(m, c, K, m))
    an, bn = (np.stack(x) for x in zip(*num, strict=True))
    ar, br = (np.stack(x) for x in zip(*ref, strict=True))
    # plant state [q, q̇, f, x, ẋ]: servo-valve, actuator force, specimen
    a_p = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-BETA2, -BETA1, 0.0, -A1B0, 0.0],
            [1.0, 0.0, -A3, 0.0, -A2],
            [0.0, 0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0 / ME, -KE / ME, -ce / ME],
        ]
    )
    ap, bp = _zoh(a_p, np.array([[0.0], [A1B0 * GAIN], [0.0], [0.0], [0.0]]))
    bt, at = _tustin([LEAD[0], LEAD[1]], [1.0, lead_pole])
    bc, ac = _tustin([PI[0], PI[1]], [1.0, 0.0])
    n_b, n = len(cases), ag.size
    zn, zr, zp = np.zeros((n_b, 6)), np.zeros((n_b, 6)), np.zeros((n_b, 5))
    y, r = np.zeros((n, n_b, 3)), np.zeros((n, n_b, 3))
    xm, f = np.zeros((n, n_b)), np.zeros((n, n_b))
    lead_in = lead_out = err = pi_out = np.zeros(n_b)
    for k in range(n):
        y[k], r[k], xm[k], f[k] = zn[:, :3], zr[:, :3], zp[:, 3], zp[:, 2]
        if noise is not None:
            xm[k] += noise[0][k]
            f[k] += noise[1][k]
        x_in = _ad(y[k, :, 0])
        lead = bt[0] * x_in + bt[1] * lead_in - at[1] * lead_out
        lead_in, lead_out = x_in, lead
        e = _ad(_da(lead) - xm[k])
        u = bc[0] * e + bc[1] * err - ac[1] * pi_out
        err, pi_out = e, u
        u = _da(u)
        f_late = f[k - 1] if k > 0 else np.zeros(n_b)
        zn = np.einsum("bij,bj->bi", an, zn) + bn[:, :, 0] * ag[k] + bn[:, :, 1] * f_late[:, None]
        zr = np.einsum("bij,bj->bi", ar, zr) + br[:, :, 0] * ag[k]
        zp = zp @ ap.T + u[:, None] * bp[:, 0]
    return {"xm": xm.T, "y": np.moveaxis(y, 0, -1), "r": np.moveaxis(r, 0, -1), "f": f.T}


def criteria(xm: np.ndarray, y: np.ndarray, r: np.ndarray) -> dict[str, float]:
    """J1–J9 as rths_benchmark.md "Evaluation criteria" states them (one member)."""

    def nrms(a: np.ndarray, b: np.ndarray) -> float:
        return 100.0 * np.std(a - b, ddof=1) / np.std(b, ddof=1)

    def peak(a: np.ndarray, b: np.ndarray) -> float:
        return 100.0 * np.max(np.abs(a - b)) / np.max(np.abs(b))

    n = xm.size
    rho = [np.corrcoef(xm[j:], y[0, : n - j])[0, 1] for j in range(50)]
    return {
        "J1": round(int(np.argmax(rho)) * DT * 1e3, 1),
        "J2": nrms(xm, y[0]),
        "J3": peak(xm, y[0]),
        "J4": nrms(xm, r[0]),
        "J5": peak(xm, r[0]),
        "J6": nrms(y[1], r[1]),
        "J7": nrms(y[2], r[2]),
        "J8": peak(y[1], r[1]),
        "J9": peak(y[2], r[2]),
    }


def project_cases(cases: list[int], **overrides: dict) -> dict[str, np.ndarray]:
    """J1–J9 of the project's run of the case-1 example file for ``cases``, batched."""
    test = load_test(CASE_1, {"structure": {"case": cases}, **overrides})
    return rths_benchmark_criteria(run_virtual(test.method))


SEEDS = 8  # noise realisations on each side of the noise-on comparison


@pytest.fixture(scope="module")
def loops() -> dict[str, list[dict[str, float]]]:
    """J1–J9 of the transcription, once for the module, as one batched loop: cases 1–4
    without noise (``"clean"``), then case 1 with ``SEEDS`` realisations of the
    definition's noise (``"noisy"``; numpy's generator, the standard deviations 1.6e-5 m
    and √(1.16e-3·4096) N on the measured displacement and force)."""
    if not RECORDS.is_dir():
        pytest.skip(f"ground-motion records folder {RECORDS} is absent")
    ag = elcentro(RECORDS)
    rng = np.random.default_rng(20261224)
    noisy = (ag.size, SEEDS)
    noise = (
        np.hstack([np.zeros((ag.size, 4)), rng.normal(0.0, 1.6e-5, noisy)]),
        np.hstack([np.zeros((ag.size, 4)), rng.normal(0.0, math.sqrt(1.16e-3 * FS), noisy)]),
    )
    out = benchmark_loop(ag, [1, 2, 3, 4] + [1] * SEEDS, noise=noise)
    got = [criteria(out["xm"][b], out["y"][b], out["r"][b]) for b in range(4 + SEEDS)]
    return {"clean": got[:4], "noisy": got[4:]}


@pytest.fixture(scope="module")
def transcription(loops: dict[str, list[dict[str, float]]]) -> list[dict[str, float]]:
    """J1–J9 of the transcription for cases 1–4, without noise."""
    return loops["clean"]


@pytest.mark.slow
def test_the_transcription_is_the_distributed_loop(transcription: list[dict]) -> None:
    """The transcription reproduces the independent rebuild of the distributed code (the
    peaks within 0.05: a quantisation step of the converters moves them by that much)."""
    got = transcription[0]
    assert got["J1"] == 4.6
    for key, value in REBUILD.items():
        assert got[key] == pytest.approx(value, abs=0.02 if key in RMS else 0.05), key


@pytest.mark.slow
def test_the_four_example_cases_run_the_distributed_loop(transcription: list[dict]) -> None:
    """Cases 1–4 from the example file (noise off) against the transcription: RMS
    criteria within 0.3, peaks within 0.6 (in %), J1 = 4.6 ms."""
    got = project_cases([1, 2, 3, 4], lab=NO_NOISE)
    for b, expected in enumerate(transcription):
        assert got["J1"][b] == 4.6
        for key in RMS:
            assert got[key][b] == pytest.approx(expected[key], abs=0.3), (b + 1, key)
        for key in PEAK:
            assert got[key][b] == pytest.approx(expected[key], abs=0.6), (b + 1, key)
    for key, value in REBUILD.items():  # case 1 against the rebuild too
        assert got[key][0] == pytest.approx(value, abs=0.3 if key in RMS else 0.6), key


@pytest.mark.slow
def test_with_the_benchmark_noise_case_1_matches_the_noisy_transcription(
    loops: dict[str, list[dict[str, float]]],
) -> None:
    """Noise on: the project's case 1 over eight noise seeds against the transcription fed
    with eight realisations of its own (:func:`loops`).

    The two sets are independent draws of the same distribution, so their means agree
    within a few standard errors: 0.05 for the RMS criteria (spread ≈ 0.002–0.03), 0.35 for
    the peaks (spread ≈ 0.2, as a peak of the noisy reading is an extreme value). Their
    means stay within 0.6 (RMS) and 1.0 (peaks) of the noise-free rebuild. One realisation
    can exceed that: the example's own seed 0 gives J3 = 11.96, the top of the spread.
    """
    ref = loops["noisy"]
    result = run_virtual(load_test(CASE_1, {"lab": {"seed": list(range(SEEDS))}}).method)
    got = rths_benchmark_criteria(result)
    measured = result["measured_actuator_displacement"] - result["actuator_displacement"]
    assert np.std(measured) == pytest.approx(1.6e-5, rel=0.01)
    assert np.all(np.asarray(got["J1"]) == 4.6)
    for key in RMS + PEAK:
        mean = float(np.mean(got[key]))
        expected = float(np.mean([r[key] for r in ref]))
        assert mean == pytest.approx(expected, abs=0.05 if key in RMS else 0.35), key
        assert mean == pytest.approx(REBUILD[key], abs=0.6 if key in RMS else 1.0), key


@pytest.mark.slow
def test_the_project_ordering_is_two_samples_earlier_and_optimistic(
    transcription: list[dict],
) -> None:
    """``coupling_delay = 0`` feeds each force at once: J4 of case 1 falls by about 4 %
    (the rebuild with that ordering: 31.89); the tracking J2 hardly moves."""
    got = project_cases([1], lab=NO_NOISE, partition={"coupling_delay": 0})
    assert got["J4"][0] == pytest.approx(31.89, abs=0.3)
    assert got["J4"][0] < transcription[0]["J4"] - 3.5
    assert got["J2"][0] == pytest.approx(transcription[0]["J2"], abs=0.1)


def _response(comp: Compensator, frequency: float, amplitude: float = 0.01) -> complex:
    """``u/d`` of the compensator at ``frequency`` (Hz) with ``x_m = 0``: the least-squares
    fit of ``u`` to a sine, a cosine, an offset and a drift over whole periods."""
    state = np.zeros(comp.state_size)
    row = comp.row()
    periods = max(4, math.ceil(4.0 * frequency))
    n = round(periods * FS / frequency)
    t = np.arange(n) * DT
    w = 2.0 * math.pi * frequency
    d = amplitude * np.sin(w * t)
    u = np.array([compensator_step(row, state, d[k], 0.0, 0.0, 0.0) for k in range(n)])
    basis = np.stack([np.sin(w * t), np.cos(w * t), np.ones(n), t], axis=1)
    coef = np.linalg.lstsq(basis, u, rcond=None)[0]
    return complex(coef[0], coef[1]) / amplitude


def _pi_tustin(frequency: float) -> complex:
    """``G_c = 2 + 95/s`` by Tustin at ``z = e^{jωΔt}``."""
    z = np.exp(1j * 2.0 * math.pi * frequency * DT)
    return PI[0] + PI[1] * DT / 2.0 * (z + 1.0) / (z - 1.0)


def test_the_sample_controller_has_the_lead_of_its_definition() -> None:
    """``G_T`` of the benchmark's sample controller, measured through the whole
    compensator and divided by the PI: DC gain ``B/C = 1`` (read at 0.2 Hz) and the
    phase lead ``atan(Aω/B) − atan(ω/C)`` = 7.49° at the frame's 3.6 Hz mode."""
    comp = PhaseLead.benchmark(DT)
    low = _response(comp, 0.2) / _pi_tustin(0.2)
    assert abs(low) == pytest.approx(LEAD[1] / LEAD[2], rel=2e-3)
    w = 2.0 * math.pi * 3.6
    lead = math.degrees(math.atan(LEAD[0] * w / LEAD[1]) - math.atan(w / LEAD[2]))
    assert lead == pytest.approx(7.49, abs=0.01)
    mode = _response(comp, 3.6) / _pi_tustin(3.6)
    assert math.degrees(np.angle(mode)) == pytest.approx(lead, abs=0.05)
    gain = math.hypot(LEAD[1], LEAD[0] * w) / math.hypot(LEAD[2], w)
    assert abs(mode) == pytest.approx(gain, rel=2e-3)
