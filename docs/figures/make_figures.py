"""Figures of the model-family pages in ``docs/``, computed with hybridlab itself.

Run it with the project's interpreter (from any directory)::

    .venv/bin/python docs/figures/make_figures.py

It writes ``signals_*.png``, ``structures_*.png``, ``integrators_*.png``, ``devices_*.png``
and ``identification_*.png`` next to this file and prints the numbers quoted in the pages.
The El Centro NS overlay of the signals figure is drawn only when ``../shared/records/``
(relative to the project root) exists; everything else needs nothing but the package.
Axes are labelled in the units of the seed documents (cm, kine, gal, kN); the computations
are in SI.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from hybridlab.devices import GavinMRDamper
from hybridlab.identify import estimate_frf, fit_transfer_function, poles_match
from hybridlab.integrators import make_integrator, simulate
from hybridlab.plants.shaker import EQ_4_7_DEN, VelocityModeShaker
from hybridlab.signals import (
    GroundMotion,
    band_limited_white_noise,
    load_record,
    response_spectrum,
    synthetic_earthquake,
)
from hybridlab.signals.records import records_folder
from hybridlab.structures import (
    eigen,
    sdof,
    shear_building_from_frequencies,
    story_stiffnesses_from_frequencies,
)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
RECORDS = records_folder()
DPI = 100

CM = 1e2  # cm per m
KINE = 1e2  # kine per m/s
GAL = 1e2  # gal per m/s²
KN = 1e-3  # kN per N

# 000 §5.6.1 Tables 5.10 and 5.11
FRAME_5 = {
    "total_mass": 163.1e3,
    "frequencies_hz": [1.75, 5.42, 9.17, 14.35, 18.68],
    "damping_ratios": [0.0128, 0.010, 0.008, 0.009, 0.011],
}
FRAME_3 = {
    "total_mass": 61.17e3,
    "frequencies_hz": [2.41, 7.23, 13.91],
    "damping_ratios": [0.0147, 0.045, 0.055],
}


def _save(fig: plt.Figure, name: str) -> Path:
    path = HERE / name
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size / 1024:.0f} kB)")
    return path


# --------------------------------------------------------------------------- signals
def el_centro_30_gal() -> GroundMotion | None:
    """El Centro NS (Peknold version) scaled to a 30 gal peak, or None without the records."""
    path = RECORDS / "elcentro_1940_ns_peknold.dat"
    if not path.is_file():
        return None
    return load_record(path).scaled_to_peak(0.30).renamed("El Centro NS, 30 gal")


def figure_signals() -> Path:
    """Synthetic Kanai–Tajimi earthquake and its 5 % pseudo-acceleration spectrum."""
    motions = [synthetic_earthquake()]
    extra = el_centro_30_gal()
    if extra is not None:
        motions.append(extra)
    else:
        print(f"signals: {RECORDS} absent, El Centro NS overlay skipped")
    periods = np.geomspace(0.05, 5.0, 150)
    fig, (ax_t, ax_s) = plt.subplots(2, 1, figsize=(9, 6.5))
    styles = [
        {"color": "C0", "lw": 0.8, "zorder": 3},
        {"color": "C3", "lw": 0.7, "alpha": 0.75, "zorder": 2},
    ]
    for motion, style in zip(motions, styles, strict=False):
        ax_t.plot(motion.time, motion.acceleration * GAL, label=motion.name, **style)
        spec = response_spectrum(motion, periods, damping=0.05)
        ax_s.loglog(periods, spec["psa"] * GAL, label=motion.name, **style)
        peak = periods[np.argmax(spec["psa"])]
        print(
            f"signals: {motion.name}: dt = {motion.dt:g} s, {motion.n} samples, "
            f"peak {motion.peak * GAL:.1f} gal at {motion.time_of_peak:.2f} s, "
            f"PSA max {np.max(spec['psa']) * GAL:.1f} gal at T = {peak:.2f} s"
        )
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("ground acceleration [gal]")
    ax_t.set_title("Ground acceleration")
    ax_t.legend(loc="upper right", fontsize=8)
    ax_t.grid(alpha=0.3)
    ax_s.set_xlabel("natural period T [s]")
    ax_s.set_ylabel("pseudo-acceleration [gal]")
    ax_s.set_title("Pseudo-acceleration response spectrum, 5 % damping")
    ax_s.legend(loc="lower left", fontsize=8)
    ax_s.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _save(fig, "signals_kanai_tajimi.png")


# --------------------------------------------------------------------------- structures
def figure_structures() -> Path:
    """Mode shapes of the 5-story and 3-story frames of 000 Tables 5.10 and 5.11."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 5.5), sharey=True)
    for ax, (label, spec) in zip(
        axes,
        (("5-story frame, 000 Table 5.10", FRAME_5), ("3-story frame, 000 Table 5.11", FRAME_3)),
        strict=True,
    ):
        frame = shear_building_from_frequencies(**spec)
        freqs, modes = eigen(frame)
        n = frame.n_dof
        levels = np.arange(n + 1)
        k = story_stiffnesses_from_frequencies(frame.mass[0, 0], spec["frequencies_hz"])
        print(
            f"structures: {label}: floor mass {frame.mass[0, 0] / 1e3:.3f} t, story "
            "stiffnesses (MN/m) " + ", ".join(f"{v / 1e6:.2f}" for v in k)
        )
        print("  frequencies (Hz) " + ", ".join(f"{f:.4g}" for f in freqs))
        for i in range(n):
            shape = modes[:, i] / np.max(np.abs(modes[:, i]))
            ax.plot(
                np.concatenate([[0.0], shape]),
                levels,
                "o-",
                ms=4,
                label=f"mode {i + 1}: {freqs[i]:.2f} Hz",
            )
        ax.axvline(0.0, color="0.5", lw=0.8)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("mode shape (largest floor value = 1) [-]")
        ax.set_xlim(-1.15, 1.15)
        ax.legend(loc="lower left", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("floor (0 = ground)")
    axes[0].set_yticks(np.arange(6))
    fig.tight_layout()
    return _save(fig, "structures_mode_shapes.png")


# --------------------------------------------------------------------------- integrators
MASS, FREQ, ZETA = 248.53e3, 1.0, 0.02  # 000 Table 5.5
OMEGA = 2.0 * math.pi * FREQ
OMEGA_D = OMEGA * math.sqrt(1.0 - ZETA**2)
X0 = 0.01  # m, initial displacement of the free vibration
AMP, OMEGA_G = 1.0, 0.7 * OMEGA  # harmonic ground acceleration: m/s², rad/s
DURATION = 3.0  # s


def free_vibration(t: np.ndarray) -> np.ndarray:
    """x(t) from x(0) = X0, v(0) = 0: e^{−ζωt} X0 (cos ω_d t + ζω/ω_d sin ω_d t) (m)."""
    e = np.exp(-ZETA * OMEGA * t)
    return e * X0 * (np.cos(OMEGA_D * t) + ZETA * OMEGA / OMEGA_D * np.sin(OMEGA_D * t))


def harmonic_from_rest(t: np.ndarray) -> np.ndarray:
    """x(t) for ẍ + 2ζωẋ + ω²x = −a sin Ωt from rest: steady state plus free transient (m)."""
    w, wg, a = OMEGA, OMEGA_G, AMP
    d = (w**2 - wg**2) ** 2 + (2.0 * ZETA * w * wg) ** 2
    big_x = -a * (w**2 - wg**2) / d
    big_y = 2.0 * a * ZETA * w * wg / d
    c1 = -big_y
    c2 = (ZETA * w * c1 - wg * big_x) / OMEGA_D
    e = np.exp(-ZETA * w * t)
    transient = e * (c1 * np.cos(OMEGA_D * t) + c2 * np.sin(OMEGA_D * t))
    return big_x * np.sin(wg * t) + big_y * np.cos(wg * t) + transient


def _error(kind: str, dt: float, case: str) -> float:
    """Largest displacement error over DURATION, relative to the largest |x_ref|."""
    structure = sdof(MASS, FREQ, ZETA, device_names=())
    n = round(DURATION / dt)
    t = np.arange(n + 1) * dt
    integ = make_integrator(kind, structure, dt)
    exact: Callable[[np.ndarray], np.ndarray]
    if case == "free":
        x, _, _ = simulate(integ, np.zeros(n + 1), x0=X0)
        exact = free_vibration
    else:
        x, _, _ = simulate(integ, AMP * np.sin(OMEGA_G * t))
        exact = harmonic_from_rest
    ref = exact(t)
    return float(np.max(np.abs(x[0, :, 0] - ref)) / np.max(np.abs(ref)))


def figure_integrators() -> Path:
    """Observed convergence of RK4, Newmark, exact ZOH and FOH on the Table 5.5 SDOF."""
    divisions = np.array([10, 20, 40, 80, 160, 320])
    dts = 1.0 / (FREQ * divisions)
    kinds = (
        ("rk4", "RK4", "o-"),
        ("newmark", "Newmark average acceleration", "s-"),
        ("exact-zoh", "exact, ZOH ground motion", "^-"),
        ("exact-foh", "exact, FOH ground motion", "v--"),
    )
    cases = (
        ("free", "free vibration, x(0) = 1 cm"),
        ("harmonic", "harmonic ground motion 100 gal at 0.7 Hz, from rest"),
    )
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.8), sharey=True)
    for ax, (case, title) in zip(axes, cases, strict=True):
        for kind, label, style in kinds:
            err = np.array([_error(kind, dt, case) for dt in dts])
            order = np.log2(err[:-1] / err[1:])
            print(
                f"integrators: {case:8s} {kind:9s} error "
                + " ".join(f"{e:.2e}" for e in err)
                + f" | order (last halving) {order[-1]:.2f}"
            )
            ax.loglog(dts, np.maximum(err, 1e-16), style, ms=4, label=label)
        for p, y0 in ((1, 0.6), (2, 0.06), (4, 0.004)):
            ax.loglog(dts, y0 * (dts / dts[0]) ** p, ":", color="0.5", lw=0.8)
            ax.text(dts[-1], y0 * (dts[-1] / dts[0]) ** p, f"  order {p}", fontsize=7, va="center")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time step dt [s]")
        ax.grid(alpha=0.3, which="both")
        ax.set_xlim(dts[-1] * 0.7, dts[0] * 1.4)
    axes[0].set_ylabel("max |x − x_exact| / max |x_exact| [-]")
    axes[0].legend(loc="center right", fontsize=8)
    fig.suptitle("SDOF of 000 Table 5.5 (248.53 t, 1 Hz, 2 %), 3 s", fontsize=10)
    fig.tight_layout()
    return _save(fig, "integrators_convergence.png")


