"""The live monitor in a real browser: headless Chromium (:mod:`browser`) on the page of a
real ``run --realtime --monitor``, and on the replay of a result file.

What the page holds (``window.monitor``, the limit bars' ``data-`` attributes, the events
list) is compared with the run's own result file at the same sample times: every point the
page shows is a sample of the recording (at multiples of the decimation step), the
tracking error and its RMS follow the clock of docs/engine.md (the measurement read at
``t_i`` is recorded at sample ``i − 1``), the limit bars are ``|x| / limit``.
"""

from __future__ import annotations

import base64
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from browser import NO_CHROMIUM, DevTools, chromium_fixture  # noqa: F401

ROOT = Path(__file__).resolve().parents[2]
LAB = ROOT / "examples" / "ifdl_sdof_sine_lab.toml"
CASE1 = ROOT / "examples" / "rths_benchmark_case1.toml"

pytestmark = [pytest.mark.slow, NO_CHROMIUM]


def _start(tmp_path: Path, *args: str) -> subprocess.Popen[str]:
    env = os.environ | {
        "HYBRIDLAB_CATALOGUE": str(tmp_path / "catalogue.sqlite"),
        "PYTHONPATH": str(ROOT / "src"),
    }
    return subprocess.Popen(
        [sys.executable, "-m", "hybridlab.cli", *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _line(proc: subprocess.Popen[str], pattern: str, timeout: float = 240.0) -> re.Match[str]:
    """The first line of the command's stdout that matches ``pattern``."""
    assert proc.stdout is not None
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        seen.append(line)
        if match := re.search(pattern, line):
            return match
    proc.kill()
    raise AssertionError(f"no line {pattern!r} in:\n{''.join(seen)}{proc.stderr.read()}")


def _wait(devtools: DevTools, expression: str, timeout: float = 60.0) -> Any:
    """The value of ``expression`` once truthy (an error, e.g. a page still loading: not)."""
    guarded = f"(() => {{ try {{ return {expression}; }} catch (e) {{ return null; }} }})()"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if value := devtools.evaluate(guarded):
            return value
        time.sleep(0.1)
    raise TimeoutError(expression)


def _screenshot(devtools: DevTools, path: Path) -> None:
    path.write_bytes(base64.b64decode(devtools.call("Page.captureScreenshot")["data"]))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    print(f"screenshot: {path}")


SNAPSHOT = """({t: monitor.t, series: monitor.series, sx: monitor.sx, sy: monitor.sy,
  error: monitor.error, rms: monitor.rms, samples: monitor.samples, fei: monitor.feiNow,
  histogram: monitor.histogram, overruns: monitor.overruns, ticks: monitor.ticks,
  header: monitor.header,
  bars: [...document.querySelectorAll('.bar')].map(b => ({name: b.dataset.limit,
    margin: Number(b.dataset.margin), peak: Number(b.dataset.peak)})),
  last: Object.fromEntries([...document.querySelectorAll('.last-value')].map(
    c => [c.dataset.channel, Number(c.dataset.value)])),
  events: [...document.querySelectorAll('#events li')].map(li => ({kind: li.dataset.kind,
    text: li.textContent}))})"""


def _recording(path: Path) -> tuple[dict[str, np.ndarray], float, dict[str, np.ndarray]]:
    with h5py.File(path, "r") as h5:
        signals = {k: h5["signals"][k][0] for k in h5["signals"]}
        timing = {k: h5["timing"][k][()] for k in h5["timing"]} if "timing" in h5 else {}
        return signals, float(h5.attrs["dt"]), timing


def _check_against_file(snap: dict[str, Any], signals: dict[str, np.ndarray], dt: float) -> None:
    """Every point of the page is the file's sample at the same time (module docstring)."""
    header = snap["header"]
    step = header["step"]
    t = np.array(snap["t"])
    i = np.rint(t / dt).astype(int)
    np.testing.assert_allclose(i * dt, t, rtol=0, atol=1e-9)
    assert np.all(i[:-1] % step == 0) and np.all(np.diff(i) > 0)
    for name, values in snap["series"].items():
        np.testing.assert_array_equal(np.array(values, dtype=float), signals[name][i], name)
    ref = signals[header["reference"]]
    measured = signals[header["measured"]]
    read = np.concatenate(([0.0], measured[:-1]))  # the reading at t_i, recorded at i − 1
    np.testing.assert_array_equal(np.array(snap["sx"], dtype=float), ref[i])
    np.testing.assert_array_equal(np.array(snap["sy"], dtype=float), read[i])
    error = read - ref
    np.testing.assert_allclose(np.array(snap["error"], dtype=float), error[i], rtol=0, atol=0)
    rms = np.sqrt(np.cumsum(error**2) / np.arange(1, error.size + 1))
    np.testing.assert_allclose(np.array(snap["rms"], dtype=float), rms[i], rtol=1e-9)
    n = snap["samples"]
    limits = {lim["name"]: lim for lim in header["limits"]}
    assert {b["name"] for b in snap["bars"]} == set(limits)
    for bar in snap["bars"]:
        lim = limits[bar["name"]]
        x = np.abs(signals[lim["channel"]][:n])
        bound = lim["limit"] / _display_scale(lim["unit"])
        assert bar["margin"] == pytest.approx(x[-1] / bound, rel=1e-12), bar
        assert bar["peak"] == pytest.approx(x.max() / bound, rel=1e-12), bar


def _display_scale(unit: str) -> float:
    """SI → display unit of the limits of the two examples (000 Table 5.1, the benchmark)."""
    return {"cm": 100.0, "kine": 100.0, "A": 1.0, "kN": 1e-3}[unit]


def test_live_monitor_of_a_real_time_run(tmp_path: Path, chromium) -> None:
    out = tmp_path / "live.h5"
    proc = _start(
        tmp_path, "run", str(LAB), "--realtime", "--monitor", "--duration", "40 s",
        "--allow-overruns", "-o", str(out),
    )  # fmt: skip
    try:
        found = _line(proc, r"monitor: (http://127\.0\.0\.1:\d+/)\s+stop token: (\S+)")
        url, token = found[1], found[2]
        devtools = chromium(url)
        devtools.call("Emulation.setDeviceMetricsOverride", width=1280, height=1400,
                      deviceScaleFactor=1, mobile=False)  # fmt: skip
        _wait(devtools, "monitor.header !== null && monitor.time > 4.5")
        first = devtools.evaluate("({time: monitor.time, n: monitor.t.length})")
        time.sleep(1.0)
        later = devtools.evaluate(SNAPSHOT)
        # the channels move: more points, later time, values that change
        assert len(later["t"]) > first["n"] and later["t"][-1] > first["time"]
        for name, values in later["series"].items():
            assert np.ptp(np.array(values[-50:], dtype=float)) > 0, name
        assert [c["role"] for c in later["header"]["key"]] == ["command", "measured"]
        assert later["ticks"] >= later["samples"] - 1 and sum(later["histogram"]) == later["ticks"]

        # the stop without the token, or with another, is refused; the run goes on
        for given in ("", token[::-1]):
            devtools.evaluate(
                f"document.getElementById('token').value = {given!r}; "
                "document.getElementById('stop-answer').dataset.status = ''; "
                "document.getElementById('stop').click()"
            )
            status = _wait(devtools, "document.getElementById('stop-answer').dataset.status")
            assert status == "403"
        assert "token" in devtools.evaluate("document.getElementById('stop-answer').textContent")
        before = devtools.evaluate("monitor.time")
        time.sleep(0.5)
        assert devtools.evaluate("monitor.time") > before and proc.poll() is None
        _screenshot(devtools, tmp_path / "monitor_live.png")

        devtools.evaluate(
            f"document.getElementById('token').value = {token!r}; "
            "document.getElementById('stop-answer').dataset.status = ''; "
            "document.getElementById('stop').click()"
        )
        assert _wait(devtools, "document.getElementById('stop-answer').dataset.status") == "202"
        proc.wait(120)
        assert proc.returncode == 130, proc.stderr.read()
        _wait(devtools, "document.getElementById('state').className === 'ended'", 30)
        final = devtools.evaluate(SNAPSHOT)
        _screenshot(devtools, tmp_path / "monitor_stopped.png")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()

    signals, dt, timing = _recording(out)
    _check_against_file(later, signals, dt)
    _check_against_file(final, signals, dt)
    n_file = signals["shaker_velocity_command"].size
    assert final["samples"] == n_file and final["t"][-1] == pytest.approx((n_file - 1) * dt)
    # the stop: an interrupted event on the page and in the file
    kinds = [e["kind"] for e in final["events"]]
    assert kinds == ["interrupted"], final["events"]
    assert "monitor page" in final["events"][0]["text"]
    with h5py.File(out, "r") as h5:
        assert "interrupted" in [k.decode() for k in h5["events/kind"][()]]
    # timing: the file's lateness and compute time of every tick, binned from 0 to dt
    lateness, compute = timing["lateness"], timing["compute"]
    assert final["ticks"] == lateness.size
    assert final["overruns"] == int(np.count_nonzero(lateness + compute > dt))
    bins = np.minimum((lateness / dt * 20).astype(int), 20)
    assert final["histogram"] == np.bincount(bins, minlength=21).tolist()
    # the page shows the last sample in its table
    for name, value in final["last"].items():
        assert value == signals[name][-1], name
    # a 1 Hz sine test: over its last 4 s before the stop the FEI's dominant frequency is
    # the excitation's
    assert later["fei"]["f_eq"] == pytest.approx(1.0, abs=0.1)
    assert 0.5 < later["fei"]["A"] < 1.5


def test_replay_shows_the_file_final_values(tmp_path: Path, chromium, records_dir) -> None:
    out = tmp_path / "case1.h5"
    run = _start(tmp_path, "run", str(CASE1), "-o", str(out))
    _, err = run.communicate(timeout=600)
    assert run.returncode == 0, err
    proc = _start(tmp_path, "monitor", str(out), "--speed", "20")
    try:
        url = _line(proc, r"monitor: (http://127\.0\.0\.1:\d+/)")[1]
        devtools = chromium(url)
        assert _wait(devtools, "monitor.header && monitor.header.title").startswith("case1.h5")
        _wait(devtools, "document.getElementById('state').className === 'ended'", 60)
        final = devtools.evaluate(SNAPSHOT)
        _screenshot(devtools, tmp_path / "monitor_replay.png")
        answer = devtools.evaluate(
            "fetch('/stop', {method: 'POST', body: '{}'}).then(r => r.status)"
        )
        assert answer == 409  # a replay has no run to stop
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
    assert proc.returncode == 0, proc.stderr.read()
    signals, dt, _ = _recording(out)
    _check_against_file(final, signals, dt)
    n = signals["target_displacement_1"].size
    assert final["samples"] == n
    assert [c["role"] for c in final["header"]["key"]] == ["target", "command", "measured"]
    for name, value in final["last"].items():
        assert value == signals[name][-1], name
    peak = np.abs(signals["specimen_force"]).max()
    assert final["bars"][0]["peak"] == pytest.approx(peak / 8900.0, rel=1e-12)
    assert final["histogram"] is None  # a virtual run has no tick timing
