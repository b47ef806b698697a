"""Shared fixtures, and the ``records`` marker of the tests that read ground-motion records.

The records are not part of the repository: they live in the records folder of
:func:`hybridlab.signals.records.records_folder` (``$HYBRIDLAB_RECORDS``, else
``../shared/records`` beside the checkout). A test needs it when it

- is marked ``@pytest.mark.records``,
- asks for the ``records_dir`` fixture, or
- is parametrized by an example file whose ``[excitation]`` reads a record (marked here,
  at collection, from the examples themselves).

Without the folder every such test skips, naming the folder; with it every one runs.

**Tests that keep time.** The tests of the files in :data:`ALONE` pace runs on the wall
clock, serve or connect sockets with deadlines, drive a browser, or measure a delay through
a link; they get the ``alone`` marker. `make test` runs every other test on both cores
(pytest-xdist, a file per worker) and then these one at a time on a quiet machine, so that
no test's timing depends on another test running beside it, even at the lowest priority
(docs/testing.md).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from hybridlab.signals.records import ENVIRONMENT_VARIABLE, records_folder, records_used

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
RECORDS = records_folder()
ABSENT = (
    f"ground-motion records folder {RECORDS} is absent (set {ENVIRONMENT_VARIABLE}; "
    "`hybridlab records` lists the records and their sources)"
)
ALONE = frozenset(
    {
        "cli/test_cli_check_links.py",
        "cli/test_cli_realtime.py",
        "cli/test_cli_realtime_verdict.py",
        "engine/test_engine_realtime.py",
        "engine/test_engine_recording_live.py",
        "engine/test_engine_timing_verdict.py",
        "engine/test_faults.py",
        "methods/test_rths_opensees.py",
        "methods/test_rths_opensees_imposed.py",
        "monitor/test_monitor_beside_the_loop.py",
        "monitor/test_monitor_browser.py",
        "monitor/test_monitor_scopes.py",
        "net/test_attacks.py",
        "net/test_multi_site.py",
        "net/test_net_cli.py",
        "net/test_net_frames.py",
        "net/test_net_fuzz.py",
        "net/test_net_lab_server.py",
        "net/test_net_openfresco.py",
        "net/test_net_opensees.py",
        "net/test_net_opensees_recipe.py",
        "net/test_net_security.py",
        "net/test_udp_frames.py",
        "report/test_report_html_browser.py",
        "sweep/test_sweep_dask.py",
    }
)
"""Test files (relative to ``tests/``) that run alone: the module docstring."""
RECORD_EXAMPLES = frozenset(
    example.name for users in records_used(EXAMPLES.glob("*.toml")).values() for example in users
)
"""File names of the examples that read a record."""


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "records: reads ground-motion records; skipped when their folder is absent"
    )
    config.addinivalue_line(
        "markers",
        "alone: keeps time (pacing, sockets, a browser, a delay through a link); run alone",
    )


def _names_a_record_example(value: object) -> bool:
    if not isinstance(value, str | Path):
        return False
    name = Path(value).name
    return name in RECORD_EXAMPLES or f"{name}.toml" in RECORD_EXAMPLES


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    here = Path(__file__).resolve().parent
    for item in items:
        if item.path.resolve().relative_to(here).as_posix() in ALONE:
            item.add_marker(pytest.mark.alone)
        params = getattr(getattr(item, "callspec", None), "params", {})
        if "records_dir" in getattr(item, "fixturenames", ()) or any(
            _names_a_record_example(v) for v in params.values()
        ):
            item.add_marker(pytest.mark.records)


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("records") is not None and not RECORDS.is_dir():
        pytest.skip(ABSENT)


@pytest.fixture
def records_dir() -> Path:
    """The ground-motion records folder (the test skips when it is absent, also when the
    fixture is asked for inside another one, which collection cannot see)."""
    if not RECORDS.is_dir():
        pytest.skip(ABSENT)
    return RECORDS


# Runs in the tests register in a catalogue of their own, not in the user's
os.environ.setdefault(
    "HYBRIDLAB_CATALOGUE",
    str(Path(tempfile.mkdtemp(prefix="hybridlab-test-catalogue-")) / "catalogue.sqlite"),
)
