"""The first hour of a test engineer: a bad ``-o`` refused at once, units in ``--json`` and in
every help text, a closed pipe, run summaries per batch member, the progress bar."""

from __future__ import annotations

import argparse
import io
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rich.console import Console
from test_cli import EXAMPLES, ROOT, hybridlab

from hybridlab.analysis.indices import INDEX_UNITS
from hybridlab.cli import (
    EXIT_BROKEN_PIPE,
    GAIN_UNITS,
    LOOP_UNITS,
    HelpFormatter,
    RunProgress,
    _print_run_summary,
    build_parser,
    recording_bytes,
)
from hybridlab.engine.result import Result

TABLE_KEYS = ["E_s", "Nr_s", "E_sv", "Nr_sv", "E_f", "Nr_f"]
TABLE_KEYS += ["E_ev", "Nr_ev", "E_ef", "Nr_ef", "E_de"]


def short_sine(folder: Path, duration: str = "2 s") -> Path:
    text = (EXAMPLES / "ifdl_sdof_sine.toml").read_text()
    assert 'duration = "10 s"' in text
    path = folder / "short_sine.toml"
    path.write_text(text.replace('duration = "10 s"', f'duration = "{duration}"'))
    return path


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> SimpleNamespace:
    """A 2 s run written into a folder that does not exist yet (the -o check allows it)."""
    folder = tmp_path_factory.mktemp("first_hour")
    out = folder / "new" / "folder" / "short.h5"
    proc = hybridlab("run", str(short_sine(folder)), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and not list(folder.rglob("*.probe"))
    return SimpleNamespace(path=out, proc=proc)


@pytest.fixture(scope="module")
def short_result(short_run: SimpleNamespace) -> Path:
    return short_run.path


# --- 1. an output path that cannot be written is refused before the run --------------------


@pytest.mark.parametrize("where", ["proc", "under_a_file"])
def test_unwritable_output_fails_before_anything_is_built(tmp_path: Path, where: str) -> None:
    if where == "proc":
        out = Path("/proc/hybridlab_x.h5")
        if not Path("/proc").is_dir():
            pytest.skip("no /proc on this system")
    else:
        (tmp_path / "afile").write_text("a file, not a folder")
        out = tmp_path / "afile" / "x.h5"
    proc = hybridlab("run", str(EXAMPLES / "ifdl_sdof_sine.toml"), "-o", str(out))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hybridlab: error: -o "), proc.stderr
    assert str(out) in lines[0]
    assert proc.stdout == ""  # nothing was built or run
    assert not list(tmp_path.rglob("*.probe"))


def test_output_that_is_a_directory_is_refused(tmp_path: Path) -> None:
    proc = hybridlab("run", str(EXAMPLES / "ifdl_sdof_sine.toml"), "-o", str(tmp_path))
    assert proc.returncode == 2 and "is a directory" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


# --- 2. --json with units ------------------------------------------------------------------


def test_indices_json_has_a_unit_for_every_index(short_result: Path) -> None:
    proc = hybridlab("indices", str(short_result), "--json", "--reference", str(short_result))
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert list(data)[: len(TABLE_KEYS)] == TABLE_KEYS
    for key in TABLE_KEYS:
        assert data[key]["unit"] == INDEX_UNITS[key] and data[key]["unit"]
        assert isinstance(data[key]["value"], float) and data[key]["value"] > 0
        assert data[f"reference_{key}"] == data[key]
        assert data[f"error_{key}"] == {"value": 0.0, "unit": "%"}
    assert all(set(entry) == {"value", "unit"} for entry in data.values())


def big_batch(short_result: Path, folder: Path, members: int) -> Path:
    """The short result repeated as ``members`` batch members (a large --json output)."""
    r = Result.load(short_result)
    signals = {k: np.repeat(v, members, axis=0) for k, v in r.signals.items()}
    big = Result(
        dt=r.dt,
        signals=signals,
        units=r.units,
        config=r.config,
        method=r.method,
        timing=r.timing,
        attributes=r.attributes,
        vectors=r.vectors,
    )
    return big.save(folder / "big.h5", float32=True)


def test_indices_json_of_a_batch_gives_a_list_per_index(
    short_result: Path, tmp_path: Path
) -> None:
    path = big_batch(short_result, tmp_path, 3)
    data = json.loads(hybridlab("indices", str(path), "--json").stdout)
    for key in TABLE_KEYS:
        assert data[key]["unit"] == INDEX_UNITS[key]
        assert len(data[key]["value"]) == 3
        assert data[key]["value"][0] == pytest.approx(data[key]["value"][2])


def test_stability_json_units_have_the_shape_of_the_data() -> None:
    proc = hybridlab("stability", "--gains", "table_5_2", "--kp", "0.02", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    units = data.pop("units")
    assert list(data) == ["table_5_2 (modified)"] == list(units)
    entry, unit = data["table_5_2 (modified)"], units["table_5_2 (modified)"]
    assert entry["gains"]["kp"] == 0.02 and unit["gains"] == GAIN_UNITS
    assert unit["gains"]["kp"] == "V/kine" and unit["gains"]["kd"] == "V*s/kine"
    # every number has a unit; the flag "stable" has none
    numbers = {k for k, v in entry.items() if isinstance(v, float)}
    assert numbers == set(LOOP_UNITS) and set(unit) == numbers | {"gains"}
    assert unit["gain_margin_db"] == "dB" and unit["phase_crossover_hz"] == "Hz"


# --- 3. defaults and units in every help text ----------------------------------------------


def _sub_parsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_run_help_shows_the_defaults() -> None:
    proc = hybridlab("run", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    assert "default:" in text and "(default: out/<name of FILE>.h5)" in text


@pytest.mark.parametrize("command", ["run", "indices", "feasibility", "stability", "tune"])
def test_every_option_has_help_and_its_default(command: str) -> None:
    parser = _sub_parsers()[command]
    assert parser.formatter_class is HelpFormatter
    assert issubclass(HelpFormatter, argparse.ArgumentDefaultsHelpFormatter)
    formatter = HelpFormatter(command)
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{command} {action.dest} has no help"
        if action.option_strings and action.default not in (None, False):
            assert "default" in formatter._get_help_string(action), action.dest


def test_help_names_the_units() -> None:
    parsers = _sub_parsers()

    def help_of(command: str) -> str:
        return " ".join(parsers[command].format_help().split())

    stability = help_of("stability")
    assert "the default, all, reports every set" in stability
    for unit in ("(ms)", "V/kine", "V/cm", "V·s/kine", "1/s", "dimensionless"):
        assert unit in stability, unit
    tune = help_of("tune")
    assert "--reference {raw,prefiltered} velocity the shaker must track (m/s)" in tune
    assert tune.count("(dB)") == 2 and "(default: raw)" in tune
    feasibility = help_of("feasibility")
    assert feasibility.count("(gal = cm/s²)") == 2 and "(count)" in feasibility


# --- 4. a closed pipe ----------------------------------------------------------------------


@pytest.mark.parametrize("unbuffered", [True, False])
def test_indices_into_head_exits_quietly(
    short_result: Path, tmp_path: Path, unbuffered: bool
) -> None:
    # far more than a pipe holds (64 KiB), so the writer meets the closed pipe for sure
    path = big_batch(short_result, tmp_path, 600)
    exe = Path(sys.executable).parent / "hybridlab"
    cmd = shlex.join([str(exe), "indices", str(path), "--json"])
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    proc = subprocess.run(
        f"{cmd} | head -1; exit ${{PIPESTATUS[0]}}",
        shell=True,
        executable="/bin/bash",
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=120,
    )
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout == "{\n"
    assert proc.returncode == EXIT_BROKEN_PIPE == 141


# --- 5. durations, rates and per-member peaks ----------------------------------------------


@pytest.fixture(scope="module")
def short_test(short_result: Path):
    from hybridlab.config import load_test

    return load_test(short_sine(short_result.parent))


def test_batch_summary_lists_members_and_rates_per_loop_tick(
    short_result: Path, short_test, capsys: pytest.CaptureFixture[str]
) -> None:
    r = Result.load(short_result)
    members = 12
    scale = np.linspace(1.0, 2.0, members)[:, None]  # member b's peaks: (1 + b/11) × B = 1's
    signals = {k: v[:, ::5] * scale for k, v in r.signals.items()}  # as if log_interval 5 ms
    timing = {"wall_time": 2.0, "record_every": 5.0, "member_ticks": 12.0 * 2001}
    batch = Result(dt=5 * r.dt, signals=signals, units=r.units, timing=timing)
    args = SimpleNamespace(file="batch.toml")
    _print_run_summary(args, short_test, batch, Path("b.h5"))
    lines = capsys.readouterr().out.splitlines()
    assert "401 samples every 5 ms (2.00 s; run.dt = 1 ms), batch 12" in lines[0]
    assert lines[1] == "  ran in 2.00 s (12,006 ticks/s over the 12 members)"
    assert lines[2].startswith("  peaks (largest over the 12 members): slab displacement")
    rows = [line for line in lines if line.startswith("    member ")]
    assert [row.split(":")[0].strip() for row in rows] == [f"member {b}" for b in range(10)]
    assert lines[3 + 10] == "    … (2 more members)"
    name, factor, unit = short_test.method.summary[0]
    peak = float(np.nanmax(np.abs(signals[name][3]))) * factor
    assert f"member 3: {name.replace('_', ' ')} {peak:.3f} {unit}" in rows[3]
    largest = float(np.nanmax(np.abs(signals[name]))) * factor
    assert f"{largest:.3f} {unit}" in lines[2]


@pytest.mark.parametrize("every", [1, 3])
def test_recording_estimate_is_what_the_run_records(short_test, every: int) -> None:
    from hybridlab.engine.executor import run_virtual

    method = short_test.method
    signals, samples, size = recording_bytes(method, short_test.n_steps, every)
    result = run_virtual(method, short_test.n_steps, record_every=every)
    assert signals == len(result.signals)
    assert samples == result.n_steps == -(-short_test.n_steps // every)
    assert size == sum(np.asarray(v).nbytes for v in result.signals.values())


def test_run_prints_the_estimate_before_the_summary(short_run: SimpleNamespace) -> None:
    lines = short_run.proc.stdout.splitlines()
    assert "recording 19 signals × 1 member × 2,001 samples × 8 B = 297.0 KiB" in lines[0]
    assert lines[1] == "  virtual clock: 2,001 ticks of 1 ms, as fast as the CPU goes"
    assert "2001 samples at dt = 1 ms (2.00 s), batch 1" in lines[2]
    assert lines[3].startswith("  ran in ") and lines[3].endswith(" ticks/s)")
    assert lines[4].startswith("  peaks: slab displacement ")
    assert "━" not in short_run.proc.stderr  # stderr is a pipe here: no progress bar


# --- 6. the progress bar -------------------------------------------------------------------


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def drive(progress: RunProgress, clock: Clock, seconds_per_chunk: float) -> None:
    n, chunks = 50_000, 50
    progress.start()
    for i in range(1, chunks + 1):
        clock.now += seconds_per_chunk
        progress(i * n // chunks, n)
    progress.close()


def test_progress_bar_with_rate_and_eta_for_a_long_run() -> None:
    stream, clock = io.StringIO(), Clock()
    console = Console(file=stream, force_terminal=True, width=120)
    progress = RunProgress(console, batch=2, clock=clock)
    drive(progress, clock, 0.5)  # 25 s in all
    assert progress.estimate == pytest.approx(25.0)
    text = stream.getvalue()
    assert "running 2 members" in text and "ETA" in text
    assert "4,000 ticks/s" in text  # 1000 ticks per 0.5 s, 2 members


@pytest.mark.parametrize(("terminal", "per_chunk"), [(True, 0.01), (False, 0.5)])
def test_progress_bar_quiet_for_short_runs_and_off_a_terminal(
    terminal: bool, per_chunk: float
) -> None:
    stream, clock = io.StringIO(), Clock()
    console = Console(file=stream, force_terminal=terminal, width=120)
    progress = RunProgress(console, clock=clock)
    drive(progress, clock, per_chunk)
    assert progress.bar is None and stream.getvalue() == ""


def test_unstable_table_5_3_gains_point_to_the_reason() -> None:
    proc = hybridlab("stability", "--gains", "table_5_3_sdof")
    assert proc.returncode == 0, proc.stderr
    assert "UNSTABLE" in proc.stdout and "docs/decisions.md" in proc.stdout
    stable = hybridlab("stability", "--gains", "table_5_2")
    assert "STABLE" in stable.stdout and "docs/decisions.md" not in stable.stdout
