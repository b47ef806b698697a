"""The sub-commands of :mod:`hybridlab.cli`, one module each (or one per family of commands).

Each module listed in :data:`EXTENSIONS` defines ``register(sub)``, which adds its
sub-parser(s) to the ``hybridlab`` command with ``set_defaults(func=…)``. A module imports
only light modules at import time and the heavy ones inside its command functions.
"""

from __future__ import annotations

EXTENSIONS: tuple[str, ...] = (
    "hybridlab.commands.run",
    "hybridlab.commands.results",
    "hybridlab.commands.ifdl",
    "hybridlab.commands.lab",
    "hybridlab.commands.check",
    "hybridlab.commands.semi_active",
    "hybridlab.commands.identify",
    "hybridlab.commands.records",
    "hybridlab.commands.site",
    "hybridlab.commands.opensees",
    "hybridlab.commands.sweep",
    "hybridlab.commands.truss",
    "hybridlab.commands.viv",
    "hybridlab.commands.export",
    "hybridlab.commands.runs",
    "hybridlab.commands.monitor",
)
"""Modules that add sub-commands, in the order they appear in ``hybridlab --help``."""
