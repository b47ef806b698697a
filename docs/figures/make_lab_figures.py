"""Figures of ``docs/plants.md``, ``docs/shaker_tuning.md`` and ``docs/analysis.md``.

Run it with the project's interpreter from the project root::

    .venv/bin/python docs/figures/make_lab_figures.py

It writes ``plants_*.png``, ``tuning_*.png`` and ``analysis_*.png`` next to this file and
prints the numbers quoted in the pages. It takes one to two minutes: the closed-loop
white-noise run of ``examples/ifdl_compensation_frf.toml`` (120 s of 1 ms ticks, two gain
sets in one batch) and, when ``../shared/records/`` exists, the shaker-gain tuning of
``hybridlab tune examples/ifdl_sdof_elcentro.toml`` and the feasibility sweep of
``hybridlab feasibility examples/ifdl_sdof_elcentro.toml``. Without the records folder the
tuning check and the feasibility figure are skipped with a message; the tuning figure then
uses the tuned gains quoted in ``docs/shaker_tuning.md``.

Axes are labelled in the units of the seed documents (cm, kine, gal, kN); the computations
are in SI.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
import scipy.signal

from hybridlab.analysis.delay_effect import (
    IFDLDelayModel,
    ratio_exact,
    ratio_first_order,
    transfer_with_delay,
)
from hybridlab.analysis.feasibility import CONSTRAINTS, feasibility_sweep
from hybridlab.analysis.shaker_loop_response import (
    closed_loop_response,
    continuous_closed_loop_response,
    tracking_response,
)
from hybridlab.analysis.shaker_loop_stability import stability_report
from hybridlab.analysis.shaker_tuning import tune_shaker_gains, tuning_lab
from hybridlab.config import load_test
from hybridlab.control import PIDGains, ShakerCompensator, chebyshev_bandpass
from hybridlab.engine.executor import run_virtual
from hybridlab.identify import estimate_frf
from hybridlab.methods.shaker_characterisation import ShakerCharacterisation
from hybridlab.plants.shaker import EQ_4_7_DEN, EQ_4_7_NUM, VelocityModeShaker
from hybridlab.signals.records import records_folder

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
EXAMPLES = ROOT / "examples"
RECORDS = records_folder()
DPI = 100

CM = 1e2  # cm per m
KINE = 1e2  # kine per m/s
GAL = 1e2  # gal per m/s²
KN = 1e-3  # kN per N

TUNED = PIDGains(kg1=-1.0, kg2=1.97883, kp=0.012, ki=0.488561, kd=0.000577052, kdi=0.8)
"""Gains printed by ``hybridlab tune examples/ifdl_sdof_elcentro.toml`` (defaults: raw
reference, gain margin >= 2.5 dB, closed-loop peak <= 6 dB, 120 simulations)."""


def _save(fig: plt.Figure, name: str) -> Path:
    path = HERE / name
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size / 1024:.0f} kB)")
    return path


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(h))


def _phase_at_1hz(f: np.ndarray, phase_deg: np.ndarray) -> np.ndarray:
    """Unwrapped phase (deg), shifted by a multiple of 360 into (-180, 180] at 1 Hz."""
    unwrapped = np.degrees(np.unwrap(np.radians(phase_deg)))
    i = int(np.argmin(np.abs(f - 1.0)))
    wrapped = (unwrapped[i] + 180.0) % 360.0 - 180.0
    return unwrapped - 360.0 * np.round((unwrapped[i] - wrapped) / 360.0)


# --------------------------------------------------------------------------- plants
def figure_shaker_bode() -> Path:
    """Eq. (4.7): Bode plot (continuous and ZOH map at 1 ms), poles/zeros, step response."""
    dt = 1e-3
    shaker = VelocityModeShaker(dt)
    f = np.geomspace(0.05, 0.5 / dt, 1500)
    hc = shaker.continuous_response(f) * KINE  # kine/V
    hd = shaker.frequency_response(f) * KINE
    zeros = np.roots(EQ_4_7_NUM)
    poles = np.roots(EQ_4_7_DEN)
    print("plants: Eq. (4.7)")
    print(
        f"  static gain {EQ_4_7_NUM[-1] / EQ_4_7_DEN[-1]:.4f} kine/V, D = {EQ_4_7_NUM[0]} kine/V"
    )
    for name, roots in (("poles", poles), ("zeros", zeros)):
        upper = roots[roots.imag > 0]
        text = ", ".join(
            f"{r.real:+.2f}{r.imag:+.2f}j ({abs(r) / (2 * math.pi):.2f} Hz, "
            f"ζ = {-r.real / abs(r):+.3f})"
            for r in upper[np.argsort(np.abs(upper))]
        )
        print(f"  {name}: {text}")
    for fq in (0.1, 1.0, 2.0, 5.0, 10.0, 20.0, 100.0):
        c = complex(shaker.continuous_response(np.array([fq]))[0]) * KINE
        d = complex(shaker.frequency_response(np.array([fq]))[0]) * KINE
        print(
            f"  {fq:6.1f} Hz: continuous {abs(c):6.2f} kine/V, {np.degrees(np.angle(-c)):7.1f}"
            f" deg (of -H); ZOH {abs(d):6.2f} kine/V, {np.degrees(np.angle(-d)):7.1f} deg"
        )

    # step response to a 1 V command step
    t_c = np.linspace(0.0, 1.0, 4001)
    _, y_c = scipy.signal.step((list(EQ_4_7_NUM), list(EQ_4_7_DEN)), T=t_c)
    shaker.reset(1)
    n = 1000
    y_d = np.array([shaker.step(np.ones(1))[0] for _ in range(n)]) * KINE
    t_d = (np.arange(n) + 1) * dt  # v_{k+1} at t_{k+1}
    print(
        f"  1 V step: v(1 ms) = {y_d[0]:.2f} kine, largest wrong-way value "
        f"{y_d.max():+.2f} kine at {t_d[np.argmax(y_d)] * 1e3:.0f} ms, "
        f"v(1 s) = {y_d[-1]:.2f} kine"
    )

    fig = plt.figure(figsize=(11, 6.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
    ax_m = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_m)
    ax_z = fig.add_subplot(grid[0, 1])
    ax_s = fig.add_subplot(grid[1, 1])
    ax_m.loglog(f, np.abs(hc), "-", color="C0", label="Eq. (4.7), continuous")
    ax_m.loglog(f, np.abs(hd), "--", color="C1", label="ZOH map $u_k → v_{k+1}$, 1 ms")
    ax_m.axhline(abs(EQ_4_7_NUM[0]), color="0.5", lw=0.8, ls=":")
    ax_m.text(60.0, abs(EQ_4_7_NUM[0]) * 1.06, "|D| = 4.56 kine/V", fontsize=8, color="0.3")
    ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(-hc))), "-", color="C0")
    ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(-hd))), "--", color="C1")
    for ax in (ax_m, ax_p):
        ax.axvspan(0.5, 20.0, color="C2", alpha=0.07)
        for p_hz in (5.10, 9.75):
            ax.axvline(p_hz, color="0.6", lw=0.7, ls="--")
        ax.grid(alpha=0.3, which="both")
    ax_m.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax_m.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax_m.set_yticks([4, 6, 10, 15, 20, 30])
    ax_m.set_ylabel("|H| [kine/V]")
    ax_m.set_title(
        "command voltage → shaker relative velocity (band of the fit shaded)", fontsize=9
    )
    ax_m.legend(loc="lower left", fontsize=8)
    ax_p.set_ylabel("phase of −H [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.set_xlim(f[0], f[-1])
    ax_z.plot(poles.real, poles.imag, "x", ms=9, mew=2, color="C0", label="poles")
    ax_z.plot(zeros.real, zeros.imag, "o", ms=8, mfc="none", color="C3", label="zeros")
    ax_z.axhline(0.0, color="0.5", lw=0.8)
    ax_z.axvline(0.0, color="0.5", lw=0.8)
    ax_z.set_xlabel("Re s [rad/s]")
    ax_z.set_ylabel("Im s [rad/s]")
    ax_z.set_title("poles and zeros of Eq. (4.7)", fontsize=9)
    ax_z.legend(loc="center", bbox_to_anchor=(0.45, 0.62), fontsize=8)
    ax_z.grid(alpha=0.3)
    ax_s.plot(t_c, y_c, "-", color="C0", label="continuous")
    ax_s.plot(t_d, y_d, "--", color="C1", label="ZOH, 1 ms")
    ax_s.axhline(EQ_4_7_NUM[-1] / EQ_4_7_DEN[-1], color="0.5", lw=0.8, ls=":")
    ax_s.set_xlim(-0.01, 0.6)
    ax_s.set_xlabel("time after a 1 V step [s]")
    ax_s.set_ylabel("velocity [kine]")
    ax_s.set_title("step response: jump of D, wrong-way swing", fontsize=9)
    ax_s.legend(loc="upper right", fontsize=8)
    ax_s.grid(alpha=0.3)
    fig.suptitle("IFDL shaker in velocity-control mode, 000 §4.4.1 Eq. (4.7)", fontsize=10)
    fig.tight_layout()
    return _save(fig, "plants_shaker_bode.png")


# --------------------------------------------------------------------------- tuning
def check_tuning() -> PIDGains:
    """Re-run the §5.3 tuning of ``hybridlab tune`` and compare with :data:`TUNED`."""
    if not RECORDS.is_dir():
        print(f"tuning: {RECORDS} is absent, using the quoted tuned gains without re-tuning")
        return TUNED
    test = load_test(EXAMPLES / "ifdl_sdof_elcentro.toml")
    result = run_virtual(test.method, test.n_steps)
    command = result["shaker_velocity_command"][0]
    tuned = tune_shaker_gains(
        command,
        result.dt,
        min_gain_margin_db=2.5,
        max_evaluations=120,
        reference="raw",
        max_peak_db=6.0,
        lab=tuning_lab(result.dt, test.method.side),
    )
    g = tuned.gains
    print(
        f"tuning: {tuned.evaluations} simulations, error std "
        f"{tuned.initial_error_std * KINE:.3f} -> {tuned.velocity_error_std * KINE:.3f} kine"
    )
    for name in ("kg2", "kp", "ki", "kd", "kdi"):
        quoted, now = float(getattr(TUNED, name)), float(getattr(g, name))
        print(f"  {name} = {now:.6g} (quoted {quoted:.6g}, ratio {now / quoted:.6f})")
    return TUNED


def figure_tuning_response() -> Path:
    """|H_io| and phase, and H_io/P, for Table 5.2 and the tuned gains; analytic and Welch."""
    check_tuning()
    dt = 1e-3
    sets = {"Table 5.2": PIDGains.table_5_2(), "tuned (§5.3 search)": TUNED}
    grid = np.geomspace(0.1, 0.45 / dt, 4000)  # the band of the tuner's peak limit
    for name, gains in sets.items():
        rep = stability_report(gains, dt)
        peak = np.abs(closed_loop_response(grid, gains, dt))
        print(
            f"tuning: {name}: peak |H_io| {_db(peak.max()):.2f} dB at "
            f"{grid[peak.argmax()]:.2f} Hz (0.1 Hz to 0.45/dt)"
        )
        h1 = complex(closed_loop_response(np.array([1.0]), gains, dt)[0])
        t1 = complex(tracking_response(np.array([1.0]), gains, dt)[0])
        print(
            f"tuning: {name}: ρ = {rep.max_pole_modulus:.5f}, GM {rep.gain_margin_db:.2f} dB at "
            f"{rep.phase_crossover_hz:.2f} Hz, PM {rep.phase_margin_deg:.1f} deg; 1 Hz: H_io "
            f"{_db(h1):.2f} dB {np.degrees(np.angle(h1)):.1f} deg, H_io/P {_db(t1):.2f} dB "
            f"{np.degrees(np.angle(t1)):.1f} deg"
        )

    # the closed-loop white-noise run of examples/ifdl_compensation_frf.toml, both gain sets
    test = load_test(EXAMPLES / "ifdl_compensation_frf.toml")
    base = test.method
    gains = PIDGains.stack(list(sets.values()))
    method = ShakerCharacterisation(
        base.lab,
        base.command_signal[0],
        base.dt,
        compensator=ShakerCompensator(gains, dt),
        batch=2,
    )
    result = run_virtual(method, method.n_steps)
    command = result["shaker_velocity_command"][0]
    velocity = result["shaker_relative_velocity"]
    sos, gain = chebyshev_bandpass(1.0 / dt)
    prefiltered = gain * scipy.signal.sosfilt(sos, command)
    nperseg = round(10.0 / dt)  # as `hybridlab frf`
    est_io = [estimate_frf(command, velocity[i], dt, nperseg=nperseg) for i in range(2)]
    est_tr = [estimate_frf(prefiltered, velocity[i], dt, nperseg=nperseg) for i in range(2)]
    for i, name in enumerate(sets):
        h = est_io[i].at(np.array([1.0]))[0]
        p = np.degrees(est_io[i].phase_at(np.array([1.0]))[0])
        print(f"  Welch {name}: H_io(1 Hz) {_db(h):.2f} dB, {p:.1f} deg")

    f = np.geomspace(0.1, 20.0, 800)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    cont = continuous_closed_loop_response(f, PIDGains.table_5_2())
    for i, (name, g) in enumerate(sets.items()):
        color = f"C{i}"
        h_io = closed_loop_response(f, g, dt)
        h_tr = tracking_response(f, g, dt)
        for col, (h, est) in enumerate(((h_io, est_io[i]), (h_tr, est_tr[i]))):
            axes[0, col].semilogx(f, _db(h), "-", color=color, label=f"{name}, analytic")
            axes[1, col].semilogx(f, _phase_at_1hz(f, np.degrees(np.angle(h))), "-", color=color)
            band = (est.frequency >= 0.2) & (est.frequency <= 6.0)
            fe = est.frequency[band]
            axes[0, col].semilogx(
                fe, _db(est.response[band]), ".", ms=3, color=color, label=f"{name}, Welch"
            )
            axes[1, col].semilogx(
                fe, _phase_at_1hz(fe, est.phase_deg()[band]), ".", ms=3, color=color
            )
    axes[0, 0].semilogx(f, _db(cont), ":", color="0.3", lw=1.2, label="Table 5.2, Eq. (4.8) in s")
    axes[1, 0].semilogx(f, _phase_at_1hz(f, np.degrees(np.angle(cont))), ":", color="0.3", lw=1.2)
    for col in range(2):
        axes[0, col].plot([1.0], [-2.0], "k*", ms=9, label="000 §5.5.3: −2 dB, 10° lag")
        axes[1, col].plot([1.0], [-10.0], "k*", ms=9)
        axes[0, col].set_ylim(-14.0, 12.0)
        axes[1, col].set_ylim(-400.0, 120.0)
        axes[1, col].set_xlabel("frequency [Hz]")
        for row in range(2):
            axes[row, col].axvline(1.0, color="0.6", lw=0.7, ls="--")
            axes[row, col].grid(alpha=0.3, which="both")
    axes[0, 0].set_title("$H_{io}$: velocity command → realised velocity", fontsize=9)
    axes[0, 1].set_title("$H_{io}/P$: pre-filtered command → realised velocity", fontsize=9)
    axes[0, 0].set_ylabel("gain [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 0].legend(loc="lower left", fontsize=7)
    axes[1, 0].set_xlim(0.1, 20.0)
    fig.suptitle(
        "Compensated shaker loop of 000 Fig. 4.20 on Eq. (4.7), 1 ms; Welch: "
        "examples/ifdl_compensation_frf.toml (0.2–6 Hz noise, 5 kine RMS, 120 s)",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, "tuning_loop_response.png")


# --------------------------------------------------------------------------- analysis
def figure_delay_transfer() -> Path:
    """Eq. (3.17) displacement transfer for four delays at the §3.5 parameters; Hr."""
    model = IFDLDelayModel.seed_section_3_5()
    f = np.geomspace(0.1, 5.0, 3000)
    s = 2j * np.pi * f
    delays = (0.0, 0.01, 0.05, 0.1)
    fig, (ax_h, ax_r) = plt.subplots(1, 2, figsize=(11, 4.6))
    print("analysis: Eq. (3.17) at the §3.5 parameters (α = 10, m_a = 248.53 t)")
    for i, d in enumerate(delays):
        h = transfer_with_delay(model, s, d)
        j = int(np.argmax(np.abs(h)))
        at_slab = abs(transfer_with_delay(model, 2j * np.pi * 0.55, d))
        print(
            f"  δt = {d:4.2f} s: peak {abs(h[j]):.4f} s² at {f[j]:.3f} Hz; "
            f"|H| at 0.55 Hz {at_slab:.4f} s²"
        )
        ax_h.loglog(f, np.abs(h), color=f"C{i}", label=f"δt = {d:g} s")
        if d > 0:
            ax_r.semilogx(
                f, np.abs(ratio_exact(model, s, d)), color=f"C{i}", label=f"δt = {d:g} s"
            )
            ax_r.semilogx(f, np.abs(ratio_first_order(model, s, d)), "--", color=f"C{i}", lw=1.0)
    for ax in (ax_h, ax_r):
        ax.axvline(0.55, color="0.5", lw=0.8, ls=":")
        ax.axvline(1.0, color="0.5", lw=0.8, ls="-.")
        ax.grid(alpha=0.3, which="both")
        ax.set_xlabel("frequency [Hz]")
        ax.set_xlim(f[0], f[-1])
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks([0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    ax_h.set_ylabel("|X_s / Z̈| [s²] (= cm/gal)")
    ax_h.set_title("Eq. (3.17): ground acceleration → slab displacement", fontsize=9)
    ax_h.legend(loc="lower left", fontsize=8)
    for x, text in ((0.56, "slab 0.55 Hz"), (1.03, "structure 1.0 Hz")):
        ax_h.text(x, 0.04, text, fontsize=8, rotation=90, color="0.3",
                  transform=ax_h.get_xaxis_transform())  # fmt: skip
    ax_r.set_ylabel("|Hr| = |H_w/o / H_w/| [–]")
    ax_r.set_yscale("log")
    ax_r.set_title("Eq. (3.19) exact (solid) and Eq. (3.21) first order (dashed)", fontsize=9)
    ax_r.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        "Force-delay effect, 000 §3.5: slab of Table 4.1, γ = 1.8182, α = 10 "
        "(m_a = 248.53 t), ζ = 0, C_D = 200 kN·s/m",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, "analysis_delay_transfer.png")


def figure_feasibility() -> Path | None:
    """Peaks against the El Centro NS level with the Table 5.1 limits (Fig. 5.6 style)."""
    if not RECORDS.is_dir():
        print(f"analysis: {RECORDS} is absent, feasibility figure skipped")
        return None
    test = load_test(EXAMPLES / "ifdl_sdof_elcentro.toml")
    levels = np.linspace(5.0, 100.0, 20) / GAL  # as `hybridlab feasibility`
    feas = feasibility_sweep(test.method, levels)
    units = {
        "slab_stroke": (CM, "slab stroke [cm]"),
        "shaker_stroke": (CM, "shaker stroke, drift removed [cm]"),
        "shaker_velocity": (KINE, "shaker relative velocity [kine]"),
        "motor_force": (KN, "motor force [kN]"),
    }
    print(
        f"analysis: feasibility, max level {feas.max_level * GAL:.2f} gal ({feas.binding}); "
        + ", ".join(f"{k} {v * GAL:.2f} gal" for k, v in feas.level_at_limit.items())
    )
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for ax, name in zip(axes.ravel(), CONSTRAINTS, strict=True):
        scale, label = units[name]
        ax.plot(feas.levels * GAL, feas.peaks[name] * scale, "o-", ms=3.5, color="C0")
        ax.axhline(feas.limits[name] * scale, color="C3", ls="--", lw=1.2, label="Table 5.1 limit")
        at = feas.level_at_limit[name]
        if np.isfinite(at) and at <= levels[-1]:
            ax.axvline(at * GAL, color="C3", ls=":", lw=1.0)
            right = at * GAL > 80.0
            ax.text(
                at * GAL + (-1.0 if right else 1.0),
                feas.limits[name] * scale * 0.1,
                f"{at * GAL:.1f} gal",
                fontsize=8,
                ha="right" if right else "left",
            )
        ax.axvline(30.0, color="0.4", lw=0.8, ls="-.", label="Table 5.6: 30 gal")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0.0)
    for ax in axes[1]:
        ax.set_xlabel("peak ground acceleration [gal]")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    fig.suptitle(
        "Feasibility sweep, SDOF of Table 5.5 + Eq. (4.6) damper, El Centro NS, ideal lab; "
        f"largest level {feas.max_level * GAL:.1f} gal ({feas.binding.replace('_', ' ')})",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, "analysis_feasibility_elcentro.png")


def main() -> None:
    """Write every figure."""
    figure_shaker_bode()
    figure_tuning_response()
    figure_delay_transfer()
    figure_feasibility()


if __name__ == "__main__":
    main()
