"""Identification of MR damper models from periodic loading tests.

- :func:`fit_gavin` — the four-step procedure of 000 §4.3.2 for the Gavin model
  Eq. (4.1)/(4.3): (1) ``f0, d0, v0, k0, c0`` from the test at a reference current
  (0.25 A, 1 Hz, 1 cm in 000) by nonlinear least squares (scipy); (2) the yield level
  ``f0`` of every test with the shape parameters of step 1 held (linear least squares);
  (3) ``α, β`` of ``f0 = α I + β`` by linear regression (000 Fig. 4.10); (4) the energy
  each test absorbs, measured against the model (000 Table 4.3).
- :func:`fit_bingham` — 001 §2.1.1 Eq. (1): ``F = (c₂ I² + c₁ I + c₀) sign(v) + c v`` is
  linear in its four coefficients: one least-squares solve over all tests.
- :func:`fit_driver_pole` — the pole ``p`` of the first-order current driver
  (000 §6.5.2 Eq. (6.18)) from a test whose current is stepped: the force of the known
  damper model behind ``p/(s + p)`` is fitted to the measured force (scipy).
- :func:`force_errors` — the error norm ``E_L1 = ∫|f_meas − f_est| dt / ∫|f_meas| dt`` and
  000 Eq. (6.19) as printed, ``E = ∫(|f_meas| − |f_est|) dt / ∫|f_meas| dt`` — a signed
  difference of force norms, not an error norm: two forces of equal magnitude but opposite
  phase have ``E = 0``, and an estimate too large in one half-cycle and too small in the
  other can cancel (``docs/mr_models.md``).

Units: strokes in m, velocities in m/s, forces in N, currents in A, times in s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from hybridlab.errors import HybridlabError


class DamperModel(Protocol):
    """A damper model whose force (N) depends on stroke (m), velocity (m/s), current (A)."""

    def force(
        self, x: NDArray[np.float64], v: NDArray[np.float64], current: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Force for equally long stroke, velocity and current arrays."""
        ...


class RecordedRun(Protocol):
    """A run's named ``(B, N)`` signals and sample time (s), as ``engine.Result`` has them
    (``identify`` sits below ``engine`` and cannot import it)."""

    @property
    def signals(self) -> Mapping[str, NDArray[np.float64]]:
        """Signal name → ``(B, N)`` array (SI)."""
        ...

    @property
    def batch(self) -> int:
        """Batch size ``B``."""
        ...

    @property
    def dt(self) -> float:
        """Sample time (s)."""
        ...

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """The signal ``name``."""
        ...


@dataclass(frozen=True)
class LoadingTest:
    """One periodic loading test at a constant current: stroke ``x`` (m), velocity ``v``
    (m/s), force ``f`` (N) as ``(N,)`` arrays, the current (A) and the sample time (s)."""

    x: NDArray[np.float64]
    v: NDArray[np.float64]
    f: NDArray[np.float64]
    current: float
    dt: float


