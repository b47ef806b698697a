"""The HTML report in a real browser: headless Chromium driven over the DevTools protocol
(:mod:`browser`)."""

from __future__ import annotations

import base64
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from browser import HEIGHT, NO_CHROMIUM, WIDTH, DevTools, chromium_fixture  # noqa: F401

ROOT = Path(__file__).resolve().parents[2]
SINE = ROOT / "examples" / "ifdl_sdof_sine.toml"

pytestmark = [pytest.mark.slow, NO_CHROMIUM]


def hybridlab(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("hybridlab", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "hybridlab.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=600)


def _overflow(devtools: DevTools) -> dict[str, int]:
    return devtools.evaluate(
        "({scroll: document.documentElement.scrollWidth, inner: window.innerWidth, "
        "client: document.documentElement.clientWidth, "
        "height: document.documentElement.scrollHeight})"
    )


def _screenshots(devtools: DevTools, stem: Path, height: int) -> list[Path]:
    """The viewport and the whole page as PNG files ``<stem>_1280x900.png``, ``_full.png``."""
    view = stem.with_name(f"{stem.name}_{WIDTH}x{HEIGHT}.png")
    view.write_bytes(base64.b64decode(devtools.call("Page.captureScreenshot")["data"]))
    full = stem.with_name(f"{stem.name}_full_page.png")
    clip = {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": 1}
    data = devtools.call("Page.captureScreenshot", captureBeyondViewport=True, clip=clip)
    full.write_bytes(base64.b64decode(data["data"]))
    for path in (view, full):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return [view, full]


def open_page(chromium, page: Path):
    """The page opened at the test viewport, loaded."""
    devtools = chromium(page.as_uri())
    devtools.call(
        "Emulation.setDeviceMetricsOverride",
        width=WIDTH,
        height=HEIGHT,
        deviceScaleFactor=1,
        mobile=False,
    )
    _wait_loaded(devtools, page.as_uri())
    return devtools


def _wait_loaded(devtools: DevTools, url: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while devtools.evaluate("location.href + ' ' + document.readyState") != f"{url} complete":
        if time.monotonic() > deadline:
            raise TimeoutError("the report did not finish loading")
        time.sleep(0.1)
    devtools.evaluate(
        "Promise.all([...document.images].map(i => i.decode().catch(() => null))).then(() => 1)"
    )


def test_report_renders_in_chromium_after_moving(tmp_path: Path, chromium) -> None:
    result = tmp_path / "run" / "sine.h5"
    proc = hybridlab("run", str(SINE), "-o", str(result))
    assert proc.returncode == 0, proc.stderr
    proc = hybridlab("report", str(result), "-o", str(tmp_path / "report"))
    assert proc.returncode == 0, proc.stderr
    # the page alone, somewhere else: the run, the report folder and its neighbours are gone
    moved = tmp_path / "mailed" / "sine report.html"
    moved.parent.mkdir()
    shutil.move(tmp_path / "report" / "index.html", moved)
    shutil.rmtree(tmp_path / "report")
    shutil.rmtree(tmp_path / "run")

    devtools = open_page(chromium, moved)
    assert devtools.evaluate("document.title").startswith("hybridlab report")

    images = devtools.evaluate(
        "[...document.images].map(i => ({src: i.src.slice(0, 22), complete: i.complete, "
        "w: i.naturalWidth, h: i.naturalHeight, shown: i.getBoundingClientRect().width}))"
    )
    assert len(images) == 4, images
    for image in images:
        assert image["src"] == "data:image/png;base64,", image
        assert image["complete"] and image["w"] > 0 and image["h"] > 0, image
        assert 0 < image["shown"] <= WIDTH, image

    size = _overflow(devtools)
    assert size["inner"] == WIDTH, size
    assert size["scroll"] <= size["inner"], size  # nothing overflows horizontally
    assert size["scroll"] <= size["client"], size  # not even under the scrollbar

    for path in _screenshots(devtools, tmp_path / "report", size["height"]):
        print(f"screenshot: {path}")


def test_wide_batch_and_long_texts_do_not_overflow(tmp_path: Path, chromium) -> None:
    """40 batch members, unbreakable names and messages: the page still fits 1280 px."""
    from hybridlab.contracts import Event
    from hybridlab.engine.result import Result
    from hybridlab.report.html import render_report

    rng = np.random.default_rng(0)
    names = ("slab_displacement", "slab_velocity", "damper_force")
    names += ("shaker_relative_velocity", "shaker_force")
    long = "x" * 400
    result = Result(
        dt=1e-3,
        signals={k: rng.normal(size=(40, 300)) for k in names},
        units=dict.fromkeys(names, "m"),
        config=f'[run]\nmethod = "{long}"\n',
        method="ifdl",
        events=[Event(0.1, "trip_" + long, "message_" + long)],
        timing={"wall_time": 1.0, "ticks": 300.0, "member_ticks": 12000.0},
        attributes={"source_file": "/" + long + ".toml", "source_text": long},
    )
    page = tmp_path / "wide.html"
    page.write_text(render_report(result, reference=result.member(0)), encoding="utf-8")
    devtools = open_page(chromium, page)
    assert devtools.evaluate("document.images.length") == 1  # hysteresis only
    assert devtools.evaluate("[...document.images].every(i => i.complete && i.naturalWidth > 0)")
    size = _overflow(devtools)
    assert size["scroll"] <= size["inner"] and size["scroll"] <= size["client"], size
    # the wide tables scroll inside their boxes instead
    widest = devtools.evaluate(
        "Math.max(...[...document.querySelectorAll('.scroll')].map(d => d.scrollWidth))"
    )
    assert widest > WIDTH
    for path in _screenshots(devtools, tmp_path / "wide", size["height"]):
        print(f"screenshot: {path}")
