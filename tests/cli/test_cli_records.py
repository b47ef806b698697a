"""``hybridlab record`` and ``hybridlab records``, a missing record, and time steps too small
for the excitation: one line and exit 2, never a traceback or a result file."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.commands.records import record_figure
from hybridlab.signals.readers import read_record
from hybridlab.signals.records import CATALOGUE, ENVIRONMENT_VARIABLE, records_used

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
HYBRIDLAB = [sys.executable, "-m", "hybridlab.cli"]
G = 9.80665

# a time column (s) and a 1.5 Hz acceleration (cm/s²) peaking at 2.3 s, 10 ms apart
TIME = np.arange(501) * 0.01
ACC = 80.0 * np.sin(2 * np.pi * 1.5 * TIME) * np.exp(-(((TIME - 2.3) / 0.8) ** 2))


def _record_file(folder: Path, name: str = "rec.txt") -> Path:
    path = folder / name
    path.write_text("".join(f"{t:.2f} {a:.6f}\n" for t, a in zip(TIME, ACC, strict=True)))
    return path


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _field(out: str, name: str) -> str:
    match = re.search(rf"^\s+{name}\s+(.+)$", out, re.MULTILINE)
    assert match is not None, out
    return match[1]


# ------------------------------------------------------------------------ hybridlab record
def test_record_prints_what_an_independent_read_gives(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _record_file(tmp_path)
    assert main(["record", str(path), "--column", "2", "--units", "cm/s^2"]) == 0
    out = capsys.readouterr().out
    table = np.loadtxt(path)  # independent of the reader
    k = int(np.argmax(np.abs(table[:, 1])))
    dt = (table[-1, 0] - table[0, 0]) / (len(table) - 1)
    assert int(_field(out, "samples")) == len(table)
    assert float(_field(out, "dt").split()[0]) == pytest.approx(dt, rel=1e-9)
    assert "time column 1" in _field(out, "dt")
    assert _field(out, "units").startswith("cm/s^2")
    peak = re.fullmatch(r"(\S+) cm/s\^2 = (\S+) m/s² at (\S+) s", _field(out, "peak"))
    assert peak is not None, out
    assert float(peak[1]) == pytest.approx(abs(table[k, 1]), rel=1e-5)
    assert float(peak[2]) == pytest.approx(abs(table[k, 1]) / 100, rel=1e-5)
    assert float(peak[3]) == pytest.approx(table[k, 0], abs=1e-9)
    assert float(_field(out, "duration").split()[0]) == pytest.approx(table[-1, 0], rel=1e-9)


def test_record_of_an_at2_file_is_in_g(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    values = [0.01, -0.02, 0.3, -0.04, 0.005]
    path = tmp_path / "rec.AT2"
    path.write_text(
        "PEER NGA STRONG MOTION DATABASE RECORD\nTEST\nACCELERATION IN G\n"
        "NPTS=      5, DT=   .0100 SEC\n" + "  ".join(f"{v:.7E}" for v in values) + "\n"
    )
    assert main(["record", str(path)]) == 0
    out = capsys.readouterr().out
    assert int(_field(out, "samples")) == 5 and _field(out, "units").startswith("g ")
    assert _field(out, "peak") == f"0.3 g = {0.3 * G:.6g} m/s² at 0.02 s"
    assert float(_field(out, "duration").split()[0]) == pytest.approx(0.04)


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--units", "cm/s^2"], "--column"),
        (["--column", "2"], "--units"),
        (["--column", "2", "--units", "cm/s^2", "--dt", "0.02 s"], "--dt"),
        (["--column", "3", "--units", "cm/s^2"], "--column"),
        (["--column", "2", "--units", "cm/s^2", "--dt", "fast"], "--dt"),
    ],
)
def test_record_refuses_what_the_file_leaves_open_or_contradicts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], named: str
) -> None:
    path = _record_file(tmp_path)
    assert main(["record", str(path), *args]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert line.startswith(f"hybridlab: error: {named}:"), line
    if named == "--dt" and "0.02" in args:
        assert "0.02 s" in line and "0.01 s" in line  # both values


def test_record_plot_is_written_with_title_and_labelled_axes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import matplotlib.image

    path = _record_file(tmp_path)
    out = tmp_path / "rec.png"
    assert main(["record", str(path), "--column", "2", "--units", "gal", "--plot", str(out)]) == 0
    assert f"figure    {out}" in capsys.readouterr().out
    image = matplotlib.image.imread(out)
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 300
    assert not list(tmp_path.glob(".*partial*"))
    fig = record_figure(read_record(path, column=2, units="gal"))
    ax = fig.axes[0]
    assert ax.get_xlabel() == "time [s]" and ax.get_ylabel() == "ground acceleration [gal]"
    assert ax.get_title() == "rec: 501 samples at 0.01 s"
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.loadtxt(path)[:, 1], rtol=1e-12)
    bad = tmp_path / "rec.h5"
    assert main(["record", str(path), "--column", "2", "--units", "gal", "--plot", str(bad)]) == 2
    assert "--plot" in _one_error_line(capsys.readouterr().err) and not bad.exists()


# ----------------------------------------------------------------------- hybridlab records
def _records(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], folder: Path, *args: str
) -> tuple[int, str]:
    """``hybridlab records`` with ``HYBRIDLAB_RECORDS=folder``: exit status and output."""
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, str(folder))
    status = main(["records", *args])
    return status, capsys.readouterr().out


def _block(out: str, name: str) -> str:
    match = re.search(rf"^{re.escape(name)}  \[.*?(?=^\S|\Z)", out, re.MULTILINE | re.DOTALL)
    assert match is not None, out
    return match[0]


def test_records_lists_every_record_of_the_examples_with_source_and_checksum(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out = _records(monkeypatch, capsys, tmp_path)  # empty: every record missing
    assert status == 1
    assert f"records folder: {tmp_path} (${ENVIRONMENT_VARIABLE})" in out
    used = records_used(EXAMPLES.glob("*.toml"))
    assert len(used) == 8 and set(used) < set(CATALOGUE)  # 35 examples read 8 records
    assert sum(len(users) for users in used.values()) == 35 + 2 * 6  # 6 read three each
    for name, entry in CATALOGUE.items():
        block = _block(out, name)
        assert block.startswith(f"{name}  [missing]")
        assert f"sha256   {entry.sha256}" in block and f"source   {entry.source}" in block
        users = used.get(name, [])
        assert all(u.stem in block for u in users)
        assert users or "(no test file there; the tests read it)" in block
    assert "8 of the 8 records used missing or different" in out


def test_records_reports_a_wrong_checksum(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    examples = tmp_path / "examples"
    examples.mkdir()
    (examples / "one.toml").write_text(
        '[excitation]\ntype = "record"\npath = "vrths_kobe_accel_noscaling.txt"\n'
    )
    folder = tmp_path / "records"
    folder.mkdir()
    wrong = b"0,0.01,0.02\n0,1,0\n"
    (folder / "vrths_kobe_accel_noscaling.txt").write_bytes(wrong)
    status, out = _records(monkeypatch, capsys, folder, "--examples", str(examples))
    assert status == 1
    block = _block(out, "vrths_kobe_accel_noscaling.txt")
    assert block.startswith("vrths_kobe_accel_noscaling.txt  [wrong checksum]")
    assert f"found    {hashlib.sha256(wrong).hexdigest()}" in block
    assert "used by  one" in block


@pytest.mark.records
def test_records_reports_a_correct_copy_as_present(
    tmp_path: Path,
    records_dir: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    examples = tmp_path / "examples"
    examples.mkdir()
    name = "kobe_1995_takatori_000.AT2"
    (examples / "one.toml").write_text(f'[excitation]\ntype = "record"\npath = "{name}"\n')
    folder = tmp_path / "records"
    folder.mkdir()
    shutil.copyfile(records_dir / name, folder / name)
    status, out = _records(monkeypatch, capsys, folder, "--examples", str(examples))
    assert status == 0, out
    assert _block(out, name).startswith(f"{name}  [present]")


@pytest.mark.records
def test_catalogue_checksums_are_those_of_the_record_files(records_dir: Path) -> None:
    for name, entry in CATALOGUE.items():
        digest = hashlib.sha256((records_dir / name).read_bytes()).hexdigest()
        assert digest == entry.sha256, name
    assert set(records_used(EXAMPLES.glob("*.toml"))) <= set(CATALOGUE)


# ------------------------------------------------------------------ a missing record, a tiny dt
def test_a_missing_record_is_one_line_naming_hybridlab_records(tmp_path: Path) -> None:
    out = tmp_path / "x.h5"
    env = {**os.environ, ENVIRONMENT_VARIABLE: str(tmp_path / "nowhere")}
    proc = subprocess.run(
        [*HYBRIDLAB, "run", str(EXAMPLES / "ifdl_sdof_elcentro.toml"), "-o", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 2
    line = _one_error_line(proc.stderr)
    assert "excitation.path" in line and "elcentro_1940_ns_peknold.dat" in line
    assert "`hybridlab records`" in line and str(tmp_path / "nowhere") in line
    assert not out.exists()


def _record_test(tmp_path: Path, run_dt: str) -> Path:
    _record_file(tmp_path)
    sine = (EXAMPLES / "ifdl_sdof_sine.toml").read_text()
    head, rest = sine.split("[excitation]")
    rest = rest[rest.index("[specimen]") :]
    path = tmp_path / "test.toml"
    # the record's 80 gal pulse is about reading records, not the rig: its limits are off
    rest = rest.replace('preset = "table_5_1"', 'preset = "none"')
    path.write_text(
        head.replace('dt = "1 ms"', f'dt = "{run_dt}"')
        + '[excitation]\ntype = "record"\npath = "rec.txt"\ncolumn = 2\nunits = "cm/s^2"\n\n'
        + rest
    )
    return path


@pytest.mark.parametrize(
    ("dt", "expected"),
    [
        ("1 ns", r"run\.dt: got '1e-09 s', expected a time step at which the record rec\.txt"),
        ("1e-300 s", r"run\.dt: got 1e-300, expected a positive time step of at least 1e-09 s"),
    ],
)
def test_too_small_a_time_step_is_refused_before_the_record_is_resampled(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], dt: str, expected: str
) -> None:
    path = _record_test(tmp_path, "1 ms")
    out = tmp_path / "x.h5"
    assert main(["run", str(path), "--dt", dt, "-o", str(out)]) == 2
    assert re.search(expected, _one_error_line(capsys.readouterr().err))
    assert not out.exists()
    path.write_text(path.read_text().replace('dt = "1 ms"', f'dt = "{dt}"'))
    assert main(["run", str(path), "-o", str(out)]) == 2
    assert re.search(expected, _one_error_line(capsys.readouterr().err))
    assert not out.exists()


def test_a_time_column_record_runs_at_its_own_step(tmp_path: Path) -> None:
    from hybridlab.config import load_test

    path = _record_test(tmp_path, "10 ms")
    test = load_test(path)
    np.testing.assert_allclose(np.ravel(test.method.excitation)[: TIME.size], ACC / 100, atol=1e-8)
    out = tmp_path / "x.h5"
    assert main(["run", str(path), "-o", str(out), "-q"]) == 0 and out.exists()


@pytest.mark.records
def test_the_el_centro_example_at_1_ns_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "x.h5"
    args = ["run", str(EXAMPLES / "ifdl_sdof_elcentro.toml"), "--dt", "1 ns", "-o", str(out)]
    assert main(args) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "run.dt" in line and "elcentro_1940_ns_peknold.dat (31.16 s)" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("old", "new", "named"),
    [
        ('column = 2\nunits = "cm/s^2"\n', 'dt = "0.01 s"\n', "excitation.column"),
        ("column = 2\n", "", "excitation.column"),
        ('units = "cm/s^2"\n', "", "excitation.units"),
        ("column = 2\n", 'column = 2\ndt = "0.02 s"\n', "excitation.dt"),
        ("column = 2\n", 'column = "acc"\n', "excitation.column"),
    ],
)
def test_the_record_table_refuses_what_the_file_leaves_open_or_contradicts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, named: str
) -> None:
    path = _record_test(tmp_path, "10 ms")
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    out = tmp_path / "x.h5"
    assert main(["run", str(path), "-o", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert line.startswith(f"hybridlab: error: {named}: "), line
    assert str(tmp_path / "rec.txt") in line
    if named == "excitation.dt":
        assert "'0.02 s'" in line and "dt = 0.01 s from its time column 1" in line
    if named == "excitation.units":
        assert all(unit in line for unit in ("m/s^2", "cm/s^2", "gal", "g"))
    assert not out.exists()
