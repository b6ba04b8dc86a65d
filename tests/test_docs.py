"""The docs' parameter tables cannot drift from the code."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

from sb3_mqlc import MQLC

DOCS = Path(__file__).resolve().parent.parent / "docs"
ROW = re.compile(r"^\| `(?P<name>\w+)` \| (?P<default>[^|]+) \|")


def _parameter_table(page: str, heading: str = "## Parameters") -> dict[str, str]:
    text = (DOCS / page).read_text()
    section = text.split(heading, 1)[1].split("\n## ", 1)[0]
    rows = [ROW.match(line) for line in section.splitlines()]
    names = [m["name"] for m in rows if m]
    assert len(names) == len(set(names)), f"a parameter is listed twice in {page}"
    return {m["name"]: m["default"].strip() for m in rows if m}


def _documented_default(cell: str) -> object:
    """``—`` for a required parameter, else the Python literal between backticks."""
    if cell == "—":
        return inspect.Parameter.empty
    assert cell.startswith("`") and cell.endswith("`"), f"default {cell!r} is not a `literal`"
    return ast.literal_eval(cell.strip("`"))


def test_mqlc_parameter_table_matches_the_signature():
    table = _parameter_table("mqlc.md")
    signature = {name: p.default for name, p in inspect.signature(MQLC).parameters.items() if not name.startswith("_")}
    assert list(table) == list(signature), "docs/mqlc.md: not the signature's parameters in its order"
    for name, default in signature.items():
        assert _documented_default(table[name]) == default, f"docs/mqlc.md: default of {name}"
