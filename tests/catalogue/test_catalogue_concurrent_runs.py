"""Eight `hybridlab run` processes at once, registering in one SQLite catalogue, lose no
entry (the store's own concurrency test, 8 writers of 20 entries, runs against SQLite and
PostgreSQL in test_catalogue.py)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hybridlab.catalogue.store import Catalogue

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "ifdl_sdof_demo.toml"


@pytest.mark.slow
def test_eight_concurrent_runs_lose_no_entry(tmp_path: Path) -> None:
    location = str(tmp_path / "catalogue.sqlite")
    env = dict(os.environ, HYBRIDLAB_CATALOGUE=location, PYTHONPATH=str(ROOT / "src"))
    outs = [tmp_path / f"run{i}.h5" for i in range(8)]
    runs = [
        subprocess.Popen(
            [sys.executable, "-m", "hybridlab.cli", "run", str(DEMO), "--duration", "0.5 s",
             "-o", str(out)],
            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        for out in outs
    ]  # fmt: skip
    said = []
    for run in runs:
        out, err = run.communicate(timeout=600)
        assert run.returncode == 0, err
        assert "hybridlab: warning" not in err, err
        said.append(out)
    entries = Catalogue.open(location).select()
    assert sorted(e["result_path"] for e in entries) == sorted(str(o.resolve()) for o in outs)
    assert len({e["id"] for e in entries}) == 8
    for entry in entries:
        digest = hashlib.sha256(Path(entry["result_path"]).read_bytes()).hexdigest()
        assert entry["result_sha256"] == digest
        assert any(f"catalogued as run {entry['id']} " in text for text in said)
    found = Catalogue.open(location).indices_of([e["id"] for e in entries])
    assert all(len(rows) > 0 for rows in found.values())
