"""scripts/partial_report.py: the report of a grid's finished runs, and its per-run table by hand."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

from sb3_mqlc.experiments.runner import Experiment, comparison, machine
from tests.helpers import TINY

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "partial_report.py"


def test_partial_report_of_the_finished_runs_only(tmp_path: Path) -> None:
    grid = tmp_path / "grid"
    runs = comparison(
        ["random"], seeds=[0, 1], scenario="sparse", joint_steps=4, eval_episodes=2, eval_points=1, config=TINY
    )
    Experiment(runs, grid).run()
    (runs[1].run_dir(grid) / "result.json").unlink()  # seed 1 "still running"
    path = runs[0].run_dir(grid) / "result.json"
    result = json.loads(path.read_text())
    result["episodes"] = [  # hand-made scores: Reward 15, Speed 25, crash rate 0.5
        {"seed": 1_000_000, "length": 3, "speed": 20.0, "reward": 10.0, "crashed": True},
        {"seed": 1_000_001, "length": 4, "speed": 30.0, "reward": 20.0, "crashed": False},
    ]
    path.write_text(json.dumps(result))

    out = tmp_path / "docs"
    args = [sys.executable, str(SCRIPT), str(grid), "--out", str(out), "--title", "partial", "--command", "cmd"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (runs[0].run_dir(out) / "result.json").exists() and not runs[1].run_dir(out).exists()
    table = (out / "table.md").read_text()
    assert "### partial" in table and "cmd" in table
    assert "| Random | 3.50 | 25.00 | 15.00 | n/a (1 seed) | 1 | 0.50 |" in table  # one seed: no interval
    here = machine()
    cpu = f"{here['cpu']} ({here['cpu_capability']})"
    assert f"| Random | 0 | 15.00 | 25.00 | 0.50 | — | — | — | — | {cpu} |" in done.stdout


def test_step_cell_as_results_md_writes_it() -> None:
    loader = importlib.util.spec_from_file_location("partial_report", SCRIPT)
    assert loader is not None and loader.loader is not None
    module = importlib.util.module_from_spec(loader)
    loader.loader.exec_module(module)
    assert module.step_cell(10_000, 100_000) == "10 000"
    assert module.step_cell(100_000, 100_000) == "100 000 (the final model)"
    assert module.step_cell(0, 4) == "0"
