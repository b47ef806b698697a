"""A one-page HTML report of a run: summary, Table 5.4 indices and the figures."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from hybridlab.analysis.indices import INDEX_DESCRIPTIONS, INDEX_UNITS, table_5_4_indices
from hybridlab.engine.result import Result
from hybridlab.report.figures import write_figures


def write_report(result: Result, directory: Path, source: str = "") -> Path:
    """Write ``index.html`` and its figures into ``directory``; return the page's path."""
    figures = write_figures(result, directory)
    indices = table_5_4_indices(result)
    rows = "\n".join(
        f"<tr><td>{name}</td><td>{float(np.asarray(v)[0]):.4g}</td><td>{INDEX_UNITS[name]}</td>"
        f"<td>{INDEX_DESCRIPTIONS[name]}</td></tr>"
        for name, v in indices.items()
    )
    events = (
        "".join(
            f"<li>{e.time:.3f} s — {html.escape(e.kind)}: {html.escape(e.message)}</li>"
            for e in result.events
        )
        or "<li>none</li>"
    )
    images = "\n".join(
        f'<figure><img src="{p.name}" alt="{p.stem}"><figcaption>{p.stem.replace("_", " ")}'
        "</figcaption></figure>"
        for p in figures
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>hybridlab report {html.escape(source)}</title>
<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}
img{{max-width:100%}}pre{{background:#f4f4f4;padding:1em;overflow:auto}}</style></head>
<body><h1>hybridlab — {html.escape(result.method)} test {html.escape(source)}</h1>
<p>{result.n_steps} samples at dt = {result.dt * 1e3:g} ms ({result.n_steps * result.dt:.2f} s),
batch {result.batch}; run time {result.timing.get("wall_time", float("nan")):.2f} s.</p>
<h2>Evaluation indices (000 Table 5.4, batch member 0)</h2>
<table><tr><th>index</th><th>value</th><th>unit</th><th>description</th></tr>
{rows}</table>
<h2>Events</h2><ul>{events}</ul>
<h2>Figures</h2>{images}
<h2>Configuration (resolved, SI)</h2><pre>{html.escape(result.config)}</pre>
</body></html>
"""
    path = directory / "index.html"
    path.write_text(page, encoding="utf-8")
    return path