# --------------------------------------------------------------------------- devices
TABLE_4_3 = {  # 000 §4.3.2 Table 4.3: current (A) -> (measured, estimated) energy (kJ)
    0.0: (2.90, 2.58),
    0.25: (5.94, 5.47),
    0.5: (8.96, 9.03),
    0.75: (11.9, 12.6),
    1.0: (14.9, 15.7),
    1.5: (20.5, 20.9),
    2.0: (26.1, 24.6),
}


def figure_devices() -> Path:
    """Gavin model Eq. (4.5) hysteresis for a 2 Hz, 1 cm sinusoid at 0, 0.5, 1, 2 A."""
    damper = GavinMRDamper.eq_4_5()
    dt = 1e-4
    omega = 2.0 * math.pi * 2.0
    t = np.arange(round(0.5 / dt) + 1) * dt  # one cycle
    x = 0.01 * np.sin(omega * t)
    v = 0.01 * omega * np.cos(omega * t)
    fig, (ax_x, ax_v) = plt.subplots(1, 2, figsize=(10, 4.6), sharey=True)
    for current in (0.0, 0.5, 1.0, 2.0):
        f = damper.force(x, v, current)
        label = f"{current:g} A"
        ax_x.plot(x * CM, f * KN, label=label)
        ax_v.plot(v * KINE, f * KN, label=label)
    ax_x.set_xlabel("stroke [cm]")
    ax_x.set_ylabel("damper force [kN]")
    ax_x.set_title("force–stroke", fontsize=10)
    ax_v.set_xlabel("stroke velocity [kine]")
    ax_v.set_title("force–velocity", fontsize=10)
    for ax in (ax_x, ax_v):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle("Gavin MR damper, 000 Eq. (4.5), 2 Hz, 1 cm sinusoid", fontsize=10)
    fig.tight_layout()

    # Table 4.3 energies: 10 s (20 cycles) of the same sinusoid
    t10 = np.arange(round(10.0 / dt) + 1) * dt
    x10 = 0.01 * np.sin(omega * t10)
    v10 = 0.01 * omega * np.cos(omega * t10)
    currents = np.array(list(TABLE_4_3))
    energy = damper.energy_dissipated(x10, v10, currents[:, None], dt) / 1e3
    print("devices: current (A) | model (kJ) | 000 Table 4.3 meas. | est. | model vs est. (%)")
    for current, e in zip(currents, energy, strict=True):
        meas, est = TABLE_4_3[float(current)]
        print(
            f"  {current:4.2f} | {e:6.2f} | {meas:5.2f} | {est:5.2f} | {100 * (e / est - 1):+5.1f}"
        )
    return _save(fig, "devices_gavin_hysteresis.png")


