"""``hybridlab runs list|show|compare|export``: the run catalogue (:mod:`hybridlab.catalogue`)."""

from __future__ import annotations

import argparse
import json
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.errors import HybridlabError


def register(sub: Any) -> None:
    """Add ``hybridlab runs``."""
    p = sub.add_parser(
        "runs",
        help="the catalogue of every run: list, show, compare, export",
        description="Every `hybridlab run` and `sweep` is registered in a catalogue: an SQLite "
        "file in the user's data folder, or the file or postgresql:// URL in "
        "HYBRIDLAB_CATALOGUE.",
    )
    p.add_argument("--catalogue", help="catalogue file or URL (default: HYBRIDLAB_CATALOGUE)")
    verbs = p.add_subparsers(dest="verb", required=True, metavar="{list,show,compare,export}")
    ls = verbs.add_parser("list", help="one line per run, oldest first")
    _filters(ls)
    ls.add_argument(
        "--check",
        action="store_true",
        help="also check that each result file is still there with its recorded SHA-256",
    )
    ls.add_argument("--json", action="store_true", help="print a JSON list")
    ls.set_defaults(func=cmd_list)
    show = verbs.add_parser("show", help="everything recorded of one run")
    show.add_argument("id", type=int)
    show.add_argument("--config", action="store_true", help="also print the resolved TOML")
    show.set_defaults(func=cmd_show)
    cmp = verbs.add_parser("compare", help="the indices of several runs side by side")
    cmp.add_argument("ids", type=int, nargs="+")
    cmp.add_argument(
        "--figures",
        metavar="FOLDER",
        help="base-isolation runs: also draw the planes of 001 Figs. 12–17, peak and RMS "
        "isolation displacement against absolute acceleration, one point per run "
        "(FOLDER/plane_peak.png, FOLDER/plane_rms.png)",
    )
    cmp.add_argument("--force", action="store_true", help="replace existing figures")
    cmp.set_defaults(func=cmd_compare)
    ex = verbs.add_parser("export", help="the catalogue as a table file, one row per member")
    _filters(ex)
    fmt = ex.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--csv", action="store_true")
    fmt.add_argument("--parquet", action="store_true")
    ex.add_argument("-o", "--output", required=True, help="output file")
    ex.add_argument("--force", action="store_true", help="replace an existing output file")
    ex.set_defaults(func=cmd_export)


