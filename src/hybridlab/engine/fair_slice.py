"""A short slice of Linux's fair scheduler for a real-time loop without a real-time class.

Since Linux 6.6 the fair class (SCHED_OTHER) is EEVDF: each runnable task has a virtual
deadline ``v + slice / weight``, and the task with the earliest eligible deadline runs.
Since 6.12 a task may ask for its own slice (``sched_attr.sched_runtime``, 0.1–100 ms;
the default is ``sched_base_slice_ns``, 0.75 ms × (1 + log₂ CPUs)) with
``sched_setattr(2)``, and a waking task whose slice is shorter than the running one's
preempts it at once instead of waiting for that slice to end (kernel commit "sched/eevdf:
Allow shorter slices to wakeup-preempt", 6.12; ``Documentation/scheduler/sched-eevdf.rst``).

A paced loop sleeps most of each tick and wakes at its deadlines: with the default slice a
wake-up that finds another task on its core waits up to that task's slice, which is the
lateness the loop then records. :func:`ask_short_slice` asks for the shortest slice; it
needs no privilege, and the kernel's answer is read back (``sched_getattr(2)``), since an
older kernel accepts the call and ignores the field. With SCHED_FIFO the slice plays no
part and is not asked for.
"""

from __future__ import annotations

import ctypes
import os
import platform
import struct

SHORTEST_SLICE = 100e-6
"""The shortest slice the fair scheduler grants (s): ``sched_runtime``'s lower bound."""

_SYSCALLS = {"x86_64": (314, 315), "aarch64": (274, 275)}
"""``(sched_setattr, sched_getattr)`` numbers of the architectures Linux labs run."""

_ATTR = struct.Struct("IIQiIQQQ")
"""``struct sched_attr`` up to ``sched_period`` (48 bytes, ``SCHED_ATTR_SIZE_VER0``):
size, policy, flags, nice, priority, runtime, deadline, period (runtime in ns)."""


def _syscall(number: int, buffer: ctypes.Array[ctypes.c_char], *extra: int) -> int:
    libc = ctypes.CDLL(None, use_errno=True)
    return int(libc.syscall(number, 0, buffer, *extra))


def _set_slice(seconds: float) -> bool:
    """Set the calling thread's fair slice (0: the kernel's default); ``True`` when the
    kernel reads back what was asked."""
    numbers = _SYSCALLS.get(platform.machine())
    if numbers is None or not hasattr(os, "SCHED_OTHER"):
        return False
    set_number, get_number = numbers
    runtime = round(seconds * 1e9)
    nice = os.getpriority(os.PRIO_PROCESS, 0)  # sched_setattr sets the nice value too
    asked = ctypes.create_string_buffer(
        _ATTR.pack(_ATTR.size, os.SCHED_OTHER, 0, nice, 0, runtime, 0, 0), _ATTR.size
    )
    if _syscall(set_number, asked, 0) != 0:
        return False
    read = ctypes.create_string_buffer(_ATTR.size)
    if _syscall(get_number, read, _ATTR.size, 0) != 0:
        return False
    return runtime == 0 or _ATTR.unpack(read.raw)[5] == runtime


def ask_short_slice() -> bool:
    """Ask for :data:`SHORTEST_SLICE` for the calling thread (module docstring); whether
    the kernel granted it (``False`` on another OS or architecture, or a kernel before
    6.12)."""
    try:
        return _set_slice(SHORTEST_SLICE)
    except (OSError, AttributeError):
        return False


def restore_default_slice() -> None:
    """Give the calling thread the kernel's default slice again."""
    try:
        _set_slice(0.0)
    except (OSError, AttributeError):
        pass
