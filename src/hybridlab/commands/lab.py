"""``hybridlab lab serve LAB.toml``: serve a physical side over UDP (:mod:`hybridlab.net`)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add ``hybridlab lab serve``."""
    p = sub.add_parser("lab", help="serve a physical side to a test over the network")
    lab = p.add_subparsers(dest="lab_command", required=True)
    s = lab.add_parser(
        "serve",
        help="answer command frames with measurement frames (UDP)",
        description="Serve the physical side of LAB.toml ([lab], [specimen], [sensors] and "
        "run.dt; a whole test file will do) to a test whose [lab] type is 'remote'. Stops "
        "on Ctrl-C or SIGTERM and prints its frame counters as one JSON line.",
        formatter_class=p.formatter_class,
    )
    s.add_argument("file", help="lab file (TOML)")
    s.add_argument(
        "--bind",
        default="127.0.0.1",
        help="address to serve; any other than loopback needs --secret",
    )
    s.add_argument("--port", type=int, default=47800, help="UDP port (0: any free port)")
    s.add_argument(
        "--secret",
        help="shared secret: every frame carries its HMAC-SHA256 tag (the test's "
        "lab.secret_env names the environment variable that holds the same secret)",
    )
    s.add_argument(
        "--spin",
        action="store_true",
        help="poll the socket instead of sleeping: a shorter round trip for one busy core "
        "(give the server its own core, e.g. with taskset)",
    )
    s.set_defaults(func=cmd_lab_serve)


def cmd_lab_serve(args: argparse.Namespace) -> int:
    from hybridlab.net.lab_server import LabServer, build_lab, read_toml

    path = Path(args.file)
    lab, dt = build_lab(read_toml(path, "lab"), path.parent)
    secret = args.secret.encode() if args.secret else None
    server = LabServer(lab, dt, args.bind, args.port, secret)

    def stop(signum: int, frame: object) -> None:
        server.stopped.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    auth = "HMAC-SHA256 on every frame" if secret else "no authentication (loopback)"
    print(
        f"serving {lab.title} at {args.bind}:{server.port} over UDP, dt = {dt * 1e3:g} ms, {auth}",
        flush=True,
    )
    server.serve(spin=args.spin)
    server.stop()
    print(json.dumps(dict(server.counters)), flush=True)
    sys.stdout.flush()
    return 0
