"""The integrator of a test, ``[run] integrator = …``, built for its structure at ``run.dt``."""

from __future__ import annotations

from typing import Any

from hybridlab.integrators import make_integrator
from hybridlab.registry import Context, within


def integrator_for(ctx: Context, structure: Any) -> Any:
    """``run.integrator`` for ``structure`` at ``run.dt`` (shared between members)."""
    name = ctx.resolved["run"]["integrator"]
    key = ("integrator", name, ctx.dt, id(structure))
    if key not in ctx.shared:
        with within("run", ctx.config):
            ctx.shared[key] = (make_integrator(name, structure, ctx.dt), {})
    return ctx.shared[key][0]
