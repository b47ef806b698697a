"""SIGINT and SIGTERM end a virtual run at the next chunk of ticks, with every sample so
far and an ``interrupted`` event; the handlers in place before are restored.

Each case runs in its own process (a signal sent to the test's own process would reach
the test runner): the run of the IFDL sine example, in chunks of 1,000 ticks, sends the
signal to itself from its progress callback after 3,000 ticks, so the run must stop at
exactly 3,000 — not at the end of the record (10,001 ticks), not one chunk later.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ifdl_sdof_sine.toml"

SCRIPT = textwrap.dedent(
    """
    import json, os, signal, sys, tomllib
    from pathlib import Path
    from hybridlab.config import prepare
    from hybridlab.engine.executor import run_virtual

    signum, example = int(sys.argv[1]), Path(sys.argv[2])
    test = prepare(tomllib.loads(example.read_text()), example.parent)
    before = signal.getsignal(signum)
    sent = []

    def progress(k, n):
        if k >= 3000 and not sent:
            sent.append(k)
            os.kill(os.getpid(), signum)

    result = run_virtual(test.method, chunk=1000, progress=progress)
    print(json.dumps({
        "sent": sent,
        "n_steps": result.n_steps,
        "events": [[e.kind, e.time] for e in result.events],
        "restored": signal.getsignal(signum) is before,
        "dt": result.dt,
    }))
    """
)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_stop_signal_ends_a_virtual_run_at_the_next_chunk(signum: int) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(int(signum)), str(EXAMPLE)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["sent"] == [3000]
    assert out["n_steps"] == 3000  # ticks 0 … 2999, not the record's 10,001
    assert out["events"] == [["interrupted", pytest.approx(3000 * out["dt"])]]
    assert out["restored"]
