"""A self-contained HTML report of a run: one file, figures embedded as ``data:`` URIs.

The page holds what a reader needs to judge and repeat the run, without the result file:

* provenance: report date, hybridlab version (of the report and of the run), result file name
  and SHA-256, the test file name and the SHA-256 of its text when the result stores them
  (``Result.attributes`` keys ``source_file``, ``source_text``, ``source_sha256``);
* the evaluation indices of 000 Table 5.4 for every batch member, with mean and standard
  deviation over the batch, and the errors against a reference run when one is given;
* events with their times, and the timing of the run;
* the standard figures (:func:`hybridlab.report.figures.write_figures`) as base64 PNGs;
* the configuration as the user wrote it (when stored) and as resolved (SI units).

Every text is escaped with :func:`html.escape`; the layout never overflows horizontally
(images at most 100 % wide, tables in scrolling boxes, ``pre`` wrapped).
"""

from __future__ import annotations

import base64
import hashlib
import html
import os
import tempfile
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from hybridlab import __version__
from hybridlab.analysis import criteria as criteria_sets
from hybridlab.analysis.criteria import CriteriaSet
from hybridlab.analysis.indices import relative_errors
from hybridlab.catalogue import catalogue_note
from hybridlab.engine.result import Result
from hybridlab.engine.timing_verdict import TimingVerdict
from hybridlab.errors import DataFileError, HybridlabError
from hybridlab.outputs import REPORT_GENERATOR
from hybridlab.report.figures import write_figures

