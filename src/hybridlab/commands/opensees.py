"""``hybridlab opensees SCRIPT.py [ARGS…]``: an OpenSees (openseespy) script run with this
environment's openseespy, e.g. a model whose experimental element is served by
``hybridlab site serve``.

openseespy's Linux wheel links ``libblas.so.3`` and ``liblapack.so.3``, which a machine
without Debian's ``libblas3`` and ``liblapack3`` lacks; the wheel ships them in
``openseespylinux/lib``. The command puts that folder first on the loader path
(``LD_LIBRARY_PATH``, read by the dynamic loader when a process starts) and replaces itself
by the same Python interpreter running the script, so the script's output, exit status and
signals are its own.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from hybridlab.errors import HybridlabError


def register(sub: Any) -> None:
    """Add ``hybridlab opensees``."""
    p = sub.add_parser(
        "opensees",
        help="run an openseespy script with this environment's openseespy",
        description="Run SCRIPT.py with this Python and its openseespy, the libraries "
        "bundled with openseespy's Linux wheel on the loader path (LD_LIBRARY_PATH); "
        "ARGS go to the script. The exit status is the script's.",
    )
    p.add_argument("script", metavar="SCRIPT.py", help="the openseespy script")
    p.add_argument("args", nargs=argparse.REMAINDER, metavar="ARGS", help="the script's own")
    p.set_defaults(func=cmd_opensees)


def opensees_environment(environ: dict[str, str]) -> dict[str, str]:
    """``environ`` with openseespy's bundled libraries first on ``LD_LIBRARY_PATH``.

    The folder is found without importing openseespy (its import is what fails without
    those libraries). Off Linux the wheel bundles none and ``environ`` is returned as it is.

    Raises
    ------
    HybridlabError
        If openseespy is not installed in this environment.
    """
    from hybridlab.structures.opensees_model import bundled_library_folder

    lib = bundled_library_folder()
    if lib is None:
        return dict(environ)
    path = environ.get("LD_LIBRARY_PATH", "")
    return {**environ, "LD_LIBRARY_PATH": f"{lib}{os.pathsep}{path}" if path else str(lib)}


def cmd_opensees(args: argparse.Namespace) -> int:
    """Replace this process by ``python SCRIPT.py ARGS…`` in the OpenSees environment."""
    script = Path(args.script)
    if not script.is_file():
        raise HybridlabError(f"{script}: no such file; expected an openseespy script (.py)")
    env = opensees_environment(dict(os.environ))
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, str(script), *args.args], env)
