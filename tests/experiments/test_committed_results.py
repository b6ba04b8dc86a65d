"""The committed grids rebuild from their ``result.json`` files byte for byte.

Each folder of ``docs/results/`` with finished runs (``runs/<row>/seed<k>/result.json``) was
written by the runner (``compare``, or the partial report of a grid still running). Loading those
results with today's code and writing the outputs again must give the same ``table.md``,
``stats.md``, ``stats.json``, ``episodes.csv`` and ``curves.csv``: results made before a change
keep loading, and the statistics and tables keep meaning what the pages quote.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from sb3_mqlc.cli import main
from sb3_mqlc.experiments.runner import Experiment, load_experiment

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
GRIDS = sorted(p.parent for p in RESULTS.rglob("table.md") if any(p.parent.glob("runs/*/seed*/result.json")))
OUTPUTS = ("table.md", "stats.md", "stats.json", "episodes.csv", "curves.csv")


def _title_command_rows(table: str) -> tuple[str, str, list[str]]:
    """The heading, the command and the row order of a ``table.md`` (the first table's)."""
    title = re.search(r"^### (.*)$", table, re.M)
    command = re.search(r"^```\n(.*?)\n```$", table, re.M | re.S)
    rows = []
    for line in table.split("\n\n| Method |", 1)[1].splitlines()[2:]:
        if not line.startswith("| "):
            break
        rows.append(line.split(" | ")[0][2:])
    assert title is not None
    return title.group(1), command.group(1) if command else "", rows


def test_there_are_committed_grids_to_check():
    assert len(GRIDS) >= 5, GRIDS


@pytest.mark.parametrize("grid", GRIDS, ids=lambda p: str(p.relative_to(RESULTS)))
def test_a_committed_grid_rebuilds_byte_for_byte(grid: Path, tmp_path: Path) -> None:
    title, command, rows = _title_command_rows((grid / "table.md").read_text())
    results = load_experiment(grid)
    order = {row: i for i, row in enumerate(rows)}
    specs = sorted(results, key=lambda s: (order.get(s.row, len(order)), s.seed))
    Experiment(runs=specs, out=tmp_path, title=title, command=command, results=results).write_outputs()
    for name in OUTPUTS:
        if (grid / name).exists():
            assert (tmp_path / name).read_text() == (grid / name).read_text(), f"{grid.name}/{name} differs"


@pytest.mark.parametrize("grid", [g for g in GRIDS if (g / "episodes.csv").exists()], ids=lambda p: p.name)
def test_the_stats_command_rewrites_a_committed_grids_statistics_byte_for_byte(grid: Path, tmp_path: Path) -> None:
    """``sb3-mqlc stats`` reads only episodes.csv (full precision, runs in the table's order): the same
    stats.md and stats.json as the runner wrote from the results."""
    shutil.copyfile(grid / "episodes.csv", tmp_path / "episodes.csv")
    main(["stats", str(tmp_path)])
    for name in ("stats.md", "stats.json"):
        assert (tmp_path / name).read_text() == (grid / name).read_text(), f"{grid.name}/{name} differs"
