"""A grid sweep's table against separate ``hybridlab run`` results, its files and maps."""

from __future__ import annotations

import json
import statistics
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import tomli_w

from hybridlab.analysis.indices import INDEX_UNITS, table_5_4_indices
from hybridlab.cli import main
from hybridlab.engine.result import Result
from hybridlab.sweep.maps import statistics as column_statistics
from hybridlab.sweep.table import load_table

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "sweep_ifdl_grid.toml"


@pytest.fixture(scope="module")
def grid16(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, list[str], list[str]]:
    """The example's grid thinned to 4 × 4 points (every fifth value of each axis), with
    the damper force kept, run with ``hybridlab sweep``."""
    folder = tmp_path_factory.mktemp("grid16")
    document = tomllib.loads(EXAMPLE.read_text())
    grid = document["sweep"]["grid"]
    f0 = grid["specimen.f0_b"][::5]
    c0 = grid["specimen.c0"][::5]
    document["sweep"] = {
        "grid": {"specimen.f0_b": f0, "specimen.c0": c0},
        "keep": ["damper_force"],
    }
    path = folder / "grid16.toml"
    path.write_text(tomli_w.dumps(document))
    out = folder / "out"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "1", "--chunk", "5", "-q"]) == 0
    return out, document, f0, c0


@pytest.mark.slow
def test_grid_table_equals_separate_runs(grid16, tmp_path: Path) -> None:
    out, document, f0, c0 = grid16
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == 16 and (table["status"] == "completed").all()
    with h5py.File(out / "histories.h5") as h5:
        kept = h5["signals/damper_force"][...]
        assert h5["signals/damper_force"].attrs["units"] == "N"
    base = {k: v for k, v in document.items() if k != "sweep"}
    member = 0
    for f in f0:  # the first key varies slowest
        for c in c0:
            single = {**base, "specimen": {**base["specimen"], "f0_b": f, "c0": c}}
            path = tmp_path / f"member{member}.toml"
            path.write_text(tomli_w.dumps(single))
            h5 = tmp_path / f"member{member}.h5"
            assert main(["run", str(path), "-o", str(h5), "-q"]) == 0
            result = Result.load(h5)
            row = table.iloc[member]
            assert row["specimen.f0_b"] == float(f.split()[0])
            assert row["specimen.c0"] == float(c.split()[0])
            for key, value in table_5_4_indices(result).items():
                np.testing.assert_allclose(row[key], value[0], rtol=1e-12, atol=0, err_msg=key)
            stroke = result["slab_displacement"][0]
            np.testing.assert_allclose(
                row["peak_slab_displacement"], np.max(np.abs(stroke)), rtol=1e-12
            )
            rms = np.sqrt(np.mean(stroke**2))
            np.testing.assert_allclose(row["rms_slab_displacement"], rms, rtol=1e-12)
            np.testing.assert_array_equal(kept[member], result["damper_force"][0])
            member += 1


def test_table_files_carry_the_units_and_the_configuration(grid16) -> None:
    out, document, f0, _ = grid16
    table = load_table(out)
    frame = table.frame
    assert list(frame.columns[:7]) == [
        "member",
        "specimen.f0_b",
        "specimen.c0",
        "status",
        "event_time",
        "event",
        "E_s",
    ]
    assert frame["member"].tolist() == list(range(16))
    assert table.units["specimen.f0_b"] == "kN" and table.units["specimen.c0"] == "kN/kine"
    assert all(table.units[k] == u for k, u in INDEX_UNITS.items() if k in frame)
    assert table.units["peak_damper_force"] == "N"
    meta = json.loads(pq.read_schema(out / "table.parquet").metadata[b"hybridlab"])
    assert meta["kind"] == "grid" and meta["shape"] == [4, 4]
    csv = pd.read_csv(out / "table.csv")
    assert "specimen.f0_b [kN]" in csv.columns and "E_s [cm]" in csv.columns
    np.testing.assert_allclose(csv["E_s [cm]"], frame["E_s"], rtol=1e-15)
    resolved = tomllib.loads((out / "resolved.toml").read_text())
    assert resolved["sweep"]["grid"]["specimen.f0_b"] == f0
    assert resolved["structure"]["mass"] == "248530.0 kg"
    assert (out / "test.toml").read_text() == tomli_w.dumps(document)
    log = (out / "sweep.log").read_text()
    assert log.count("ran chunk") == 4 and "16 members in 4 chunks of 5" in log


def test_sweep_plot_draws_maps_scatter_and_histograms(
    grid16, capsys: pytest.CaptureFixture[str]
) -> None:
    out = grid16[0]
    args = ["sweep-plot", str(out), "--x", "specimen.f0_b", "--y", "specimen.c0"]
    assert main([*args, "--z", "E_s"]) == 0
    assert main([*args, "--scatter", "--z", "E_f"]) == 0
    assert main(["sweep-plot", str(out), "--hist", "E_de"]) == 0
    for name in ("map_E_s", "scatter_specimen.c0_specimen.f0_b", "hist_E_de"):
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    energy = pd.read_parquet(out / "table.parquet")["E_de"].tolist()
    mean, std = statistics.mean(energy), statistics.stdev(energy)
    assert f"mean {mean:.6g} kJ, standard deviation {std:.6g} kJ over 16 of 16" in printed
    assert main([*args, "--z", "E_q"]) == 2
    assert "--z E_q: no such column" in capsys.readouterr().err


def test_statistics_leave_out_members_without_a_value() -> None:
    stats = column_statistics(np.array([1.0, np.nan, 2.0, 4.0, np.inf]))
    assert stats.count == 3 and stats.members == 5
    assert stats.mean == pytest.approx(7 / 3) and stats.std == pytest.approx(
        statistics.stdev([1.0, 2.0, 4.0])
    )
