"""The OpenSees recipe of docs/networking.md, run as it is printed there.

The two command lines (the site, then ``hybridlab opensees``) are read from the page and
run from the repository's root with this environment's ``hybridlab`` standing for the
page's ``.venv/bin/hybridlab``; the loader path is left as the shell has it, since setting
it is the command's job.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybridlab.signals.records import records_folder

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "networking.md"
HYBRIDLAB = ".venv/bin/hybridlab"
"""How the page names the command (a clone after ``make demo``)."""


def shell_lines(page: Path) -> list[str]:
    """Every line of the page's ``sh`` code blocks."""
    blocks = re.findall(r"^```sh\n(.*?)^```", page.read_text(), flags=re.S | re.M)
    return [line for block in blocks for line in block.splitlines() if line.strip()]


def documented(prefix: str) -> list[str]:
    """The page's one command line that starts with ``prefix``, as an argument list with
    this environment's ``hybridlab`` for the page's."""
    lines = [line for line in shell_lines(PAGE) if line.startswith(prefix)]
    assert len(lines) == 1, f"{PAGE} should show one '{prefix} …' line, has {lines}"
    argv = shlex.split(lines[0])
    return [str(Path(sys.executable).parent / "hybridlab"), *argv[1:]]


def peaks(stdout: str) -> np.ndarray:
    """The peak displacements and story forces the model printed, floor by floor."""
    found = re.findall(
        r"floor: peak displacement ([0-9.e+-]+) m, peak story force ([0-9.e+-]+) N", stdout
    )
    assert len(found) == 2, stdout
    return np.array(found, dtype=float)


@pytest.mark.slow
def test_the_documented_opensees_recipe_runs_and_prints_its_result() -> None:
    site = documented(f"{HYBRIDLAB} site serve ")
    model = documented(f"{HYBRIDLAB} opensees ")
    at = model.index("--record") + 1
    record = ROOT / model[at]
    if not record.is_file():  # the page's folder beside the checkout, else the configured one
        record = records_folder() / record.name
        model[at] = str(record)
    if not record.is_file():
        pytest.skip(f"ground-motion record {record} is absent")
    port = int(site[site.index("--port") + 1])
    with socket.socket() as probe:
        assert probe.connect_ex(("127.0.0.1", port)) != 0, f"port {port} is already taken"
    output = ROOT / model[model.index("-o") + 1]
    output.unlink(missing_ok=True)
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    server = subprocess.Popen(
        site, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    try:
        assert server.stdout is not None
        banner = server.stdout.readline()
        assert f"to genericClient at 127.0.0.1:{port}" in banner, banner + server.stderr.read()
        proc = subprocess.run(
            model, cwd=ROOT, capture_output=True, text=True, env=env, timeout=300
        )
        counters, _ = server.communicate(timeout=30)
    finally:
        if server.poll() is None:
            server.send_signal(signal.SIGINT)
            server.wait(timeout=10)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"wrote {model[model.index('-o') + 1]}" in proc.stdout
    assert "1000 steps of 0.01 s" in proc.stdout
    assert json.loads(counters.strip().splitlines()[-1])["commits"] == 1000
    # what it printed is what it wrote: the peaks of the saved response
    saved = np.load(output)
    expected = np.column_stack(
        [np.abs(saved["u"]).max(axis=0), np.abs(saved["story_force"]).max(axis=0)]
    )
    np.testing.assert_allclose(peaks(proc.stdout), expected, rtol=1e-4)
    # and a real response: the served 2.0e6 N/m spring as first story, the first floor's
    # static deflection under the peak story shear, u1 = V1 / k1
    assert expected[0, 0] == pytest.approx(expected[0, 1] / 2.0e6, rel=1e-6)
