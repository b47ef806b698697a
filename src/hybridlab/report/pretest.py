"""The one-page report of ``hybridlab check`` (:mod:`hybridlab.analysis.pretest`).

One self-contained HTML page (:data:`hybridlab.outputs.REPORT_PAGE`, the figure embedded as
a ``data:`` URI and also written beside it as ``frf.png``): the verdict and every failed
item first, then the sensors at rest, the identified gain and delay against the test
file's model, the compensator's range and what was played.
"""

from __future__ import annotations

import base64
import hashlib
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from hybridlab import __version__
from hybridlab.analysis.pretest import MIN_COHERENCE, CheckReport
from hybridlab.outputs import REPORT_GENERATOR, REPORT_PAGE
from hybridlab.report.html import _CSS, _e, _table

FIGURE = "frf.png"
"""The FRF figure written beside the page."""


def _q(value: float | None, scale: float = 1.0, digits: str = ".4g") -> str:
    return "—" if value is None or not np.isfinite(value) else format(value * scale, digits)


def frf_figure(report: CheckReport, path: Path) -> Path:
    """Gain (dB) and phase delay (ms) of the lab and of its model over the band (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybridlab.identify import phase_delay

    lo, hi = report.settings.band
    fig, (ax_gain, ax_delay) = plt.subplots(2, 1, figsize=(8.0, 5.0), sharex=True)
    for frf, label, style in ((report.frf, "lab", "-"), (report.model_frf, "model", "--")):
        if frf is None:
            continue
        f = frf.frequency
        keep = (f >= max(lo, 2 * f[0])) & (f <= hi)
        sign = -1.0 if frf.response[np.argmax(keep)].real < 0 else 1.0
        oriented = type(frf)(f, sign * frf.response, frf.coherence)
        ax_gain.semilogx(f[keep], frf.magnitude_db()[keep], style, label=label)
        ax_delay.semilogx(f[keep], 1e3 * phase_delay(oriented, f[keep]), style, label=label)
    for p in report.points:
        mark = "o" if p.coherence >= MIN_COHERENCE else "x"
        ax_gain.semilogx(p.frequency, p.gain_db, mark, color="k")
        ax_delay.semilogx(p.frequency, 1e3 * p.delay, mark, color="k")
    unit = f"{report.response.unit}/{report.drive.unit}"
    ax_gain.set_ylabel(f"gain (dB of {unit})")
    ax_delay.set_ylabel("phase delay (ms)")
    ax_delay.set_xlabel("frequency (Hz)")
    ax_gain.set_title(f"{report.response.name} / {report.drive.name}")
    for ax in (ax_gain, ax_delay):
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[1]:  # no curve when no FRF could be estimated
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def render_check(report: CheckReport, test_file: Path, figure: Path) -> str:
    """The HTML page of a check."""
    s = report.settings
    verdict = "PASSED" if report.passed else f"FAILED ({len(report.failures)} items)"
    colour = "#1a7f37" if report.passed else "crimson"
    items = "".join(f"<li>{_e(f)}</li>" for f in report.failures)
    notes = "".join(f"<li>{_e(n)}</li>" for n in report.notes)
    digest = hashlib.sha256(test_file.read_bytes()).hexdigest() if test_file.is_file() else "—"
    rest_rows = []
    for c in report.channels:
        limits = ", ".join(f"{n} {v:g}" for n, v in c.limits) or "—"
        rest_rows.append(
            [
                ("key", _e(c.name)),
                ("", _e(c.unit)),
                ("num", _q(c.offset)),
                ("num", _q(c.noise_rms)),
                ("num", _q(c.expected_noise)),
                ("num", _q(c.stated_noise)),
                ("num", _q(c.resolution)),
                ("num", _q(c.drift)),
                ("num", _q(c.peak)),
                ("", _e(limits)),
            ]
        )
    rest = _table(
        [
            ("", "channel"),
            ("", "unit"),
            ("num", "offset"),
            ("num", "noise RMS"),
            ("num", "expected RMS"),
            ("num", "sensor noise"),
            ("num", "A/D step"),
            ("num", "drift (/s)"),
            ("num", "peak |reading|"),
            ("", "limits"),
        ],
        rest_rows,
    )
    point_rows = [
        [
            ("num", f"{p.frequency:.3g}"),
            ("num", f"{p.coherence:.3f}"),
            ("num", _q(p.gain_db, digits=".2f")),
            ("num", _q(p.model_gain_db, digits=".2f")),
            ("num", _q(p.gain_mismatch, digits="+.2f")),
            ("num", _q(p.delay, 1e3, ".2f")),
            ("num", _q(p.model_delay, 1e3, ".2f")),
            ("num", _q(p.delay_mismatch, 1e3, "+.2f")),
        ]
        for p in report.points
    ]
    points = _table(
        [
            ("num", "f (Hz)"),
            ("num", "coherence"),
            ("num", "gain (dB)"),
            ("num", "model (dB)"),
            ("num", "mismatch (dB)"),
            ("num", "delay (ms)"),
            ("num", "model (ms)"),
            ("num", "mismatch (ms)"),
        ],
        point_rows,
    )
    handled = (
        f"{report.compensated[0] * 1e3:.2f} to {report.compensated[1] * 1e3:.2f} ms"
        if report.compensated
        else "not judged"
    )
    image = base64.b64encode(figure.read_bytes()).decode()
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
{REPORT_GENERATOR} {_e(__version__)}">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Pre-test check of {_e(test_file.name)}</title><style>{_CSS}</style></head><body>
<h1>Pre-test check of {_e(test_file.name)}</h1>
<p style="font-size:1.3em;color:{colour}"><strong>{_e(verdict)}</strong></p>
{f"<ul>{items}</ul>" if items else ""}
<p>{_e(report.title)}; physical side <code>{_e(report.side_type)}</code>, dt =
{report.dt * 1e3:g} ms. Test file SHA-256 <code>{_e(digest)}</code>; hybridlab
{_e(__version__)}; {datetime.now(UTC).isoformat(timespec="seconds")}.</p>
<h2>Sensors at rest ({s.rest_time:g} s)</h2>
<p>Offset = mean; noise RMS and drift from the least-squares line through the readings;
expected RMS = the model's sensor noise read through its A/D. A reading beyond
{100 * s.fraction:g} % of a limit on its channel, or at the sensor's full scale, fails.</p>
{rest}
<h2>Transfer system: {_e(report.drive.name)} → {_e(report.response.name)}</h2>
<p>Band-limited white noise {s.band[0]:g} to {s.band[1]:g} Hz, RMS
{report.amplitude:.4g} {_e(report.drive.unit)} (seed {s.seed}), {s.identification_time:g} s;
the run trips at {100 * s.fraction:g} % of every limit. Welch H1 estimate; delay = phase
delay −∠H/(2πf). Judged where the coherence is at least {MIN_COHERENCE:g}: gain within
{s.max_gain_mismatch:g} dB and delay within {s.max_delay_mismatch * 1e3:g} ms of the test
file's model.</p>
{points}
<p>Delay (mean over the judged frequencies): <strong>{_q(report.delay, 1e3, ".2f")} ms</strong>;
model {_q(report.model_delay, 1e3, ".2f")} ms. Compensator: {_e(report.compensator)};
handles {_e(handled)}.</p>
<figure><img src="data:image/png;base64,{image}" alt="gain and phase delay of the lab and
its model"><figcaption>Gain and phase delay; dots: the judged frequencies, crosses: below
the coherence threshold.</figcaption></figure>
{f"<h2>Notes</h2><ul>{notes}</ul>" if notes else ""}
</body></html>
"""


def write_check_report(report: CheckReport, folder: Path, test_file: Path) -> Path:
    """Write the page and its figure into ``folder``; returns the page."""
    folder.mkdir(parents=True, exist_ok=True)
    figure = frf_figure(report, folder / FIGURE)
    page = folder / REPORT_PAGE
    page.write_text(render_check(report, test_file, figure), encoding="utf-8")
    return page
