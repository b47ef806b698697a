"""``hybridlab lab serve LAB.toml``: serve a physical side over UDP (:mod:`hybridlab.net`);
``hybridlab lab emulate TEST.toml``: a controller of a ``udp_frames`` test's layout around
its virtual rig (:mod:`hybridlab.net.controller_emulator`)."""

from __future__ import annotations

import argparse
import gc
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
        help="address to serve; any other than loopback needs a secret",
    )
    s.add_argument("--port", type=int, default=47800, help="UDP port (0: any free port)")
    key = s.add_mutually_exclusive_group()
    key.add_argument(
        "--secret-file",
        metavar="PATH",
        help="file holding the shared secret, readable by its owner only (chmod 600): every "
        "frame carries its HMAC-SHA256 tag (the test's lab.secret_file or lab.secret_env "
        "gives the same secret)",
    )
    key.add_argument(
        "--secret-env",
        metavar="NAME",
        help="environment variable holding the shared secret (as --secret-file)",
    )
    key.add_argument(
        "--secret",
        help="the shared secret itself; visible to other users of this machine (ps), "
        "prefer --secret-file or --secret-env",
    )
    s.add_argument(
        "--watchdog",
        default="0.5 s",
        metavar="TIME",
        help="end a session whose client has been silent for TIME and ramp the lab to rest "
        "(default 0.5 s; 5 s at least before the session's first command)",
    )
    s.add_argument(
        "--hello-window",
        default="30 s",
        metavar="TIME",
        help="with a key: answer a HELLO only if its time is within TIME of this machine's "
        "clock, so a recorded HELLO gets no answer later (default 30 s; keep clocks in NTP)",
    )
    s.add_argument(
        "--ramp-time",
        default="0.2 s",
        metavar="TIME",
        help="ramp the lab's commands to rest over TIME when a session ends (default 0.2 s)",
    )
    s.add_argument(
        "--spin",
        action="store_true",
        help="poll the socket instead of sleeping: a shorter round trip for one busy core "
        "(give the server its own core, e.g. with taskset)",
    )
    s.add_argument(
        "--protocol",
        choices=("hybridlab", "openfresco"),
        default="hybridlab",
        help="hybridlab's frames (UDP, default), or an OpenFresco predictor-corrector target "
        "(ECSpeedgoat/ECxPCtarget: 256-double vectors and their flags; loopback only, the "
        "protocol has no authentication; docs/openfresco_target.md)",
    )
    s.add_argument(
        "--transport",
        choices=("tcp", "udp"),
        default="tcp",
        help="with --protocol openfresco: TCP (default) or UDP",
    )
    s.add_argument(
        "--daq",
        default="",
        metavar="NAMES",
        help="with --protocol openfresco: the lab's channels sent as daq signals, in order, "
        "comma-separated (default all of them, in the lab's order)",
    )
    s.add_argument(
        "--substeps",
        type=int,
        default=10,
        metavar="N",
        help="with --protocol openfresco: samples of the lab per finite-element step (default 10)",
    )
    s.add_argument(
        "--order",
        type=int,
        default=2,
        choices=(1, 2, 3),
        help="with --protocol openfresco: order of the predictor-corrector polynomials "
        "(default 2)",
    )
    s.set_defaults(func=cmd_lab_serve)
    e = lab.add_parser(
        "emulate",
        help="emulate the controller of a udp_frames test around its virtual rig",
        description="Answer the command frames of FILE's [lab] layout (type 'udp_frames') "
        "with the measurement frames of the virtual lab of its lab.rig (with its [specimen] "
        "and [sensors]), so that the test runs without hardware. Stops on Ctrl-C or SIGTERM "
        "and prints its counters as one JSON line.",
        formatter_class=p.formatter_class,
    )
    e.add_argument("file", help="test file (TOML) whose [lab] type is 'udp_frames'")
    e.add_argument("--bind", default="127.0.0.1", help="address to listen at")
    e.add_argument("--port", type=int, help="UDP port (0: any free port; default lab.port)")
    e.add_argument(
        "--spin",
        action="store_true",
        help="poll the socket instead of sleeping, as a controller on its own clock answers "
        "within its period (give the emulator its own core, e.g. with taskset)",
    )
    e.set_defaults(func=cmd_lab_emulate)


