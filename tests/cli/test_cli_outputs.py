"""Nothing written over by accident: ``run -o``, ``report -o``, ``plot -o`` and ``sweep -o``
refuse an input, a file that is not their own kind of output and, without ``--force``, an
earlier output — at once, before anything heavy is loaded, leaving the file as it was."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.engine.result import Result, is_result_file

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PROBE = """
import json, sys
from hybridlab.cli import main
status = main(sys.argv[1:])
heavy = ("hybridlab.config", "hybridlab.sweep.runner", "hybridlab.report.html", "matplotlib")
print(json.dumps({"status": status, "loaded": [m for m in heavy if m in sys.modules]}))
"""
"""Runs the command in a fresh interpreter: its status and which heavy modules it loaded."""


def refused(*args: str, unchanged: Path) -> str:
    """Run ``hybridlab ARGS``; check that it exits 2 with one line, having
    loaded neither the test nor the report modules, and left ``unchanged`` byte for byte.
    Returns the error line."""
    before = unchanged.read_bytes() if unchanged.is_file() else None
    listing = sorted(os.listdir(unchanged)) if unchanged.is_dir() else None
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *args], capture_output=True, text=True, timeout=120
    )
    report = json.loads(proc.stdout.splitlines()[-1])
    assert report["status"] == 2, proc.stderr
    assert report["loaded"] == [], report
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hybridlab: error: -o "), proc.stderr
    if before is not None:
        assert unchanged.read_bytes() == before
    if listing is not None:
        assert sorted(os.listdir(unchanged)) == listing
    return lines[0]


def short_sine(folder: Path, duration: str = "0.2 s") -> Path:
    text = (EXAMPLES / "ifdl_sdof_sine.toml").read_text()
    path = folder / "sine.toml"
    path.write_text(text.replace('duration = "10 s"', f'duration = "{duration}"'))
    return path


def a_result(path: Path, n: int = 50) -> Path:
    """A small result file written by ``Result.save``."""
    return Result(
        dt=1e-3, signals={"x": np.zeros((1, n))}, units={"x": "m"}, method="example"
    ).save(path)


def test_run_refuses_its_test_file(tmp_path: Path) -> None:
    test = short_sine(tmp_path)
    line = refused("run", str(test), "-o", str(test), "--force", unchanged=test)
    assert "is the test file, an input of the command" in line


def test_run_refuses_a_link_to_its_test_file(tmp_path: Path) -> None:
    test = short_sine(tmp_path)
    link = tmp_path / "link.h5"
    os.link(test, link)  # the same inode under another name
    line = refused("run", str(test), "-o", str(link), "--force", unchanged=test)
    assert "is the test file" in line


def test_run_refuses_a_record_its_test_reads(tmp_path: Path) -> None:
    record = tmp_path / "records" / "quake.dat"
    record.parent.mkdir()
    record.write_text("".join(f"{0.01 * k:.2f} {np.sin(k / 5):.6f}\n" for k in range(500)))
    text, found = re.subn(
        r'(?m)^path = "[^"]*"',
        'path = "records/quake.dat"',
        (EXAMPLES / "ifdl_sdof_elcentro.toml").read_text(),
    )
    assert found == 1
    test = tmp_path / "quake.toml"
    test.write_text(text)
    line = refused("run", str(test), "-o", str(record), "--force", unchanged=record)
    assert f"a file the test reads ({tmp_path / 'records' / 'quake.dat'})" in line


def test_run_refuses_a_file_that_is_not_a_result_even_with_force(tmp_path: Path) -> None:
    test = short_sine(tmp_path)
    notes = tmp_path / "notes.txt"
    notes.write_text("specimen serial 42\n")
    assert "is not a hybridlab result file" in refused(
        "run", str(test), "-o", str(notes), "--force", unchanged=notes
    )
    other = tmp_path / "calibration.h5"  # HDF5, but not a result
    with h5py.File(other, "w") as h5:
        h5["gain"] = np.arange(3.0)
    assert "is not a hybridlab result file" in refused(
        "run", str(test), "-o", str(other), "--force", unchanged=other
    )


@pytest.mark.slow
def test_run_replaces_an_earlier_result_only_with_force(tmp_path: Path) -> None:
    test = short_sine(tmp_path)
    out = a_result(tmp_path / "r.h5")
    assert "holds a hybridlab result file already" in refused(
        "run", str(test), "-o", str(out), unchanged=out
    )
    assert main(["run", str(test), "-o", str(out), "-q", "--force"]) == 0
    replaced = Result.load(out)
    assert replaced.method == "ifdl" and replaced.n_steps == 201


def test_a_failed_run_leaves_the_earlier_result_as_it_was(tmp_path: Path) -> None:
    """The result is written under a temporary name and renamed when complete: a run that
    fails (here: a bad value found when the test is built) leaves the file alone."""
    test = short_sine(tmp_path)
    test.write_text(test.read_text().replace('amplitude = "5 gal"', 'amplitude = "5 m"'))
    out = a_result(tmp_path / "r.h5")
    before = out.read_bytes()
    assert main(["run", str(test), "-o", str(out), "-q", "--force"]) == 2
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5", "sine.toml"]


@pytest.fixture(scope="module")
def result_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    out = folder / "sine.h5"
    assert main(["run", str(short_sine(folder)), "-o", str(out), "-q"]) == 0
    return out


def test_report_and_plot_refuse_a_folder_of_other_files(result_file: Path, tmp_path: Path) -> None:
    (tmp_path / "data.csv").write_text("1,2\n")
    for command in ("report", "plot"):
        line = refused(
            command, str(result_file), "-o", str(tmp_path), "--force", unchanged=tmp_path
        )
        assert "holds files that are not hybridlab's report or figures (data.csv)" in line
    assert (tmp_path / "data.csv").read_text() == "1,2\n"


def test_report_and_plot_refuse_the_result_file_itself(result_file: Path) -> None:
    for command in ("report", "plot"):
        line = refused(command, str(result_file), "-o", str(result_file), unchanged=result_file)
        assert "is a file; expected a folder" in line
    assert is_result_file(result_file)


@pytest.mark.slow
def test_report_replaces_its_page_only_with_force(result_file: Path, tmp_path: Path) -> None:
    folder = tmp_path / "report"
    assert main(["report", str(result_file), "-o", str(folder)]) == 0
    page = folder / "index.html"
    first = page.read_bytes()
    assert "holds a report already" in refused(
        "report", str(result_file), "-o", str(folder), unchanged=page
    )
    copy = result_file.parent / "renamed.h5"
    copy.write_bytes(result_file.read_bytes())
    assert main(["report", str(copy), "-o", str(folder), "--force"]) == 0
    assert page.read_bytes() != first and "renamed.h5" in page.read_text(encoding="utf-8")


@pytest.mark.slow
def test_plot_writes_over_its_figures_only_with_force(result_file: Path, tmp_path: Path) -> None:
    folder = tmp_path / "figures"
    assert main(["plot", str(result_file), "-o", str(folder)]) == 0
    figure = folder / "time_histories.png"
    assert figure.is_file()
    assert "holds figures already" in refused(
        "plot", str(result_file), "-o", str(folder), unchanged=figure
    )
    os.utime(figure, ns=(0, 0))
    assert main(["plot", str(result_file), "-o", str(folder), "--force"]) == 0
    assert figure.stat().st_mtime_ns > 0  # written again


@pytest.mark.slow
def test_a_report_goes_beside_the_figures_of_the_same_folder(
    result_file: Path, tmp_path: Path
) -> None:
    """``plot`` and ``report`` write next to the result by default: one after the other
    needs no --force (neither replaces the other's files)."""
    folder = tmp_path / "both"
    assert main(["plot", str(result_file), "-o", str(folder)]) == 0
    assert main(["report", str(result_file), "-o", str(folder)]) == 0
    assert (folder / "index.html").is_file() and (folder / "time_histories.png").is_file()


def test_sweep_refuses_its_test_file_and_a_folder_of_other_files(tmp_path: Path) -> None:
    test = tmp_path / "grid.toml"
    text = (EXAMPLES / "ifdl_sdof_sine.toml").read_text()
    test.write_text(text + '\n[sweep]\ngrid = { "specimen.current" = ["0 A", "1 A"] }\n')
    line = refused("sweep", str(test), "-o", str(test), unchanged=test)
    assert "is an input of the sweep" in line
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "old.h5").write_bytes(b"not a sweep")
    line = refused("sweep", str(test), "-o", str(folder), "--restart", unchanged=folder)
    assert "holds files that are not a sweep's (old.h5" in line
    assert (folder / "old.h5").read_bytes() == b"not a sweep"


def test_sweep_plot_replaces_only_a_png_and_only_with_force(tmp_path: Path) -> None:
    sweep = tmp_path / "no-sweep-here"
    notes = tmp_path / "notes.png"  # named like a figure, but text
    notes.write_text("not an image\n")
    args = ("sweep-plot", str(sweep), "--hist", "E_s", "-o")
    line = refused(*args, str(notes), "--force", unchanged=notes)
    assert "is not a PNG image" in line
    figure = tmp_path / "hist.png"
    figure.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100))
    line = refused(*args, str(figure), unchanged=figure)
    assert "holds a PNG image already" in line
    # with --force the figure's name passes; what fails now is the missing sweep table
    assert main([*args, str(figure), "--force"]) == 2
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