@dataclass(frozen=True)
class GavinFit:
    """Result of :func:`fit_gavin` (SI): the Gavin parameters, the per-test yield levels,
    and the measured and modelled energy absorbed by each test (J)."""

    f0_a: float
    f0_b: float
    d0: float
    v0: float
    k0: float
    c0: float
    yield_levels: NDArray[np.float64]
    currents: NDArray[np.float64]
    energy_measured: NDArray[np.float64]
    energy_model: NDArray[np.float64]

    def force(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """000 Eq. (4.1)/(4.3) with the fitted parameters (N)."""
        x, v = np.asarray(x, dtype=float), np.asarray(v, dtype=float)
        shape = np.tanh(x / self.d0 + v / self.v0)
        return (self.f0_a * np.asarray(current) + self.f0_b) * shape + self.k0 * x + self.c0 * v


def energy_absorbed(x: ArrayLike, f: ArrayLike) -> float:
    """``∮ f dx`` (J) over the whole record (trapezoidal rule), 000 Table 4.3."""
    return float(np.trapezoid(np.asarray(f, dtype=float), np.asarray(x, dtype=float)))


def _check(tests: Sequence[LoadingTest]) -> None:
    if not tests:
        raise HybridlabError("MR identification: no loading test given")
    for t in tests:
        if not (t.x.shape == t.v.shape == t.f.shape) or t.x.size < 10:
            raise HybridlabError("MR identification: x, v and f of a test must be equally long")


def fit_gavin(tests: Sequence[LoadingTest], reference_current: float = 0.25) -> GavinFit:
    """The four-step identification of 000 §4.3.2 (module docstring).

    Parameters
    ----------
    tests
        Tests at two or more currents; the one nearest ``reference_current`` (A) gives the
        shape parameters (step 1).

    Raises
    ------
    HybridlabError
        With fewer than two distinct currents, or when step 1 does not converge.
    """
    _check(tests)
    currents = np.array([t.current for t in tests])
    if np.unique(currents).size < 2:
        raise HybridlabError("Gavin identification needs tests at two or more currents")
    ref = tests[int(np.argmin(np.abs(currents - reference_current)))]
    x_scale = float(np.max(np.abs(ref.x)))
    v_scale = float(np.max(np.abs(ref.v)))
    f_scale = float(np.max(np.abs(ref.f)))

    def residual(q: np.ndarray) -> np.ndarray:  # q: f0, log d0, log v0, k0, c0 (scaled)
        f0, d0, v0 = q[0] * f_scale, x_scale * np.exp(q[1]), v_scale * np.exp(q[2])
        k0, c0 = q[3] * f_scale / x_scale, q[4] * f_scale / v_scale
        model = f0 * np.tanh(ref.x / d0 + ref.v / v0) + k0 * ref.x + c0 * ref.v
        return (model - ref.f) / f_scale

    start = np.array([0.8, np.log(0.5), np.log(0.2), 0.0, 0.1])
    sol = least_squares(residual, start, xtol=1e-10, ftol=1e-10, max_nfev=5000)
    if not sol.success:
        raise HybridlabError(f"Gavin identification, step 1 did not converge: {sol.message}")
    q = sol.x
    d0, v0 = x_scale * np.exp(q[1]), v_scale * np.exp(q[2])
    k0, c0 = q[3] * f_scale / x_scale, q[4] * f_scale / v_scale
    levels = np.empty(len(tests))
    for i, t in enumerate(tests):  # step 2
        shape = np.tanh(t.x / d0 + t.v / v0)
        levels[i] = np.dot(shape, t.f - k0 * t.x - c0 * t.v) / np.dot(shape, shape)
    alpha, beta = np.polyfit(currents, levels, 1)  # step 3
    fit = GavinFit(alpha, beta, d0, v0, k0, c0, levels, currents, np.empty(0), np.empty(0))
    measured = np.array([energy_absorbed(t.x, t.f) for t in tests])  # step 4
    model = np.array([energy_absorbed(t.x, fit.force(t.x, t.v, t.current)) for t in tests])
    return GavinFit(alpha, beta, d0, v0, k0, c0, levels, currents, measured, model)


def fit_bingham(tests: Sequence[LoadingTest]) -> NDArray[np.float64]:
    """``[c₂ (N/A²), c₁ (N/A), c₀ (N), c (N·s/m)]`` of 001 Eq. (1) by linear least squares.

    Raises
    ------
    HybridlabError
        With fewer than three distinct currents (the quadratic is then undetermined).
    """
    _check(tests)
    if np.unique([t.current for t in tests]).size < 3:
        raise HybridlabError("Bingham identification needs tests at three or more currents")
    rows, rhs = [], []
    for t in tests:
        s = np.sign(t.v)
        rows.append(np.column_stack((t.current**2 * s, t.current * s, s, t.v)))
        rhs.append(t.f)
    coef, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return coef


def driven_current(command: ArrayLike, pole: float, dt: float) -> NDArray[np.float64]:
    """Coil current behind ``p/(s + p)`` (000 Eq. (6.18)) at the end of each sample, for a
    command held over each sample (ZOH), from rest (A)."""
    u = np.asarray(command, dtype=float)
    a = np.exp(-pole * dt)
    out = np.empty_like(u)
    y = 0.0
    for k in range(u.size):
        y = a * y + (1.0 - a) * u[k]
        out[k] = y
    return out


def fit_driver_pole(
    x: ArrayLike,
    v: ArrayLike,
    f: ArrayLike,
    command: ArrayLike,
    dt: float,
    model: DamperModel,
    start: float = 5.0,
) -> float:
    """Pole ``p`` (rad/s) of the current driver from a current-step test (000 §6.5.2).

    ``model`` has ``force(x, v, current)`` (e.g. the Gavin model of Eq. (4.5)); ``command``
    is the commanded current at each sample (A), the force at sample ``k`` is the one at the
    end of the sample the command ``k`` was held over (the transfer system's convention).
    """
    xs, vs, fs = (np.asarray(a, dtype=np.float64) for a in (x, v, f))

    def residual(q: np.ndarray) -> np.ndarray:
        return model.force(xs, vs, driven_current(command, np.exp(q[0]), dt)) - fs

    sol = least_squares(residual, [np.log(start)], xtol=1e-12)
    if not sol.success:
        raise HybridlabError(f"driver identification did not converge: {sol.message}")
    return float(np.exp(sol.x[0]))


def force_errors(f_meas: ArrayLike, f_est: ArrayLike, dt: float) -> tuple[float, float]:
    """``(E_L1, E_6_19)`` of the estimate (module docstring), both as fractions."""
    fm, fe = np.asarray(f_meas, dtype=float), np.asarray(f_est, dtype=float)
    norm = np.trapezoid(np.abs(fm), dx=dt)
    if not norm > 0:
        raise HybridlabError("force errors: the measured force is zero")
    e_l1 = np.trapezoid(np.abs(fm - fe), dx=dt) / norm
    e_619 = np.trapezoid(np.abs(fm) - np.abs(fe), dx=dt) / norm
    return float(e_l1), float(e_619)


def loading_tests_from_result(result: RecordedRun) -> list[LoadingTest]:
    """One :class:`LoadingTest` per batch member of a ``component_test`` result: the
    measured stroke, velocity and force, and the member's (constant) commanded current."""
    needed = ("table_displacement", "table_velocity", "damper_force", "damper_current")
    missing = [n for n in needed if n not in result.signals]
    if missing:
        raise HybridlabError(
            f"not a component-test result: no signal {missing[0]!r} "
            "(run a [run] method = 'component_test' file such as examples/mr_identification.toml)"
        )
    tests = []
    for b in range(result.batch):
        cur = result["damper_current"][b]
        tests.append(
            LoadingTest(
                np.asarray(result["table_displacement"][b], dtype=np.float64),
                np.asarray(result["table_velocity"][b], dtype=np.float64),
                np.asarray(result["damper_force"][b], dtype=np.float64),
                float(np.median(cur)),
                result.dt,
            )
        )
    return tests
