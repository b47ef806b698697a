"""Every example runs in full within the limits of its rig, or trips as it documents.

An example that demonstrates a limit trip says so in its first comment lines
(``# Trip demonstration: …``) and must then stop with a trip (exit 3); every other one must
run to its end (exit 0) with no trip, every limited channel's peak below its limit. A sweep
file runs through ``hybridlab sweep`` with a few members; examples that read the records of
``../shared/records`` skip when that folder is absent.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from test_cli import EXAMPLES, hybridlab

from hybridlab.engine.result import Result

pytestmark = [pytest.mark.slow, pytest.mark.examples]

NOT_RUN = {
    "site_linear_spring.toml": "an experimental site for `hybridlab site serve`",
    "openfresco_spring_lab.toml": "a lab for `hybridlab lab serve --protocol openfresco`",
    "rths_sdof_openfresco.toml": "a real-time test against a running OpenFresco target "
    "(tests/net/test_net_openfresco.py runs it)",
    "multi_site_lab_east.toml": "a lab for `hybridlab lab serve`",
    "multi_site_two_columns.toml": "runs against its served lab (tests/net/test_multi_site.py)",
}
"""Examples that are no test to run, and what they are."""

TESTS = sorted(p for p in EXAMPLES.glob("*.toml") if p.name not in NOT_RUN)
TRIP = re.compile(r"^# Trip demonstration:", re.MULTILINE)


def _header(text: str) -> str:
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line)
    return "\n".join(lines)


def _small_sweep(text: str, records: Path | None, folder: Path) -> Path:
    """The sweep file with two draws of its Monte Carlo and the first two values of each grid
    key, its records read from where they are."""
    if records is not None:
        text = text.replace("../../shared/records", records.as_posix())
    document = tomllib.loads(text)
    sweep = document["sweep"]
    if "montecarlo" in sweep:
        sweep["montecarlo"]["draws"] = min(sweep["montecarlo"]["draws"], 2)
    for key, values in sweep.get("grid", {}).items():
        sweep["grid"][key] = values[:2]
    small = folder / "small_sweep.toml"
    small.write_text(tomli_w.dumps(document), encoding="utf-8")
    return small


@pytest.mark.parametrize("example", TESTS, ids=[p.stem for p in TESTS])
def test_example_runs_within_its_limits(example: Path, tmp_path: Path, request) -> None:
    text = example.read_text()
    records = request.getfixturevalue("records_dir") if "shared/records" in text else None
    if "sweep" in tomllib.loads(text):
        small = _small_sweep(text, records, tmp_path)
        out = tmp_path / "sweep"
        proc = hybridlab("sweep", "-q", str(small), "-o", str(out), "--workers", "1")
        assert proc.returncode == 0, proc.stderr
        status = pd.read_parquet(out / "table.parquet")["status"]
        assert (status == "completed").all(), status.value_counts().to_dict()
        return
    out = tmp_path / "run.h5"
    proc = hybridlab("run", "-q", str(example), "-o", str(out))
    result = Result.load(out)
    trips = [e for e in result.events if e.kind == "limit_trip"]
    if TRIP.search(_header(text)):
        assert proc.returncode == 3 and trips, proc.stdout + proc.stderr
        return
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert not trips
    config = tomllib.loads(text)
    use = result.attributes.get("limit_use", {})
    if "limits" in config:
        assert use, f"{example.name} sets [limits] but the run used none"
    for name, u in use.items():
        peaks, limits = np.array(u["peak"], float), np.array(u["limit"], float)
        assert np.all(peaks < limits), f"{name}: {peaks} of {limits}"
