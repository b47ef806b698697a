"""The fair scheduler's shortest slice for a loop without a real-time class, read back from
the kernel's own account of the thread (``/proc/thread-self/sched``, ``se.slice`` in ns)."""

from __future__ import annotations

import platform
import re
import threading
from pathlib import Path

import pytest

from hybridlab.engine.fair_slice import SHORTEST_SLICE, ask_short_slice, restore_default_slice

SCHED = Path("/proc/thread-self/sched")


def _slice_ns() -> int | None:
    found = re.search(r"^se\.slice\s*:\s*(\d+)", SCHED.read_text(), re.MULTILINE)
    return int(found.group(1)) if found else None


def _kernel_at_least(major: int, minor: int) -> bool:
    found = re.match(r"(\d+)\.(\d+)", platform.release())
    return found is not None and (int(found.group(1)), int(found.group(2))) >= (major, minor)


@pytest.mark.skipif(not SCHED.exists(), reason="no /proc/thread-self/sched: not Linux")
def test_the_slice_is_granted_as_the_kernel_reports_it_and_given_back() -> None:
    seen: dict[str, object] = {}

    def loop_thread() -> None:  # a thread of its own, as the loop is the run's
        seen["before"] = _slice_ns()
        seen["granted"] = ask_short_slice()
        seen["during"] = _slice_ns()
        restore_default_slice()
        seen["after"] = _slice_ns()

    thread = threading.Thread(target=loop_thread)
    thread.start()
    thread.join()
    if seen["before"] is None:  # a kernel without EEVDF's per-task slice
        assert seen["granted"] is False
        return
    assert seen["granted"] == (seen["during"] == round(SHORTEST_SLICE * 1e9))
    if _kernel_at_least(6, 12):  # custom slices exist from 6.12 on, unprivileged
        assert seen["granted"] is True
        assert seen["during"] == 100_000
        assert seen["after"] == seen["before"] != 100_000
