"""Write the frame tables of docs/connect_a_controller.md from its example layout file.

The tables sit between the page's ``<!-- frame tables: … -->`` and ``<!-- end of frame
tables -->`` lines; tests/docs/test_connect_a_controller.py checks that they match.
Run from the repository root: ``python docs/figures/make_controller_tables.py``.
"""

from __future__ import annotations

from pathlib import Path

from hybridlab.config import load_test
from hybridlab.net.layout import markdown_tables

ROOT = Path(__file__).parents[2]
PAGE = ROOT / "docs" / "connect_a_controller.md"
TEST = ROOT / "examples" / "ifdl_sdof_sine_udp.toml"
BEGIN = "<!-- frame tables: examples/controllers/ifdl_shaker.toml -->"
END = "<!-- end of frame tables -->"


def generated() -> str:
    """The tables of the example's layout (through the test that references it)."""
    return markdown_tables(load_test(TEST).method.side.layout)


def main() -> None:
    text = PAGE.read_text(encoding="utf-8")
    head, rest = text.split(BEGIN + "\n", 1)
    _, tail = rest.split(END, 1)
    PAGE.write_text(head + BEGIN + "\n\n" + generated() + "\n" + END + tail, encoding="utf-8")


if __name__ == "__main__":
    main()
