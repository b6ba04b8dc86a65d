"""The report of an experiment folder whose grid is not complete yet (``sb3-mqlc report``).

``sb3-mqlc compare`` writes ``table.md``, ``stats.md`` / ``stats.json``, ``episodes.csv``,
``curves.csv`` and ``curves.png`` only when every run of its grid has finished. For a grid that
takes longer than one sitting, :func:`partial_report` copies each finished run's ``result.json``
into another folder (so that rerunning the same ``compare`` command with ``--out`` pointing there
skips them) and writes the same outputs there for the runs finished so far; :func:`per_run_table`
gives one line per run (its final model and, with ``--keep-best``, its best curve point; the
machine that made it).

    sb3-mqlc report runs/rerun/normal-paper --out docs/results/rerun/normal-paper \\
        --command "sb3-mqlc compare ..." --title "normal, paper traffic (partial)"
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from sb3_mqlc.experiments.algos import ALGOS
from sb3_mqlc.experiments.runner import RESULT_FILE, Experiment, RunSpec, load_experiment, seed_means

PARTIAL_TITLE = "Comparison (finished runs only)"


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


def partial_report(
    folder: str | Path, out: str | Path, *, title: str = PARTIAL_TITLE, command: str = ""
) -> tuple[dict[RunSpec, dict[str, Any]], list[RunSpec]]:
    """Copy ``folder``'s finished runs into ``out`` and write ``out``'s report for them.

    :param folder: the experiment folder the runner writes to (its ``--out``)
    :param out: where the finished runs' ``result.json`` and the report go (``table.md``,
        ``stats.md``, ``stats.json``, ``episodes.csv``, ``curves.csv``, ``curves.png``)
    :param title: heading of the table
    :param command: the command that makes the whole grid (written above the table)
    :return: the finished runs' results and their specs in table order (rows as in ``ALGOS``,
        then seeds), for :func:`per_run_table`
    :raises FileNotFoundError: ``folder`` does not exist
    :raises ValueError: no run of ``folder`` has finished
    """
    source, target_root = Path(folder), Path(out)
    if not source.is_dir():
        raise FileNotFoundError(f"no such folder: {str(source)!r}")
    results = load_experiment(source)
    if not results:
        raise ValueError(f"no finished run (runs/*/seed*/{RESULT_FILE}) under {str(source)!r}")
    same = target_root.resolve() == source.resolve()  # the report written beside the running grid
    for spec in results:
        if not same:
            target = spec.run_dir(target_root)
            target.mkdir(parents=True, exist_ok=True)
            shutil.copy2(spec.run_dir(source) / RESULT_FILE, target / RESULT_FILE)
    rank = {name: i for i, name in enumerate(ALGOS)}
    specs = sorted(results, key=lambda s: (rank.get(s.algo, len(rank)), s.row, s.seed))
    Experiment(runs=specs, out=target_root, title=title, command=command, results=results).write_outputs()
    return results, specs
