"""``hybridlab monitor RESULT.h5``: a finished run replayed in the live monitor page
(:mod:`hybridlab.monitor`)."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add ``hybridlab monitor``."""
    p = sub.add_parser(
        "monitor",
        help="replay a result in the live monitor page",
        description="Serve the page of `hybridlab run --realtime --monitor` for a finished "
        "run, played back at --speed times its own pace; the page stays up after the end "
        "until Ctrl-C.",
    )
    p.add_argument("result", help="result file (HDF5) written by hybridlab run")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="FACTOR",
        help="test seconds shown per second ('inf': all at once; default 1)",
    )
    p.add_argument(
        "--port",
        default="0",
        metavar="[HOST:]PORT",
        help="where to serve the page (default: loopback, any free port)",
    )
    p.set_defaults(func=cmd_monitor)


def cmd_monitor(args: argparse.Namespace) -> int:
    from hybridlab.monitor.feeds import ReplayFeed
    from hybridlab.monitor.process import parse_address
    from hybridlab.monitor.scopes import Scopes
    from hybridlab.monitor.server import serve_replay

    host, port = parse_address(args.port)
    path = Path(args.result)
    scopes = Scopes(ReplayFeed(path, args.speed))
    asyncio.run(serve_replay(scopes, f"{path.name} (replay ×{args.speed:g})", host, port))
    return 0