def _filters(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", help="only runs of this test method")
    p.add_argument(
        "--since", help='only runs since a date or time (ISO 8601) or an age ("3 days", "2 h")'
    )
    p.add_argument("--where", help='index conditions, e.g. "J2 < 5 and J4 < 40"')


def _open(args: argparse.Namespace) -> Any:
    from hybridlab.catalogue.store import Catalogue

    return Catalogue.open(args.catalogue)


def since_iso(text: str | None, now: datetime | None = None) -> str | None:
    """``--since`` as an ISO 8601 UTC time: a date or time as given, or now minus an age."""
    if not text:
        return None
    try:
        moment = datetime.fromisoformat(text)
    except ValueError:
        from hybridlab.units import parse_quantity

        try:
            age = parse_quantity(text, "time")
        except HybridlabError:
            raise HybridlabError(
                f"--since {text!r}: expected a date or time (2026-12-24, 2026-12-24T08:00) or "
                'an age such as "3 days" or "2 h"'
            ) from None
        moment = (now or datetime.now(UTC)) - timedelta(seconds=age)
    if moment.tzinfo is None:
        moment = moment.astimezone()
    return moment.astimezone(UTC).isoformat(timespec="seconds")


def _select(args: argparse.Namespace) -> tuple[Any, list[dict[str, Any]]]:
    catalogue = _open(args)
    return catalogue, catalogue.select(args.method, since_iso(args.since), args.where)


def _file_state(entry: dict[str, Any]) -> str:
    from hybridlab.catalogue.entry import sha256_of

    path = Path(entry["result_path"])
    if not path.is_file():
        return "missing"
    return "ok" if sha256_of(path) == entry["result_sha256"] else "changed"


def _key_indices(rows: list[dict[str, Any]], most: int = 4) -> str:
    first = [r for r in rows if r["member"] == 0][:most]
    return ", ".join(f"{r['name']} {_number(r['value'])} {r['unit']}".rstrip() for r in first)


def _number(value: float | None) -> str:
    return "—" if value is None else f"{value:.4g}"


def cmd_list(args: argparse.Namespace) -> int:
    catalogue, entries = _select(args)
    found = catalogue.indices_of([e["id"] for e in entries])
    if args.json:
        out = []
        for e in entries:
            item = {k: v for k, v in e.items() if k != "config"}
            item["indices"] = [
                {"name": r["name"], "member": r["member"], "value": r["value"], "unit": r["unit"]}
                for r in found[e["id"]]
            ]
            if args.check:
                item["file"] = _file_state(e)
            out.append(item)
        print(json.dumps(out, indent=2))
        return 0
    print(f"catalogue {catalogue.location}: {len(entries)} run{'s' if len(entries) != 1 else ''}")
    bad = 0
    for e in entries:
        state = ""
        if args.check:
            state = _file_state(e)
            bad += state != "ok"
            state = f"  [{state}]"
        print(
            f"{e['id']:>5}  {e['created']}  {e['method'] or '—':<18} {e['stop_reason']:<12} "
            f"{e['result_path']}{state}"
        )
        text = _key_indices(found[e["id"]])
        if text:
            print(f"{'':7}{text}")
    if args.check and bad:
        print(f"{bad} result file{'s' if bad != 1 else ''} missing or changed since registered")
        return 1
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    catalogue = _open(args)
    entries = catalogue.select(ids=[args.id])
    if not entries:
        raise HybridlabError(f"runs show {args.id}: no such run in {catalogue.location}")
    e = entries[0]
    for key in (
        "id created kind user host hybridlab_version commit test_file test_sha256 method "
        "side_type side_address members duration result_path result_sha256 stop_reason "
        "timing_verdict"
    ).split():
        value = e[key]
        if key == "duration" and value is not None:
            value = f"{value:g} s"
        print(f"{key:<18} {value if value is not None else '—'}")
    rows = catalogue.indices_of([args.id])[args.id]
    if rows:
        print("indices:")
        for r in rows:
            member = f"[{r['member']}]" if e["members"] and e["members"] > 1 else ""
            print(f"  {r['name']}{member:<6} {_number(r['value']):>12} {r['unit']}")
    if args.config:
        print("config:")
        print(e["config"] or "")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    catalogue = _open(args)
    entries = {e["id"]: e for e in catalogue.select(ids=args.ids)}
    missing = [i for i in args.ids if i not in entries]
    if missing:
        raise HybridlabError(f"runs compare: no run {missing[0]} in {catalogue.location}")
    found = catalogue.indices_of(args.ids)
    names: dict[str, str] = {}
    for i in args.ids:
        for r in found[i]:
            names.setdefault(r["name"], r["unit"])
    values = {i: {r["name"]: r["value"] for r in found[i] if r["member"] == 0} for i in args.ids}
    width = max([5, *(len(n) for n in names)])
    print(f"{'index':<{width}} {'unit':<7} " + " ".join(f"{'#' + str(i):>12}" for i in args.ids))
    print(
        f"{'method':<{width}} {'':<7} "
        + " ".join(f"{(entries[i]['method'] or '—')[:12]:>12}" for i in args.ids)
    )
    for name, unit in names.items():
        cells = " ".join(f"{_number(values[i].get(name)):>12}" for i in args.ids)
        print(f"{name:<{width}} {unit:<7} {cells}")
    if args.figures:
        _draw_planes([entries[i] for i in args.ids], found, Path(args.figures), args.force)
    return 0


def plane_points(
    entries: list[dict[str, Any]], found: dict[int, list[dict[str, Any]]], plane: str
) -> tuple[list[Any], list[str]]:
    """The :class:`~hybridlab.report.damper.PlanePoint` of each catalogued run, from its
    indices ``x_<plane>`` (cm) and ``a_<plane>`` (m/s²) of every member, labelled by its
    test file and id; the panel titles (the ground motion of each member).

    Raises
    ------
    HybridlabError
        When a run has no base-isolation indices, or the runs' members differ in number.
    """

    from hybridlab.report.damper import PlanePoint, excitation_label

    points, members = [], None
    for entry in entries:
        rows = found[entry["id"]]
        x = [r["value"] for r in rows if r["name"] == f"x_{plane}"]
        a = [r["value"] for r in rows if r["name"] == f"a_{plane}"]
        if not x or len(x) != len(a):
            raise HybridlabError(
                f"runs compare --figures: run {entry['id']} has no base-isolation indices "
                f"(x_{plane}, a_{plane}); the planes are drawn for base-isolation runs"
            )
        if members is not None and len(x) != members:
            raise HybridlabError(
                f"runs compare --figures: run {entry['id']} has {len(x)} members, the first "
                f"has {members}; expected the same ground motions in every run"
            )
        members = len(x)
        name = Path(entry["test_file"] or entry["result_path"]).stem
        points.append(PlanePoint(f"{name} (#{entry['id']})", np.array(x), np.array(a)))
    config = entries[0]["config"] or ""
    titles = [
        excitation_label(config, members or 0, b).lstrip(" —") or "run"
        for b in range(members or 0)
    ]
    return points, titles


def _draw_planes(
    entries: list[dict[str, Any]],
    found: dict[int, list[dict[str, Any]]],
    folder: Path,
    force: bool,
) -> None:
    """Write ``plane_peak.png`` and ``plane_rms.png`` into ``folder`` (001 Figs. 12–17)."""
    import matplotlib.pyplot as plt

    from hybridlab.outputs import check_figure_output
    from hybridlab.report.damper import plane_figure

    drawn = {plane: plane_points(entries, found, plane) for plane in ("peak", "rms")}
    outs = {plane: folder / f"plane_{plane}.png" for plane in drawn}
    for out in outs.values():
        check_figure_output(out, force=force, flag="--figures")
    folder.mkdir(parents=True, exist_ok=True)
    for plane, (points, titles) in drawn.items():
        fig = plane_figure(points, plane, titles)
        try:
            fig.savefig(outs[plane], dpi=110)
        except OSError as err:
            raise HybridlabError(f"--figures {outs[plane]}: cannot write ({err})") from None
        finally:
            plt.close(fig)
        print(f"wrote {outs[plane]}")


def export_frame(entries: list[dict[str, Any]], found: dict[int, list[dict[str, Any]]]) -> Any:
    """One row per run and batch member; one column per index, named ``NAME [unit]``."""
    import pandas as pd

    rows = []
    for e in entries:
        base = {k: v for k, v in e.items() if k != "config"}
        members = sorted({r["member"] for r in found[e["id"]]}) or [0]
        for m in members:
            row = dict(base, member=m)
            for r in found[e["id"]]:
                if r["member"] == m:
                    label = f"{r['name']} [{r['unit']}]" if r["unit"] else r["name"]
                    row[label] = r["value"]
            rows.append(row)
    return pd.DataFrame(rows)


def cmd_export(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if out.exists() and not args.force:
        raise HybridlabError(f"{out}: exists; give --force to replace it")
    catalogue, entries = _select(args)
    frame = export_frame(entries, catalogue.indices_of([e["id"] for e in entries]))
    tmp = out.with_name(f".{out.name}.partial")
    try:
        if args.csv:
            frame.to_csv(tmp, index=False)
        else:
            frame.to_parquet(tmp, index=False)
        tmp.replace(out)
    except OSError as err:
        raise HybridlabError(f"{out}: cannot write ({err.strerror or err})") from None
    finally:
        tmp.unlink(missing_ok=True)
    print(f"wrote {out}: {len(frame)} rows ({len(entries)} runs)")
    return 0
