"""``hybridlab runs compare --figures``: the six base-isolation examples in the planes of
001 Figs. 12–17, one point per run, from the catalogue."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hybridlab.catalogue.entry import Entry
from hybridlab.catalogue.store import Catalogue
from hybridlab.commands.runs import plane_points

ROOT = Path(__file__).resolve().parents[2]
LAWS = ("passive0A", "ef1", "ef2", "lqr1", "lqr2", "lqr3")


def _hybridlab(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "hybridlab.cli", *args],
        capture_output=True, text=True, cwd=ROOT, timeout=600, env=env,
    )  # fmt: skip


@pytest.mark.slow
def test_compare_draws_the_peak_and_rms_planes_of_the_six_laws(
    tmp_path: Path, records_dir: Path
) -> None:
    catalogue = tmp_path / "catalogue.sqlite"
    env = dict(os.environ, HYBRIDLAB_CATALOGUE=str(catalogue), PYTHONPATH=str(ROOT / "src"))
    runs = [  # the six at once, as a lab's parallel runs write one catalogue
        subprocess.Popen(
            [sys.executable, "-m", "hybridlab.cli", "run",
             str(ROOT / "examples" / f"base_isolation_rths_{law}.toml"), "--duration", "3 s",
             "-o", str(tmp_path / f"{law}.h5")],
            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        for law in LAWS
    ]  # fmt: skip
    for run in runs:
        _, err = run.communicate(timeout=600)
        assert run.returncode == 0, err
    store = Catalogue.open(str(catalogue))
    entries = store.select()
    assert len(entries) == 6
    found = store.indices_of([e["id"] for e in entries])
    for plane, reduce in (("peak", lambda y: np.max(np.abs(y))),
                          ("rms", lambda y: np.sqrt(np.mean(y**2)))):  # fmt: skip
        points, titles = plane_points(entries, found, plane)
        assert [t.split(" ×")[0] for t in titles] == [
            "elcentro_1940_ns_peknold", "kobe_1995_takatori_000",
            "northridge_1994_sylmar_fn_fp_cmps2",
        ]  # fmt: skip
        for entry, point in zip(entries, points, strict=True):
            with h5py.File(entry["result_path"], "r") as h5:
                x = h5["signals/isolation_displacement"][()] * 100.0  # cm
                a = h5["signals/absolute_acceleration"][()]
            np.testing.assert_allclose(point.displacement, [reduce(v) for v in x], rtol=1e-12)
            np.testing.assert_allclose(point.acceleration, [reduce(v) for v in a], rtol=1e-12)
        # the six control laws are six distinct points
        assert len({round(float(p.displacement[0]), 9) for p in points}) == 6
    ids = [str(e["id"]) for e in entries]
    figures = tmp_path / "planes"
    proc = _hybridlab("runs", "compare", *ids, "--figures", str(figures), env=env)
    assert proc.returncode == 0, proc.stderr
    for plane in ("peak", "rms"):
        png = figures / f"plane_{plane}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {png}" in proc.stdout
    again = _hybridlab("runs", "compare", *ids, "--figures", str(figures), env=env)
    assert again.returncode == 2 and "--force" in again.stderr
    ifdl = Entry(kind="run", result_path="/lab/ifdl.h5", result_sha256="0" * 64,
                 stop_reason="completed", method="ifdl", config="", members=1, duration=1.0,
                 indices={"E_s": (np.array([12.0]), "%")})  # fmt: skip
    demo_id = str(store.add(ifdl))
    refused = _hybridlab(
        "runs", "compare", ids[0], demo_id, "--figures", str(tmp_path / "x"), env=env
    )
    assert refused.returncode == 2 and "no base-isolation indices" in refused.stderr
    assert refused.stderr.count("\n") == 1
