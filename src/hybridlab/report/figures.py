"""Figures of a run (matplotlib, PNG), labelled in the units of the seed documents."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hybridlab.engine.result import Result
from hybridlab.errors import DataFileError
from hybridlab.identify import FRF, FittedTF
from hybridlab.signals import fourier_amplitude_spectrum

# (signal, scale to display unit, display unit)
_DISPLAY = {
    "m": (1e2, "cm"),
    "m/s": (1e2, "kine (cm/s)"),
    "m/s^2": (1e2, "gal (cm/s²)"),
    "N": (1e-3, "kN"),
    "A": (1.0, "A"),
    "V": (1.0, "V"),
}


def _display(result: Result, name: str, b: int) -> tuple[np.ndarray, str]:
    scale, unit = _DISPLAY.get(result.units.get(name, ""), (1.0, result.units.get(name, "")))
    return result[name][b] * scale, unit


def _pairs(result: Result) -> list[tuple[str, str, str]]:
    """(title, structure signal, slab signal) for the replicated response."""
    return [
        ("displacement", "structure_displacement", "slab_displacement"),
        ("velocity", "structure_velocity", "slab_velocity"),
        ("acceleration", "structure_acceleration", "slab_acceleration"),
    ]


def plot_time_histories(result: Result, path: Path, b: int = 0) -> Path:
    """Displacement, velocity, acceleration (structure target vs slab) and forces vs time."""
    t = result.time
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for ax, (title, target, slab) in zip(axes[:3], _pairs(result), strict=True):
        y, unit = _display(result, target, b)
        ax.plot(t, y, label="structure at the damper (target)", lw=1.2)
        y, _ = _display(result, slab, b)
        ax.plot(t, y, "--", label="slab (realised)", lw=1.0)
        ax.set_ylabel(f"{title} [{unit}]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    for name, label in (("damper_force", "damper force"), ("shaker_force", "shaker force")):
        y, unit = _display(result, name, b)
        axes[3].plot(t, y, label=label, lw=1.0)
    axes[3].set_ylabel(f"force [{unit}]")
    axes[3].set_xlabel("time [s]")
    axes[3].legend(loc="upper right", fontsize=8)
    axes[3].grid(alpha=0.3)
    fig.suptitle("Time histories")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_hysteresis(result: Result, path: Path, b: int = 0) -> Path:
    """Damper force against stroke and against stroke velocity."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    f, f_unit = _display(result, "damper_force", b)
    x, x_unit = _display(result, "slab_displacement", b)
    v, v_unit = _display(result, "slab_velocity", b)
    axes[0].plot(x, f, lw=0.8)
    axes[0].set_xlabel(f"stroke [{x_unit}]")
    axes[1].plot(v, f, lw=0.8, color="C1")
    axes[1].set_xlabel(f"stroke velocity [{v_unit}]")
    for ax in axes:
        ax.set_ylabel(f"damper force [{f_unit}]")
        ax.grid(alpha=0.3)
    fig.suptitle("Damper hysteresis")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fourier_spectra(result: Result, path: Path, b: int = 0, f_max: float = 10.0) -> Path:
    """Fourier amplitude spectra of the target and realised responses."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for ax, (title, target, slab) in zip(axes, _pairs(result), strict=True):
        for name, style, label in ((target, "-", "structure (target)"), (slab, "--", "slab")):
            y, unit = _display(result, name, b)
            freq, amp = fourier_amplitude_spectrum(y, result.dt)
            keep = freq <= f_max
            ax.plot(freq[keep], amp[keep], style, label=label, lw=1.0)
        ax.set_ylabel(f"{title} [{unit}·s]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    fig.suptitle("Fourier amplitude spectra")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_shaker(result: Result, path: Path, b: int = 0) -> Path:
    """Shaker relative velocity: command against realisation."""
    t = result.time
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for name, style in (("shaker_velocity_command", "-"), ("shaker_relative_velocity", "--")):
        y, unit = _display(result, name, b)
        ax.plot(t, y, style, label=name.replace("_", " "), lw=1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"shaker relative velocity [{unit}]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_FIGURES = (
    ("time_histories.png", plot_time_histories, ("structure_displacement", "slab_displacement")),
    ("hysteresis.png", plot_hysteresis, ("damper_force", "slab_displacement")),
    ("fourier_spectra.png", plot_fourier_spectra, ("structure_displacement", "slab_velocity")),
    ("shaker_velocity.png", plot_shaker, ("shaker_velocity_command", "shaker_relative_velocity")),
)


def write_figures(result: Result, directory: Path, b: int = 0) -> list[Path]:
    """Write the standard figures whose signals the result has; return their paths."""
    if not 0 <= b < result.batch:
        raise DataFileError(f"batch member {b}: the result has members 0 to {result.batch - 1}")
    directory.mkdir(parents=True, exist_ok=True)
    return [
        plot(result, directory / name, b)
        for name, plot, needs in _FIGURES
        if all(n in result.signals for n in needs)
    ]


def plot_bode(
    frf: FRF, path: Path, input_name: str, output_name: str, fit: FittedTF | None = None
) -> Path:
    """Bode plot (gain in dB, phase in degrees, coherence) of an estimated FRF."""
    f = frf.frequency
    h = np.atleast_2d(frf.response)[0]
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].semilogx(f, 20 * np.log10(np.abs(h)), label="estimate (H1)")
    axes[1].semilogx(f, np.degrees(np.atleast_2d(frf.phase_rad())[0]), label="estimate (H1)")
    if fit is not None:
        hf = fit.response(f)
        axes[0].semilogx(f, 20 * np.log10(np.abs(hf)), "--", label="fitted")
        axes[1].semilogx(f, np.degrees(np.unwrap(np.angle(hf))), "--", label="fitted")
    axes[2].semilogx(f, np.atleast_2d(frf.coherence)[0])
    axes[0].set_ylabel("gain [dB]")
    axes[1].set_ylabel("phase [deg]")
    axes[2].set_ylabel("coherence [–]")
    axes[2].set_xlabel("frequency [Hz]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{output_name} / {input_name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
