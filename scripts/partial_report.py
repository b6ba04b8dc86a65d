"""Report the finished runs of an experiment folder whose grid is not complete yet.

``sb3-mqlc compare`` writes ``table.md``, ``stats.md`` / ``stats.json``, ``episodes.csv``,
``curves.csv`` and ``curves.png`` only when every run of its grid has finished. For a grid that
takes longer than one sitting, this script copies each finished run's ``result.json`` into
``--out`` (so that rerunning the same ``compare`` command with ``--out`` pointing there skips them)
and writes the same outputs for the runs finished so far, then prints one line per run (its final
model and, with ``--keep-best``, its best curve point; the machine that made it):

    python scripts/partial_report.py runs/rerun/normal-paper --out docs/results/rerun/normal-paper \
        --command "sb3-mqlc compare ..." --title "normal, paper traffic (partial)"
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path
from typing import Any

from sb3_mqlc.experiments.algos import ALGOS
from sb3_mqlc.experiments.runner import RESULT_FILE, Experiment, RunSpec, load_experiment, seed_means


def _scores(evaluation: dict[str, Any]) -> str:
    """Reward | Speed | crash rate over the ``episodes`` of a result or of its ``best`` entry."""
    return " | ".join(f"{seed_means([evaluation], metric)[0]:.2f}" for metric in ("reward", "speed", "crashed"))


def step_cell(step: int, joint_steps: int) -> str:
    """A curve point's joint step as docs/results/rerun-grid4.md writes it: ``10 000``, or
    ``100 000 (the final model)``.
    """
    cell = f"{step:,}".replace(",", " ")
    return f"{cell} (the final model)" if step == joint_steps else cell


def per_run_table(results: dict[RunSpec, dict[str, Any]], specs: list[RunSpec]) -> str:
    """Markdown: per run, the final model's Reward / Speed / crash rate, the best point's, the CPU."""
    lines = [
        "| Method | seed | final Reward | final Speed | final crash rate "
        "| best point at step | best Reward | best Speed | best crash rate | CPU |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for spec in specs:
        result = results[spec]
        best = result.get("best")
        best_cells = "— | — | — | —"
        if best:
            best_cells = f"{step_cell(best['joint_steps'], spec.joint_steps)} | {_scores(best)}"
        machine = result.get("machine")  # results made before the runner recorded it have none
        cpu = f"{machine['cpu']} ({machine['cpu_capability']})" if machine else "not recorded"
        lines.append(f"| {spec.row} | {spec.seed} | {_scores(result)} | {best_cells} | {cpu} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="the experiment folder the runner writes to (its --out)")
    parser.add_argument("--out", required=True, help="where the finished runs and the report go")
    parser.add_argument("--command", default="", help="the command that makes the whole grid")
    parser.add_argument("--title", default="Comparison (finished runs only)")
    args = parser.parse_args()

    source, out = Path(args.folder), Path(args.out)
    results = load_experiment(source)
    if not results:
        raise SystemExit(f"no finished run (runs/*/seed*/{RESULT_FILE}) under {source}")
    for spec in results:
        target = spec.run_dir(out)
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy2(spec.run_dir(source) / RESULT_FILE, target / RESULT_FILE)
    rank = {name: i for i, name in enumerate(ALGOS)}
    specs = sorted(results, key=lambda s: (rank.get(s.algo, len(rank)), s.row, s.seed))
    experiment = Experiment(runs=specs, out=out, title=args.title, command=args.command, results=results)
    experiment.write_outputs()
    print(f"{len(results)} finished runs -> {out}/table.md")
    print((out / "table.md").read_text())
    print(per_run_table(results, specs))


if __name__ == "__main__":
    main()
