"""The HTML report: one self-contained file, escaped text, batch and reference tables."""

from __future__ import annotations

import hashlib
import html
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from hybridlab import __version__
from hybridlab.analysis.energy import energy_criteria
from hybridlab.analysis.indices import table_5_4_indices
from hybridlab.contracts import Event
from hybridlab.engine.result import Result
from hybridlab.errors import HybridlabError
from hybridlab.report.html import render_report, write_report

ROOT = Path(__file__).resolve().parents[2]
SINE = ROOT / "examples" / "ifdl_sdof_sine.toml"


def hybridlab(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("hybridlab", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "hybridlab.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=600)


class Page(HTMLParser):
    """Every URL-bearing attribute, and the tables as lists of rows of cell texts."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.urls: list[tuple[str, str, str]] = []
        self.tables: list[list[list[str]]] = []
        self._cell: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for key, value in attrs:
            if key in ("src", "href", "srcset", "data", "poster", "action"):
                self.urls.append((tag, key, value or ""))
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)

    def table_with(self, first_header: str, needle: str) -> list[list[str]]:
        for table in self.tables:
            if table and table[0][:1] == [first_header] and needle in table[0]:
                return table
        raise AssertionError(f"no table with header {first_header!r} and column {needle!r}")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A B = 1 run of the sine example and a B = 2 run (two Bingham forces f0_b)."""
    tmp = tmp_path_factory.mktemp("runs")
    single = tmp / "sine.h5"
    proc = hybridlab("run", str(SINE), "-o", str(single))
    assert proc.returncode == 0, proc.stderr
    text = SINE.read_text(encoding="utf-8")
    text = text.replace('type = "gavin"\n', 'type = "gavin"\nf0_b = ["1.0 kN", "1.2 kN"]\n')
    text = text.replace('duration = "10 s"', 'duration = "2 s"')
    assert "f0_b" in text and '"2 s"' in text
    toml = tmp / "sine_batch.toml"
    toml.write_text(text, encoding="utf-8")
    batch = tmp / "batch.h5"
    proc = hybridlab("run", str(toml), "-o", str(batch))
    assert proc.returncode == 0, proc.stderr
    assert "batch 2" in proc.stdout
    return {"single": single, "batch": batch}


@pytest.mark.slow
def test_report_is_one_file_with_data_uris_only(runs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "rep"
    proc = hybridlab("report", str(runs["single"]), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in out.iterdir()] == ["index.html"]
    text = (out / "index.html").read_text(encoding="utf-8")
    page = Page(text)
    images = [u for u in page.urls if u[0] == "img"]
    assert len(images) == 4
    assert all(value.startswith("data:image/png;base64,") for _, _, value in images)
    assert all(value.startswith("data:") for _, _, value in page.urls), page.urls
    # the same on the raw text, whatever the parser thinks an attribute is
    after = [text[m.end() : m.end() + 5] for m in re.finditer(r"(?:src|href)\s*=\s*[\"']?", text)]
    assert after == ["data:"] * len(after) and len(after) == 4
    assert "<link" not in text and "<script" not in text and "url(" not in text
    # provenance
    assert __version__ in text
    assert hashlib.sha256(runs["single"].read_bytes()).hexdigest() in text
    result = Result.load(runs["single"])
    assert all(html.escape(line) in text for line in result.config.splitlines())
    source = result.attributes.get("source_text")
    if isinstance(source, str):
        assert "[specimen]" in text.split("Configuration as written")[1]
    else:
        assert "does not store the test file as written" in text


@pytest.mark.slow
def test_batch_table_has_every_member_mean_and_std(runs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "rep"
    proc = hybridlab("report", str(runs["batch"]), "-o", str(out), "--member", "1")
    assert proc.returncode == 0, proc.stderr
    page = Page((out / "index.html").read_text(encoding="utf-8"))
    table = page.table_with("index", "mean")
    assert table[0] == ["index", "unit", "mean", "std", "member 0", "member 1", "description"]
    batch = Result.load(runs["batch"])
    expected = {**table_5_4_indices(batch), **energy_criteria(batch)}  # the method's, then energy
    assert [row[0] for row in table[1:]] == list(expected)
    for row in table[1:]:
        v = expected[row[0]]
        assert v.shape == (2,)
        shown = [float(x) for x in row[2:6]]
        want = [np.mean(v), np.std(v), v[0], v[1]]
        np.testing.assert_allclose(shown, want, rtol=1e-3, atol=1e-12)
    e_s = expected["E_s"]
    assert e_s[0] != e_s[1]  # the members differ
    assert "Figures of batch member 1" in (out / "index.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_reference_errors_per_member(runs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "rep"
    proc = hybridlab(
        "report", str(runs["batch"]), "-o", str(out), "--reference", str(runs["single"])
    )
    assert proc.returncode == 0, proc.stderr
    text = (out / "index.html").read_text(encoding="utf-8")
    assert f"Against the reference {runs['single'].name}" in text
    table = Page(text).table_with("index", "reference")
    assert table[0][2:] == ["mean error %", "std error %", "reference", "error % 0", "error % 1"]
    ref = table_5_4_indices(Result.load(runs["single"]))
    mine = table_5_4_indices(Result.load(runs["batch"]))
    row = next(r for r in table if r[0] == "E_f")
    np.testing.assert_allclose(float(row[4]), ref["E_f"][0], rtol=1e-3)
    errors = 100 * np.abs(mine["E_f"] - ref["E_f"]) / ref["E_f"]
    shown = [float(x) for x in (row[5], row[6], row[2], row[3])]
    np.testing.assert_allclose(shown, [*errors, np.mean(errors), np.std(errors)], rtol=1e-3)
    assert table[-1][0] == "mean"


@pytest.mark.slow
def test_reference_to_itself_has_zero_errors(runs: dict[str, Path], tmp_path: Path) -> None:
    single = str(runs["single"])
    proc = hybridlab("report", single, "-o", str(tmp_path), "--reference", single)
    assert proc.returncode == 0, proc.stderr
    table = Page((tmp_path / "index.html").read_text(encoding="utf-8")).table_with(
        "index", "error %"
    )
    assert all(float(row[3]) == 0.0 for row in table[1:])


@pytest.mark.slow
def test_bad_member_is_a_one_line_error(runs: dict[str, Path], tmp_path: Path) -> None:
    proc = hybridlab("report", str(runs["single"]), "-o", str(tmp_path), "--member", "3")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "batch member 3" in proc.stderr
    assert not (tmp_path / "index.html").exists()


def _synthetic(batch: int, n: int = 200) -> Result:
    rng = np.random.default_rng(batch)
    names = (
        "slab_displacement",
        "slab_velocity",
        "damper_force",
        "shaker_relative_velocity",
        "shaker_force",
    )
    units = ("m", "m/s", "N", "m/s", "N")
    return Result(
        dt=1e-3,
        signals={k: rng.normal(size=(batch, n)) for k in names},
        units=dict(zip(names, units, strict=True)),
        config='[run]\nmethod = "<ifdl>"\n',
        method="ifdl",
        events=[Event(0.05, "trip<", "stroke > 10 cm & <script>alert(1)</script>")],
        timing={"wall_time": 0.5, "ticks": float(n), "member_ticks": float(n * batch)},
        attributes={"source_file": "a<b>.toml", "source_text": "x = '</pre><script>'\n"},
    )


def test_every_text_is_escaped(tmp_path: Path) -> None:
    text = write_report(_synthetic(3), tmp_path, source=tmp_path / "r&d.h5").read_text("utf-8")
    assert "<script" not in text and "</pre><script>" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "a&lt;b&gt;.toml" in text and "r&amp;d.h5" in text
    assert "trip&lt;" in text and "method = &quot;&lt;ifdl&gt;&quot;" in text
    assert hashlib.sha256(b"x = '</pre><script>'\n").hexdigest() in text
    assert "0.0500" in text  # the event's time


def test_layout_rules_against_overflow() -> None:
    text = render_report(_synthetic(1))
    css = text.split("<style>")[1].split("</style>")[0]
    assert re.search(r"img\{[^}]*max-width:100%", css)
    assert re.search(r"pre\{[^}]*white-space:pre-wrap[^}]*overflow-wrap:anywhere", css)
    assert re.search(r"\.scroll\{[^}]*overflow-x:auto", css)
    assert text.count("<table") == text.count('<div class="scroll"><table')


def test_reference_of_another_batch_size_is_refused() -> None:
    with pytest.raises(HybridlabError, match="2 batch members, the result 3"):
        render_report(_synthetic(3), reference=_synthetic(2))
    page = render_report(_synthetic(3), reference=_synthetic(1))
    assert "error % 2" in page
