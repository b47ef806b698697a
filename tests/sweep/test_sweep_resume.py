"""A sweep killed half-way finishes on rerun, recomputing only its unfinished chunks; a
changed test file is refused unless --restart."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from hybridlab.cli import main

GRID = '[sweep]\ngrid = {{ "specimen.f0_b" = [{f0}], "specimen.c0" = [{c0}] }}\n'
CHUNKS, CHUNK = 16, 2


def _grid(n_f0: int = 8, n_c0: int = 8) -> str:
    f0 = ", ".join(f'"{0.5 * (i + 1)} kN"' for i in range(n_f0))
    c0 = ", ".join(f'"{0.2 * (i + 1):.1f} kN/kine"' for i in range(n_c0))
    return GRID.format(f0=f0, c0=c0)


def _runs_since_last_start(out: Path) -> tuple[str, int]:
    lines = (out / "sweep.log").read_text().splitlines()
    last = max(i for i, line in enumerate(lines) if " start: " in line)
    return lines[last], sum(" ran chunk " in line for line in lines[last + 1 :])


@pytest.mark.slow
def test_sigkill_then_rerun_recomputes_only_the_unfinished_chunks(
    write_sweep, tmp_path: Path
) -> None:
    path = write_sweep(_grid(8, 4), duration="60 s")  # 32 members, each chunk ~0.1 s
    out = tmp_path / "out"
    args = ["sweep", str(path), "-o", str(out), "--workers", "1", "--chunk", str(CHUNK), "-q"]
    # the kernels compiled (or loaded) here first, so the child starts its chunks at once
    warm = ["sweep", str(path), "-o", str(tmp_path / "warm"), "--workers", "1", "--chunk", "32"]
    assert main([*warm, "-q"]) == 0
    child = subprocess.Popen(
        [sys.executable, "-m", "hybridlab.cli", *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    chunks = out / "chunks"
    deadline = time.monotonic() + 120
    while len(list(chunks.glob("chunk-*.npz"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(child.pid, signal.SIGKILL)
    child.wait()
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in chunks.glob("chunk-*.npz")}
    assert 3 <= len(before) < CHUNKS
    assert not (out / "table.parquet").exists()

    assert main(args) == 0
    start, ran = _runs_since_last_start(out)
    assert f"{len(before)} finished before, {CHUNKS - len(before)} to run" in start
    assert ran == CHUNKS - len(before)
    for name, stamp in before.items():  # the finished chunks were not written again
        p = chunks / name
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stamp
    table = pd.read_parquet(out / "table.parquet")
    whole = pd.read_parquet(tmp_path / "warm" / "table.parquet")
    pd.testing.assert_frame_equal(table, whole, check_exact=True)

    # a rerun of the finished sweep runs nothing
    assert main(args) == 0
    assert _runs_since_last_start(out)[1] == 0


def test_a_changed_test_file_is_refused_unless_restart(
    write_sweep, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(_grid(2, 2))
    out = tmp_path / "out"
    args = ["sweep", str(path), "-o", str(out), "--workers", "1", "--chunk", "2", "-q"]
    assert main(args) == 0
    first = pd.read_parquet(out / "table.parquet")
    path.write_text("# a comment changes nothing\n" + path.read_text())
    assert main(args) == 0 and _runs_since_last_start(out)[1] == 0
    path.write_text(path.read_text().replace('amplitude = "5 gal"', 'amplitude = "6 gal"'))
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "different test file" in err and "--restart" in err
    assert main([*args, "--restart"]) == 0
    start, ran = _runs_since_last_start(out)
    assert "0 finished before" in start and ran == 2
    again = pd.read_parquet(out / "table.parquet")
    assert (again["E_s"] > first["E_s"]).all()  # the larger input's results, not the old
    capsys.readouterr()
    assert main([*args, "--chunk", "1"]) == 2  # the chunk size belongs to the sweep too
    assert "was started with chunks of 2 members" in capsys.readouterr().err


def test_a_folder_that_is_not_a_sweep_is_refused(
    write_sweep, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(_grid(1, 1))
    out = tmp_path / "results"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["sweep", str(path), "-o", str(out), "--workers", "1"]) == 2
    assert "not a sweep's (notes.txt" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
