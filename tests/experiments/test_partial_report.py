"""sb3-mqlc report: the report of a grid's finished runs, and its per-run table by hand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_mqlc.cli import main
from sb3_mqlc.experiments.partial import step_cell
from sb3_mqlc.experiments.runner import Experiment, comparison, machine
from tests.helpers import TINY


def test_partial_report_of_the_finished_runs_only(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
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
    capsys.readouterr()
    main(["report", str(grid), "--out", str(out), "--title", "partial", "--command", "cmd"])
    stdout = capsys.readouterr().out
    assert (runs[0].run_dir(out) / "result.json").exists() and not runs[1].run_dir(out).exists()
    table = (out / "table.md").read_text()
    assert "### partial" in table and "cmd" in table
    assert "| Random | 3.50 | 25.00 | 15.00 | n/a (1 seed) | 1 | 0.50 |" in table  # one seed: no interval
    here = machine()
    cpu = f"{here['cpu']} ({here['cpu_capability']})"
    assert f"| Random | 0 | 15.00 | 25.00 | 0.50 | — | — | — | — | {cpu} |" in stdout
    assert stdout.startswith(f"1 finished runs -> {out}/table.md")


def test_step_cell_as_results_md_writes_it() -> None:
    assert step_cell(10_000, 100_000) == "10 000"
    assert step_cell(100_000, 100_000) == "100 000 (the final model)"
    assert step_cell(0, 4) == "0"


def _error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "Traceback" not in err, err
    return err


def test_report_of_a_missing_or_unfinished_folder_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("SB3_MQLC_TRACEBACK", raising=False)
    out = tmp_path / "out"
    err = _error(["report", str(tmp_path / "missing"), "--out", str(out)], capsys)
    assert "sb3-mqlc report: error: argument folder: no such folder:" in err and "missing'" in err
    (tmp_path / "grid" / "runs").mkdir(parents=True)  # a grid whose first run has not finished
    err = _error(["report", str(tmp_path / "grid"), "--out", str(out)], capsys)
    assert "sb3-mqlc: error: no finished run (runs/*/seed*/result.json) under" in err and "grid'" in err
    assert not out.exists()