# --------------------------------------------------------------------------- identification
def figure_identification() -> Path:
    """H1 estimate of the Eq. (4.7) shaker from 0.5–20 Hz noise, exact response, fitted poles."""
    dt = 1e-3
    n = 2**17
    command = band_limited_white_noise(1.0, 0.5, 20.0, (n - 1) * dt, dt, seed=7)
    u = np.asarray(command.acceleration)  # used as the command voltage (V), RMS 1 V
    shaker = VelocityModeShaker(dt)
    shaker.reset(1)
    v = np.empty(n)
    for k in range(n):
        v[k] = shaker.step(u[k : k + 1])[0]  # v_{k+1}: velocity at the end of the hold
    rng = np.random.default_rng(8)
    v_meas = v + 0.02 * np.std(v) * rng.standard_normal(n)  # 2 % measurement noise
    frf = estimate_frf(u, v_meas, dt, nperseg=4096, estimator="H1")
    coh = frf.coherence
    fit = fit_transfer_function(
        frf, 4, 4, weights=coh / np.maximum(1.0 - coh, 1e-6), f_range=(0.5, 20.0)
    )
    true_poles = np.roots(EQ_4_7_DEN)
    print(f"identification: pole error (poles_match) {poles_match(fit.poles, true_poles):.4f}")
    for name, poles in (("Eq. (4.7)", true_poles), ("fitted", fit.poles)):
        upper = poles[poles.imag > 0]
        upper = upper[np.argsort(np.abs(upper))]
        text = ", ".join(
            f"{p.real:.2f} ± {p.imag:.2f}j rad/s ({abs(p) / (2 * math.pi):.2f} Hz, "
            f"ζ = {-p.real / abs(p):.3f})"
            for p in upper
        )
        print(f"  {name}: {text}")
    print(f"  fitted num (m/s/V) {np.array2string(fit.num, precision=5)}")
    print(f"  fitted den {np.array2string(fit.den, precision=5)}; residual {fit.residual:.4f}")

    band = (frf.frequency >= 0.5) & (frf.frequency <= 20.0)
    f_est = frf.frequency[band]
    f_all = np.geomspace(0.2, 50.0, 600)
    exact = shaker.continuous_response(f_all)
    sampled = shaker.frequency_response(f_all)
    fitted = fit.response(f_all)
    est = frf.response[band]
    est_phase = frf.phase_deg()[band]

    fig = plt.figure(figsize=(11, 6))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.7, 1.0))
    ax_m = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_m)
    ax_z = fig.add_subplot(grid[:, 1])
    ax_m.loglog(f_est, np.abs(est) * KINE, ".", ms=2.5, color="0.35", label="H1 estimate")
    ax_m.loglog(f_all, np.abs(exact) * KINE, "-", color="C0", label="Eq. (4.7), continuous")
    ax_m.loglog(f_all, np.abs(sampled) * KINE, "--", color="C1", label="Eq. (4.7), ZOH at 1 ms")
    ax_m.loglog(f_all, np.abs(fitted) * KINE, ":", color="C3", lw=1.6, label="fitted 4/4")
    ax_p.semilogx(f_est, est_phase, ".", ms=2.5, color="0.35")
    ax_p.semilogx(f_all, np.degrees(np.unwrap(np.angle(exact))), "-", color="C0")
    ax_p.semilogx(f_all, np.degrees(np.unwrap(np.angle(sampled))), "--", color="C1")
    ax_p.semilogx(f_all, np.degrees(np.unwrap(np.angle(fitted))), ":", color="C3", lw=1.6)
    for ax in (ax_m, ax_p):
        ax.axvspan(0.5, 20.0, color="C2", alpha=0.06)
        ax.grid(alpha=0.3, which="both")
    ax_m.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax_m.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax_m.set_yticks([4, 6, 10, 15, 20, 30])
    ax_m.set_ylabel("|H| [kine/V]")
    ax_m.set_title("shaker velocity / command voltage", fontsize=10)
    ax_m.legend(loc="lower left", fontsize=8)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_z.plot(true_poles.real, true_poles.imag, "x", ms=10, mew=2, label="Eq. (4.7) poles")
    ax_z.plot(fit.poles.real, fit.poles.imag, "o", ms=8, mfc="none", label="fitted poles")
    ax_z.axhline(0.0, color="0.5", lw=0.8)
    ax_z.axvline(0.0, color="0.5", lw=0.8)
    ax_z.set_xlim(-30.0, 5.0)
    ax_z.set_xlabel("Re s [rad/s]")
    ax_z.set_ylabel("Im s [rad/s]")
    ax_z.set_title("poles", fontsize=10)
    ax_z.legend(loc="center left", fontsize=8)
    ax_z.grid(alpha=0.3)
    fig.suptitle(
        "Eq. (4.7) shaker, 0.5–20 Hz band-limited noise, 1 V RMS, 131 s at 1 ms, 2 % output noise",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, "identification_shaker_frf.png")


def main() -> None:
    """Write every figure."""
    figure_signals()
    figure_structures()
    figure_integrators()
    figure_devices()
    figure_identification()


if __name__ == "__main__":
    main()
