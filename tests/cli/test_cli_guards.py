"""Run guards from the command line: refused time steps, aliasing warnings, memory."""

from __future__ import annotations

from pathlib import Path

import pytest

from hybridlab.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def variant(tmp_path: Path, example: str, *edits: tuple[str, str]) -> Path:
    text = (EXAMPLES / example).read_text()
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / example
    path.write_text(text)
    return path


def test_time_step_beyond_rk4_limit_is_refused(tmp_path: Path, capsys) -> None:
    path = variant(tmp_path, "ifdl_jds_sine175.toml", ('dt = "1 ms"', 'dt = "60 ms"'))
    out = tmp_path / "r.h5"
    assert main(["run", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "run.dt" in err[0] and "rk4" in err[0] and "Hz" in err[0]
    assert not out.exists()


def test_sine_at_nyquist_warns(tmp_path: Path, capsys) -> None:
    path = variant(
        tmp_path,
        "ifdl_sdof_sine.toml",
        ('dt = "1 ms"', 'dt = "500 ms"'),
        ('integrator = "rk4"', 'integrator = "newmark"'),
    )
    assert main(["run", str(path), "-o", str(tmp_path / "r.h5"), "-q"]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "Nyquist" in err
    assert "samples per period" in err


def test_run_too_large_for_memory_is_refused_before_it_starts(tmp_path: Path, capsys) -> None:
    path = variant(tmp_path, "ifdl_sdof_sine.toml", ('duration = "10 s"', 'duration = "1e6 s"'))
    out = tmp_path / "r.h5"
    assert main(["run", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "GiB" in err and "run.log_interval" in err
    assert not out.exists()


@pytest.mark.parametrize("value", ["248.53", "248530"])
def test_bare_mass_is_refused_with_the_expected_unit(tmp_path: Path, capsys, value: str) -> None:
    path = variant(tmp_path, "ifdl_sdof_sine.toml", ('mass = "248.53 t"', f"mass = {value}"))
    assert main(["run", str(path), "-o", str(tmp_path / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert "structure.mass" in err and "kg" in err
