"""docs/connect_a_controller.md: its frame tables are those of its example layout file.

The page's tables are read back and checked row by row against the layout file parsed
here with :mod:`tomllib` and sized with :func:`struct.calcsize`, and against the output of
the generator that wrote them.
"""

from __future__ import annotations

import struct
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).parents[2]
PAGE = ROOT / "docs" / "connect_a_controller.md"
LAYOUT = ROOT / "examples" / "controllers" / "ifdl_shaker.toml"
CODES = {"f64": "d", "f32": "f", "i32": "i", "u32": "I", "i16": "h"}


def page_tables() -> tuple[str, dict[str, list[list[str]]]]:
    """The generated region of the page, and its rows per frame."""
    text = PAGE.read_text(encoding="utf-8")
    region = text.split("<!-- frame tables: examples/controllers/ifdl_shaker.toml -->\n")[1]
    region = region.split("<!-- end of frame tables -->")[0]
    frames: dict[str, list[list[str]]] = {}
    current = ""
    for line in region.splitlines():
        if line.startswith("**"):
            current = line.split()[0].strip("*").lower()
            frames[current] = []
        elif line.startswith("| ") and not line.startswith("| byte"):
            frames[current].append([c.strip() for c in line.strip("|").split("|")])
    return region, frames


def test_the_page_tables_are_the_layout_files_fields() -> None:
    layout = tomllib.loads(LAYOUT.read_text())
    _, frames = page_tables()
    assert set(frames) == {"command", "measurement"}
    for frame, rows in frames.items():
        fields = layout[frame]
        assert [r[2] for r in rows] == [f["name"] for f in fields]
        offset = 0
        for row, field in zip(rows, fields, strict=True):
            size = struct.calcsize(CODES[field["type"]])
            assert row[:5] == [str(offset), str(size), field["name"], field["type"],
                               field.get("byte_order", layout["byte_order"])]  # fmt: skip
            assert row[7] == field.get("unit", "")
            offset += size


def test_the_page_tables_are_what_the_generator_writes() -> None:
    sys.path.insert(0, str(ROOT / "docs" / "figures"))
    try:
        from make_controller_tables import generated
    finally:
        sys.path.pop(0)
    region, _ = page_tables()
    assert region.strip() == generated().strip()
