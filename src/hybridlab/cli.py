"""The ``hybridlab`` command.

This module only assembles the parser: each sub-command lives in a module of
:mod:`hybridlab.commands` (``run``; ``indices``, ``plot``, ``report``, ``frf`` in
``results``; ``feasibility``, ``stability``, ``tune`` in ``ifdl``; …), listed in
:data:`hybridlab.commands.EXTENSIONS` (``hybridlab COMMAND --help`` for each).
A user mistake prints one line ``hybridlab: error: …`` and exits with status 2; a run stopped
by a safety-limit trip or a lost link keeps its result file and exits with status 3, one
stopped by a numerical instability with status 4, a real-time run that did not keep real
time with status 5 (:mod:`hybridlab.engine.timing_verdict`; ``--allow-overruns`` accepts
it), one stopped by a failure of the run itself (an exception in the real-time loop, the
recording) with status 6, by Ctrl-C with 130. No command writes over an input, over a file
that is not its own kind of output, or, without ``--force``, over an earlier output
(:mod:`hybridlab.outputs`). When the reader of the output goes away
(``hybridlab indices OUT.h5 | head -1``) the command stops quietly with status 141, the
status of a program ended by SIGPIPE (128 + 13), as ``cat`` or ``grep`` would.

Only light modules are imported here and by the command modules at import time; the test
builder and the compiled parts are imported by the commands that need them, so that a
mistake on the command line (an unwritable ``-o``) is reported at once.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import Any

from hybridlab import __version__
from hybridlab.commands import EXTENSIONS
from hybridlab.commands.ifdl import GAIN_UNITS, LOOP_UNITS
from hybridlab.commands.run import RunProgress, _print_run_summary, recording_bytes
from hybridlab.errors import HybridlabError

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_USAGE",
    "GAIN_UNITS",
    "LOOP_UNITS",
    "HelpFormatter",
    "RunProgress",
    "_print_run_summary",
    "build_parser",
    "main",
    "recording_bytes",
]
"""Besides the parser and :func:`main`, the names of the ``run`` and ``ifdl`` commands that
were defined here before those commands had modules of their own stay importable from here."""

EXIT_USAGE = 2
EXIT_BROKEN_PIPE = 141
"""Exit status when stdout is closed by its reader (128 + SIGPIPE, as a shell reports it)."""


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``argparse.ArgumentDefaultsHelpFormatter``: every option's help ends with
    ``(default: …)``, except a flag's (``False``), an option's whose default is worked out
    at run time (``None``; its help says how) and one whose help already names its
    default."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


class _SubParser(argparse.ArgumentParser):
    """Every sub-parser shows the defaults (:class:`HelpFormatter`)."""

    def __init__(self, **options: Any) -> None:
        options.setdefault("formatter_class", HelpFormatter)
        super().__init__(**options)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hybridlab`` command."""
    parser = argparse.ArgumentParser(
        prog="hybridlab",
        description="Real-time hybrid tests: run, evaluate, plot.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"hybridlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_SubParser)

    for name in EXTENSIONS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if sys.stderr.isatty() and not getattr(args, "quiet", False):
        from hybridlab.commands.compile_notice import install

        install()
    try:
        status = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        _discard_stdout()
        return EXIT_BROKEN_PIPE
    except HybridlabError as err:
        print(f"hybridlab: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hybridlab: interrupted", file=sys.stderr)
        return 130


def _discard_stdout() -> None:
    """Point stdout at the null device, so that Python's final flush of the output still
    buffered for the closed pipe raises nothing (Python docs, "Note on SIGPIPE")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or closed
        pass


if __name__ == "__main__":
    sys.exit(main())
