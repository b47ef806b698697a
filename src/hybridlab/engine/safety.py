"""Safety limits checked every tick."""

from __future__ import annotations

from hybridlab.errors import HybridlabError


class LimitTrip(HybridlabError):
    """A physical limit was exceeded; the run stops and keeps its samples."""
