"""The figure of docs/monitor.md: the monitor page of a real-time run, in Chromium.

A 10 s real-time run of ``examples/ifdl_sdof_sine_lab.toml`` is replayed at once
(``hybridlab monitor --speed inf``) and the page is captured by headless Chromium
(Debian's ``chromium``). Run from the repository root:
``.venv/bin/python docs/figures/make_monitor_figures.py``.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures" / "monitor_page.png"
CHROMIUM = shutil.which("chromium") or "chromium"
"""Debian's headless Chromium, found on the PATH."""


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / "sine_lab.h5"
        env = dict(os.environ, HYBRIDLAB_CATALOGUE="off")
        cli = [sys.executable, "-m", "hybridlab.cli"]
        subprocess.run(
            [*cli, "run", str(ROOT / "examples" / "ifdl_sdof_sine_lab.toml"), "--realtime",
             "--allow-overruns", "-o", str(result)],
            check=True, env=env, cwd=ROOT,
        )  # fmt: skip
        server = subprocess.Popen(
            [*cli, "monitor", str(result), "--speed", "inf"],
            stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT,
        )  # fmt: skip
        try:
            assert server.stdout is not None
            url = re.search(r"(http://\S+)", server.stdout.readline())[1]
            subprocess.run(
                [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp}/p",
                 "--window-size=1280,1560", "--hide-scrollbars", "--virtual-time-budget=5000",
                 f"--screenshot={OUT}", url],
                check=True, capture_output=True,
            )  # fmt: skip
        finally:
            server.send_signal(signal.SIGINT)
            server.wait(30)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