_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;line-height:1.4;
  max-width:1100px;margin:0 auto;padding:1em;color:#222;overflow-wrap:anywhere}
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ddd}
img{max-width:100%;height:auto;display:block}
figure{margin:1em 0}figcaption{color:#555;font-size:.9em}
.scroll{max-width:100%;overflow-x:auto;margin:.5em 0}
table{border-collapse:collapse;font-size:.92em}
td,th{border:1px solid #ccc;padding:3px 8px;vertical-align:top;overflow-wrap:normal}
th{background:#f2f2f2;text-align:left}
td.num,th.num{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}
td.key{white-space:nowrap;font-family:ui-monospace,monospace}
td.label{white-space:nowrap}
td.text{overflow-wrap:anywhere;min-width:16em}
td.mono{font-family:ui-monospace,monospace;overflow-wrap:anywhere;min-width:12em}
pre{background:#f6f6f6;padding:.8em;white-space:pre-wrap;overflow-wrap:anywhere;
  max-width:100%;font-size:.88em}
code{overflow-wrap:anywhere}
.note{color:#555;font-size:.9em}
""".strip()

_MAX_EVENTS = 500
"""Events listed one by one; the rest are counted."""

_TIMING_LABELS = {
    "wall_time": ("wall-clock time of the run", "s"),
    "ticks": ("ticks run", ""),
    "member_ticks": ("ticks run × batch members", ""),
    "record_every": ("ticks between recorded samples", ""),
    "overruns": ("ticks that ended after the next deadline", ""),
    "kept_real_time": ("1: the run kept real time under the criterion below, 0: it did not", ""),
    "longest_overrun": ("longest time a tick ended after the next deadline", "s"),
    "max_overrun_fraction": ("criterion: largest share of ticks that may overrun", ""),
    "max_overrun_length": ("criterion: longest overrun allowed", "s"),
}


def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _num(value: float) -> str:
    v = float(value)
    return "NaN" if np.isnan(v) else f"{v:.4g}"


def _sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _stored_version(path: Path | None) -> str:
    """The ``hybridlab_version`` attribute of a result file ('' when unknown)."""
    if path is None or not path.is_file():
        return ""
    try:
        with h5py.File(path, "r") as h5:
            return str(h5.attrs.get("hybridlab_version", ""))
    except OSError:
        return ""


def _cls(name: str) -> str:
    return f' class="{name}"' if name else ""


def _table(header: Sequence[tuple[str, str]], rows: Sequence[Sequence[tuple[str, str]]]) -> str:
    """A table in a scrolling box; cells are ``(css class, escaped html)``."""
    head = "".join(f"<th{_cls(c)}>{h}</th>" for c, h in header)
    body = "\n".join(
        "<tr>" + "".join(f"<td{_cls(c)}>{v}</td>" for c, v in row) + "</tr>" for row in rows
    )
    return (
        f'<div class="scroll"><table><thead><tr>{head}</tr></thead>\n'
        f"<tbody>{body}</tbody></table></div>"
    )


def _member_header(batch: int) -> list[tuple[str, str]]:
    if batch == 1:
        return [("num", "value")]
    return [("num", f"member {b}") for b in range(batch)]


def _stats(values: np.ndarray) -> list[tuple[str, str]]:
    """Mean and (population) standard deviation cells."""
    return [("num", _num(np.mean(values))), ("num", _num(np.std(values)))]


def indices_table(indices: Mapping[str, np.ndarray], criteria: CriteriaSet) -> str:
    """The criteria values, one column per batch member; mean and std columns for a batch.

    The columns are index, unit, mean and std (batches only), the members, description.
    """
    batch = max((np.asarray(v).size for v in indices.values()), default=1)
    header = [("", "index"), ("", "unit")]
    if batch > 1:
        header += [("num", "mean"), ("num", "std")]
    header += [*_member_header(batch), ("", "description")]
    rows = []
    for name, values in indices.items():
        v = np.asarray(values, dtype=float).reshape(-1)
        row = [("key", _e(name)), ("key", _e(criteria.units.get(name, "")))]
        if batch > 1:
            row += _stats(v)
        row += [("num", _num(x)) for x in v]
        row.append(("label", _e(criteria.descriptions.get(name, ""))))
        rows.append(row)
    return _table(header, rows)


def reference_table(
    indices: Mapping[str, np.ndarray],
    reference: Mapping[str, np.ndarray],
    criteria: CriteriaSet,
) -> str:
    """Reference values and relative errors (%) per index and batch member.

    The columns are index, unit, mean and std of the error over the batch (batches only),
    the reference value (one column a reference member), the error of each member. The last
    row is the mean error over the indices.

    Raises
    ------
    HybridlabError
        When both runs are batches of different sizes.
    """
    batch = max((np.asarray(v).size for v in indices.values()), default=1)
    ref_batch = max((np.asarray(v).size for v in reference.values()), default=1)
    if ref_batch not in (1, batch):
        raise HybridlabError(
            f"--reference: the reference has {ref_batch} batch members, the result {batch}; "
            "expected one member or as many as the result"
        )
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero reference: inf or NaN
        raw = relative_errors(
            {k: np.asarray(v, float) for k, v in indices.items()},
            {k: np.asarray(v, float) for k, v in reference.items()},
        )
    errors = {k: np.broadcast_to(np.asarray(v).reshape(-1), (batch,)) for k, v in raw.items()}
    header = [("", "index"), ("", "unit")]
    if batch > 1:
        header += [("num", "mean error %"), ("num", "std error %")]
    if ref_batch == 1:
        header.append(("num", "reference"))
    else:
        header += [("num", f"reference {b}") for b in range(ref_batch)]
    if batch == 1:
        header.append(("num", "error %"))
    else:
        header += [("num", f"error % {b}") for b in range(batch)]
    rows = []
    for name in indices:
        row = [("key", _e(name)), ("key", _e(criteria.units.get(name, "")))]
        if name in errors:
            err = errors[name]
            if batch > 1:
                row += _stats(err)
            row += [("num", _num(x)) for x in np.asarray(reference[name], float).reshape(-1)]
            row += [("num", _num(x)) for x in err]
        else:
            row += [("num", "—")] * (ref_batch + batch + (2 if batch > 1 else 0))
        rows.append(row)
    if errors:
        mean = np.mean(list(errors.values()), axis=0)
        row = [("", "<b>mean</b>"), ("key", "%")]
        if batch > 1:
            row += _stats(mean)
        row += [("num", "")] * ref_batch
        row += [("num", f"<b>{_num(x)}</b>") for x in mean]
        rows.append(row)
    return _table(header, rows)


def _events_html(result: Result) -> str:
    if not result.events:
        return "<p>No events (no limit trips, overruns or instabilities).</p>"
    kinds: dict[str, int] = {}
    for e in result.events:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    summary = ", ".join(f"<code>{_e(k)}</code> × {n}" for k, n in kinds.items())
    rows = [
        [("num", f"{e.time:.4f}"), ("mono", _e(e.kind)), ("text", _e(e.message))]
        for e in result.events[:_MAX_EVENTS]
    ]
    more = len(result.events) - _MAX_EVENTS
    tail = f'<p class="note">… and {more} more events, not listed.</p>' if more > 0 else ""
    table = _table([("num", "time [s]"), ("", "kind"), ("", "message")], rows)
    n = len(result.events)
    return f"<p>{n} event{'s' if n != 1 else ''}: {summary}.</p>{table}{tail}"


def _timing_html(result: Result) -> str:
    rows = []
    for key, value in result.timing.items():
        label, unit = _TIMING_LABELS.get(key, (key.replace("_", " "), ""))
        if unit or not float(value).is_integer():
            shown = _num(value)
        else:
            shown = f"{value:,.0f}"
        rows.append([("key", _e(key)), ("num", _e(shown)), ("key", _e(unit)), ("", _e(label))])
    wall = float(result.timing.get("wall_time", 0.0))
    ticks = float(result.timing.get("member_ticks", result.timing.get("ticks", 0.0)))
    if wall > 0 and ticks > 0:
        rows.append(
            [
                ("key", "rate"),
                ("num", f"{ticks / wall:,.0f}"),
                ("key", "ticks/s"),
                ("", "member ticks per second of wall-clock time"),
            ]
        )
        duration = result.n_ticks * result.dt
        rows.append(
            [
                ("key", "real_time_factor"),
                ("num", f"{duration / wall:.4g}"),
                ("key", "×"),
                ("", "simulated time per second of wall-clock time (all members together)"),
            ]
        )
    if not rows:
        return "<p>The result holds no timing.</p>"
    verdict = TimingVerdict.from_timing(result.timing)
    shown = f'<p class="verdict">{_e(verdict.line())}</p>' if verdict is not None else ""
    return shown + _table([("", "key"), ("num", "value"), ("", "unit"), ("", "meaning")], rows)


def _figures_html(result: Result, member: int) -> str:
    with tempfile.TemporaryDirectory(prefix="hybridlab-report-") as tmp:
        paths = write_figures(result, Path(tmp), member)
        parts = []
        for p in paths:
            data = base64.b64encode(p.read_bytes()).decode("ascii")
            caption = p.stem.replace("_", " ")
            parts.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{_e(caption)}">'
                f"<figcaption>{_e(caption)}</figcaption></figure>"
            )
    which = f'<p class="note">Figures of batch member {member}.</p>' if result.batch > 1 else ""
    return which + "\n".join(parts)


def _provenance_html(
    result: Result, result_path: Path | None, reference_path: Path | None, now: datetime
) -> tuple[str, str]:
    """The provenance table and a note on the user's configuration text."""
    rows: list[list[tuple[str, str]]] = [
        [("label", "report written"), ("mono", _e(now.strftime("%Y-%m-%d %H:%M:%S %Z")))],
        [("label", "hybridlab version (report)"), ("mono", _e(__version__))],
    ]
    stored = _stored_version(result_path)
    if stored:
        rows.append([("label", "hybridlab version (run)"), ("mono", _e(stored))])
    if result_path is not None:
        rows.append([("label", "result file"), ("mono", _e(result_path.name))])
        if result_path.is_file():
            digest = _sha256_file(result_path)
            rows.append([("label", "result file SHA-256"), ("mono", _e(digest))])
            rows.append([("label", "run catalogue"), ("mono", _e(catalogue_note(digest)))])
    attrs = result.attributes
    source_file = attrs.get("source_file")
    source_text = attrs.get("source_text")
    if isinstance(source_file, str) and source_file:
        rows.append([("label", "test file"), ("mono", _e(source_file))])
    sha = attrs.get("source_sha256")
    if not isinstance(sha, str) and isinstance(source_text, str):
        sha = hashlib.sha256(source_text.encode()).hexdigest()
    if isinstance(sha, str) and sha:
        rows.append([("label", "test file text SHA-256"), ("mono", _e(sha))])
    if reference_path is not None:
        rows.append([("label", "reference file"), ("mono", _e(reference_path.name))])
        if reference_path.is_file():
            rows.append(
                [("label", "reference file SHA-256"), ("mono", _e(_sha256_file(reference_path)))]
            )
    if isinstance(source_text, str):
        user = f"<pre>{_e(source_text)}</pre>"
    else:
        user = (
            '<p class="note">The result does not store the test file as written (attribute '
            "<code>source_text</code>); only the resolved configuration below is known.</p>"
        )
    return _table([("", "item"), ("", "value")], rows), user


def render_report(
    result: Result,
    *,
    result_path: str | os.PathLike[str] | None = None,
    reference: Result | None = None,
    reference_path: str | os.PathLike[str] | None = None,
    member: int = 0,
    now: datetime | None = None,
) -> str:
    """The report page of ``result`` as one HTML text (figures embedded).

    Parameters
    ----------
    result
        The run.
    result_path
        Its HDF5 file, for the file name, SHA-256 and the version that wrote it.
    reference
        A reference run: the page then lists the index errors against it (000 Tables 5.7–5.9).
    reference_path
        The reference's file, for its name and SHA-256.
    member
        Batch member of the figures.
    now
        Report date (default: now, UTC).

    Raises
    ------
    DataFileError
        When ``member`` is not a batch member, or a signal the indices need is missing.
    HybridlabError
        When the reference is a batch of another size.
    """
    if not 0 <= member < max(result.batch, 1):
        raise DataFileError(
            f"batch member {member}: the result has members 0 to {result.batch - 1}"
        )
    now = now or datetime.now(UTC)
    rpath = Path(result_path) if result_path is not None else None
    refpath = Path(reference_path) if reference_path is not None else None
    name = rpath.name if rpath is not None else ""
    indices: dict[str, np.ndarray] = {}
    missing = "the set gave no value"
    try:
        criteria = criteria_sets.get(None, result)
    except HybridlabError as err:  # a method without a criteria set
        criteria = CriteriaSet("", "Criteria", lambda r: {}, {}, {})
        missing = str(err)
    else:
        try:
            indices = criteria_sets.evaluate(criteria, result)
        except DataFileError as err:
            missing = str(err)
    reference_values = criteria.compute(reference) if reference is not None and indices else {}
    if reference is not None and reference_values:
        indices.update(criteria_sets.evaluate_twin(criteria, result, reference))
    provenance, user_config = _provenance_html(result, rpath, refpath, now)
    duration = (result.n_steps - 1) * result.dt if result.n_steps else 0.0
    method = result.method or "hybrid"
    batch_note = (
        f" Standard deviations are over the {result.batch} members (population, ddof = 0)."
        if result.batch > 1
        else ""
    )
    sections = [
        f"<h1>hybridlab report — {_e(method)} test {_e(name)}</h1>",
        f"<p>{result.n_steps} samples at dt = {result.dt * 1e3:g} ms ({duration:.2f} s), "
        f"batch of {result.batch} member{'s' if result.batch != 1 else ''}, "
        f"{len(result.events)} event{'s' if len(result.events) != 1 else ''}.</p>",
        "<h2>Provenance</h2>",
        provenance,
        f"<h2>{_e(criteria.title)}</h2>",
        f'<p class="note">{_e(criteria.note)}{batch_note}</p>',
        indices_table(indices, criteria)
        if indices
        else f'<p class="note">Not computed: {_e(missing)}</p>',
    ]
    if reference is not None and indices:
        ref_name = f" {refpath.name}" if refpath is not None else " run"
        sections += [
            f"<h2>Against the reference{_e(ref_name)}</h2>",
            '<p class="note">Error 100·|v − v<sub>ref</sub>| / |v<sub>ref</sub>| in %, '
            "as in 000 Tables 5.7–5.9.</p>",
            reference_table(indices, reference_values, criteria),
        ]
    sections += [
        "<h2>Events</h2>",
        _events_html(result),
        "<h2>Timing</h2>",
        _timing_html(result),
        "<h2>Figures</h2>",
        _figures_html(result, member),
        "<h2>Configuration as written</h2>",
        user_config,
        "<h2>Configuration as resolved (SI units)</h2>",
        f"<pre>{_e(result.config)}</pre>" if result.config else "<p>Not stored.</p>",
    ]
    body = "\n".join(sections)
    title = _e(f"hybridlab report {name}".strip())
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f'{REPORT_GENERATOR} {_e(__version__)}">\n'
        f"<title>{title}</title>\n<style>\n{_CSS}\n</style></head>\n"
        f"<body>\n{body}\n</body></html>\n"
    )


def write_report(
    result: Result,
    directory: str | os.PathLike[str],
    source: str | os.PathLike[str] | None = None,
    *,
    reference: Result | None = None,
    reference_path: str | os.PathLike[str] | None = None,
    member: int = 0,
    now: datetime | None = None,
) -> Path:
    """Write the self-contained page ``index.html`` into ``directory``; return its path.

    ``source`` is the result's HDF5 file (name and SHA-256 on the page); the other
    parameters are those of :func:`render_report`. Nothing but ``index.html`` is written.
    """
    page = render_report(
        result,
        result_path=source,
        reference=reference,
        reference_path=reference_path,
        member=member,
        now=now,
    )
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "index.html"
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(page, encoding="utf-8")
    os.replace(tmp, path)
    return path