def cmd_lab_serve(args: argparse.Namespace) -> int:
    from hybridlab.net.lab_server import (
        LabServer,
        build_lab,
        check_port,
        command_ranges,
        read_toml,
    )
    from hybridlab.units import parse_quantity

    check_port("--port", args.port, any_free=True)
    path = Path(args.file)
    if args.protocol == "openfresco":
        return serve_openfresco(args, path)
    secret = served_secret(args)
    config = read_toml(path, "lab")
    lab, dt = build_lab(config, path.parent)
    ranges = command_ranges(config, path.parent, lab)
    watchdog = parse_quantity(args.watchdog, "time", "--watchdog")
    ramp_time = parse_quantity(args.ramp_time, "time", "--ramp-time")
    window = parse_quantity(args.hello_window, "time", "--hello-window")
    server = LabServer(lab, dt, ranges, args.bind, args.port, secret, watchdog, ramp_time, window)
    server.on_rest = _print_rest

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
    gc.freeze()  # exit at once: the interpreter's last collection takes seconds here
    sys.stdout.flush()
    return 0


def serve_openfresco(args: argparse.Namespace, path: Path) -> int:
    """``--protocol openfresco``: an OpenFresco predictor-corrector target around the lab
    (:mod:`hybridlab.net.openfresco`); its counters as one JSON line at the end."""
    from hybridlab.errors import ConfigError
    from hybridlab.net.lab_server import build_lab, read_toml
    from hybridlab.net.openfresco import TargetEmulator
    from hybridlab.units import parse_quantity

    given = {"--secret-file": args.secret_file, "--secret-env": args.secret_env,
             "--secret": args.secret, "--spin": args.spin}  # fmt: skip
    for flag, value in given.items():
        if value:
            raise ConfigError(
                flag, value, "no such option with --protocol openfresco (it has no "
                "authentication and paces its samples on the clock)",
            )  # fmt: skip
    lab, dt = build_lab(read_toml(path, "lab"), path.parent)
    watchdog = parse_quantity(args.watchdog, "time", "--watchdog")
    ramp_time = parse_quantity(args.ramp_time, "time", "--ramp-time")
    daq = tuple(name for name in args.daq.split(",") if name)
    target = TargetEmulator(
        lab, dt, daq, args.substeps, args.order, args.transport, args.bind, args.port,
        watchdog, ramp_time,
    )  # fmt: skip

    def stop(signum: int, frame: object) -> None:
        target.stopped.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    print(
        f"serving {lab.title} as an OpenFresco target at {args.bind}:{target.port} over "
        f"{args.transport.upper()}, dt = {dt * 1e3:g} ms, {args.substeps} samples per step, "
        f"predictor-corrector of order {args.order}",
        flush=True,
    )
    target.serve()
    target.stop()
    print(json.dumps(dict(target.counters)), flush=True)
    gc.freeze()
    sys.stdout.flush()
    return 0


def cmd_lab_emulate(args: argparse.Namespace) -> int:
    from hybridlab.net.controller_emulator import ControllerEmulator, emulated_lab
    from hybridlab.net.lab_server import check_port, read_toml

    path = Path(args.file)
    lab, layout, dt, port = emulated_lab(read_toml(path, "test"), path.parent)
    port = port if args.port is None else args.port
    check_port("--port", port, any_free=True)
    emulator = ControllerEmulator(lab, layout, args.bind, port)

    def stop(signum: int, frame: object) -> None:
        emulator.stopped = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    print(
        f"emulating controller {layout.name!r} ({emulator.rx.size}-byte command, "
        f"{emulator.tx.size}-byte measurement frames) around {lab.title} at "
        f"{args.bind}:{emulator.port}, dt = {dt * 1e3:g} ms",
        flush=True,
    )
    emulator.serve(spin=args.spin)
    emulator.close()
    print(json.dumps(dict(emulator.counters)), flush=True)
    return 0


def served_secret(args: argparse.Namespace) -> bytes | None:
    """The server's shared secret from ``--secret-file``, ``--secret-env`` or ``--secret``
    (which warns once, on standard error, that other users can read it)."""
    from hybridlab.net.remote import secret_from_env, secret_from_file

    if args.secret_file:
        return secret_from_file(Path(args.secret_file).expanduser(), "--secret-file")
    if args.secret_env:
        return secret_from_env(args.secret_env, "--secret-env")
    if args.secret:
        print(
            "hybridlab lab: warning: --secret is visible to every user of this machine "
            "(ps, /proc); use --secret-file or --secret-env",
            file=sys.stderr,
            flush=True,
        )
        return str(args.secret).encode()
    return None


def _print_rest(rest: dict[str, Any]) -> None:
    """One JSON line when the lab has rested: how long its test was silent, how long the
    ramp took, the commands applied at each of its ticks."""
    record = {
        "silent_for": rest["silent_for"],
        "took": rest["took"],
        "applied": rest["applied"].tolist(),
    }
    print(json.dumps({"rest": record}), flush=True)
