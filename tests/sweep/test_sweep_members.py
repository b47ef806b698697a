"""Members that fail are recorded with their status and event while the sweep goes on; a
Monte Carlo example runs from the command line."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w

from hybridlab.cli import main
from hybridlab.errors import HybridlabError
from hybridlab.sweep.engines import Processes
from hybridlab.sweep.evaluate import ChunkTask, evaluate, peak_and_rms
from hybridlab.sweep.runner import load_sweep

ROOT = Path(__file__).resolve().parents[2]


def test_refused_and_tripped_members_are_recorded_and_the_others_run(
    write_sweep, tmp_path: Path
) -> None:
    # d0 < 0 is refused by the damper model; 200 gal drives the slab past a 5 cm stroke
    path = write_sweep(
        '[sweep]\ngrid = { "specimen.d0" = ["-1 cm", "0.2324 cm"], '
        '"excitation.amplitude" = ["5 gal", "200 gal"] }',
        extra='\n[limits]\nslab_stroke = "5 cm"\n',
    )
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "1", "-q"]) == 0
    table = pd.read_parquet(out / "table.parquet")
    assert table["status"].tolist() == ["config_error", "config_error", "completed", "limit_trip"]
    assert table["event"][0].startswith("specimen.d0: got -0.01, expected a positive value")
    assert np.isnan(table["E_s"][0]) and np.isnan(table["peak_slab_displacement"][1])
    assert np.isfinite(table["E_s"][2]) and table["event"][2] == ""
    # the tripped member: its event, the time of the trip, its peaks up to the ramp-down
    assert (
        "limit_trip: slab stroke" in table["event"][3] and "exceeds the limit" in table["event"][3]
    )
    assert 0 < table["event_time"][3] < 2.0
    assert table["peak_slab_displacement"][3] > 0.05
    assert np.isnan(table["E_s"][3])  # the indices need the whole run
    # members that are refused only together (different durations) are all recorded
    task = ChunkTask(
        tomllib.loads(path.read_text().split("[sweep]")[0]),
        str(path.parent),
        {"excitation.duration": ["1 s", "2 s"]},
    )
    refused = evaluate(task)
    assert refused.columns["status"].tolist() == ["config_error"] * 2
    assert "one method, dt, duration and limits" in refused.columns["event"][0]


@pytest.mark.slow
def test_monte_carlo_example_runs_and_draws_its_histogram(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    document = tomllib.loads((ROOT / "examples" / "sweep_ifdl_montecarlo.toml").read_text())
    document["sweep"]["montecarlo"]["draws"] = 24  # the example's parameters, fewer draws
    path = tmp_path / "mc.toml"
    path.write_text(tomli_w.dumps(document))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "-q"]) == 0  # local processes
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == 24 and (table["status"] == "completed").all()
    f0 = document["sweep"]["montecarlo"]["specimen.f0_b"]["normal"]
    rng = np.random.default_rng(document["sweep"]["montecarlo"]["seed"])
    expected = rng.normal(float(f0[0].split()[0]), float(f0[1].split()[0]), 24)
    np.testing.assert_array_equal(table["specimen.f0_b"], expected)
    assert main(["sweep-plot", str(out), "--hist", "E_s"]) == 0
    assert "E_s: mean" in capsys.readouterr().out
    assert (out / "figures" / "hist_E_s.png").is_file()
    # a map over two drawn parameters: a contour of the points' triangulation
    args = ["sweep-plot", str(out), "--x", "specimen.f0_b", "--y", "specimen.c0"]
    assert main([*args, "--z", "E_s", "-o", str(tmp_path / "map.png")]) == 0
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


def test_a_worker_process_that_dies_is_reported_in_one_line(write_sweep) -> None:
    sweep = load_sweep(write_sweep('[sweep]\ngrid = { "specimen.f0_b" = ["1 kN", "2 kN"] }'))
    engine = Processes(1)

    def kill_the_worker() -> None:
        deadline = time.monotonic() + 60
        while not multiprocessing.active_children() and time.monotonic() < deadline:
            time.sleep(0.01)
        for child in multiprocessing.active_children():
            os.kill(child.pid, signal.SIGKILL)

    killer = threading.Thread(target=kill_the_worker)
    try:
        killer.start()
        with pytest.raises(HybridlabError, match="a worker process ended while running a chunk"):
            list(engine.run([(0, sweep.task(0, 2, 1))]))
    finally:
        killer.join()
        engine.close()


def test_peak_and_rms_cover_the_samples_a_member_ran() -> None:
    signal = np.array([[3.0, -4.0, np.nan, np.nan], [1.0, 1.0, -1.0, 1.0], [np.nan] * 4])
    peak, rms = peak_and_rms(signal)
    np.testing.assert_array_equal(peak[:2], [4.0, 1.0])
    np.testing.assert_allclose(rms[:2], [np.sqrt(12.5), 1.0], rtol=1e-15)
    assert np.isnan(peak[2]) and np.isnan(rms[2])
