"""How a sweep is split: chunks of members sized to the memory and the workers.

A chunk is one batched run, so it holds the recording of all its members at once
(``signals × B × samples × 8`` bytes, :func:`hybridlab.engine.loop.prepare_run`),
plus the summary's temporaries and the kept histories. The chunk size ``B`` is the
largest whose memory fits the memory given to one worker, and at most
``⌈members / (4 · workers)⌉`` so that every worker gets several chunks (balance, and a
progress report that moves).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from hybridlab.errors import HybridlabError

DEFAULT_MEMORY_MIB = 1024
"""Memory one worker's chunk may use by default (MiB)."""
SUMMARY_ROWS = 5
"""Extra ``(B, samples)`` arrays a chunk may hold besides its recording: the temporaries
of the indices, peaks and RMS, and a per-member excitation."""
CHUNKS_PER_WORKER = 4


def recorded_names(method: Any) -> list[str]:
    """Names of the signals a run of ``method`` records, in the executor's order: the
    method's outputs, the side's truth channels, ``measured_<name>`` of its sensed ones."""
    side = method.side
    return (
        [c.name for c in method.output_channels]
        + [c.name for c in side.truth_channels]
        + [f"measured_{c.name}" for c in side.sensed]
    )


@dataclass(frozen=True)
class ChunkPlan:
    """The split of a sweep.

    Attributes
    ----------
    members:
        Members of the sweep.
    size:
        Members per chunk (the last chunk may be smaller).
    signals, samples:
        Recorded signals and samples of one member.
    member_bytes:
        Memory one member of a chunk needs (B).
    """

    members: int
    size: int
    signals: int
    samples: int
    member_bytes: int

    @property
    def chunks(self) -> int:
        """Number of chunks."""
        return -(-self.members // self.size)

    def bounds(self, chunk: int) -> tuple[int, int]:
        """First member and one past the last member of ``chunk``."""
        start = chunk * self.size
        return start, min(self.members, start + self.size)

    @property
    def chunk_bytes(self) -> int:
        """Memory of one full chunk (B)."""
        return self.size * self.member_bytes


def plan_chunks(
    members: int,
    method: Any,
    n_steps: int,
    record_every: int,
    *,
    memory: float,
    workers: int,
    keep: int = 0,
    size: int | None = None,
) -> ChunkPlan:
    """Split ``members`` into chunks of at most ``memory`` bytes, for ``workers`` workers.

    Parameters
    ----------
    members
        Members of the sweep.
    method, n_steps, record_every
        One member of the test (to count its recorded signals and samples).
    memory
        Memory one worker's chunk may use (B).
    workers
        Chunks run at the same time (for the balance).
    keep
        Signals whose histories each member keeps.
    size
        A chunk size to use instead of the one that fits (``--chunk``).

    Raises
    ------
    HybridlabError
        When one member does not fit, or ``size`` is below 1.
    """
    signals = len(recorded_names(method))
    samples = -(-n_steps // record_every)
    member_bytes = (signals + SUMMARY_ROWS + keep) * samples * 8
    if size is not None:
        if size < 1:
            raise HybridlabError(f"--chunk {size}: expected at least 1 member per chunk")
        return ChunkPlan(members, min(size, members), signals, samples, member_bytes)
    fits = int(memory // member_bytes)
    if fits < 1:
        raise HybridlabError(
            f"--memory {memory / 2**20:.0f} MiB: one member needs {member_bytes / 2**20:.1f} "
            "MiB; expected at least that much per worker (or a larger run.log_interval)"
        )
    balanced = math.ceil(members / (CHUNKS_PER_WORKER * workers))
    return ChunkPlan(members, max(1, min(fits, balanced)), signals, samples, member_bytes)
