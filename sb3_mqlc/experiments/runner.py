"""The comparison runner behind ``sb3-mqlc compare | ablate | sweep | predictors``.

One *run* = one algorithm (with its hyperparameters and env options) x one training seed, trained
for a budget counted in **joint env steps** (the same simulation for every algorithm, whatever
SB3 counts), evaluated periodically during training (the training curve) and finally with the
deterministic policy on fixed evaluation seeds disjoint from the training seeds
(:mod:`sb3_mqlc.experiments.protocol`).

Each run writes ``OUT/runs/<row>/seed<k>/result.json`` when it finishes; a run whose result file
exists (with the same settings) is not redone, so an interrupted experiment resumes where it
stopped and several ``--workers`` processes share the list of runs. Runs are dispatched by a
backend (:mod:`sb3_mqlc.experiments.backends`): local processes by default. After all runs, the
experiment folder gets ``episodes.csv``, ``curves.csv``, ``table.md``, ``stats.json``,
``stats.md`` (:mod:`sb3_mqlc.experiments.report`, statistics from
:mod:`sb3_mqlc.experiments.stats`) and ``curves.png``: mean reward over the training seeds with a
min-max band, one line per row; every point of every curve is evaluated on the same
``curve_episodes`` fixed seeds (1 500 000, ...).

By concern: :mod:`~sb3_mqlc.experiments.spec` (a run's settings, folder and result files),
:mod:`~sb3_mqlc.experiments.run` (one run: train, evaluate, ``keep_best``),
:mod:`~sb3_mqlc.experiments.session` (the training itself, shared with ``train`` and tuning) and
this module (an experiment: many runs on a backend, then the outputs). Their public names are
importable from here too.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.backends import LocalBackend, SlurmBackend
from sb3_mqlc.experiments.protocol import CURVE_SEED_OFFSET
from sb3_mqlc.experiments.report import combined_table as _combined_table
from sb3_mqlc.experiments.report import full_markdown, seed_means, write_curves_csv, write_episodes_csv, write_report
from sb3_mqlc.experiments.run import check_keep_best, run_one
from sb3_mqlc.experiments.spec import ERROR_FILE, RESULT_FILE, RunSpec, curve_seeds, load_result, machine, slugify
from sb3_mqlc.experiments.stats import format_ci, mean_ci

__all__ = [  # the runner's names, wherever they live (spec.py, run.py), for one import
    "CURVE_SEED_OFFSET",
    "ERROR_FILE",
    "RESULT_FILE",
    "Experiment",
    "RunSpec",
    "combined_table",
    "comparison",
    "curve_seeds",
    "format_ci",
    "load_experiment",
    "load_result",
    "machine",
    "mean_ci",
    "run_one",
    "seed_means",
    "slugify",
    "write_curves_csv",
    "write_episodes_csv",
]


# --------------------------------------------------------------------------------------------
# an experiment: many runs, then the table, the CSVs and the figure
# --------------------------------------------------------------------------------------------
@dataclass
class Experiment:
    """A set of runs sharing an output folder.

    :param title: heading of the Markdown table
    :param command: the command line that made it (written above the table)
    :param checkpoint_every: joint env steps between a run's checkpoints (``None``: none); an
        interrupted run resumes from its last one
    :param keep_best: every run also evaluates its best curve point's model (:func:`run_one`)
    """

    runs: list[RunSpec]
    out: Path
    title: str = "Comparison"
    command: str = ""
    checkpoint_every: int | None = None
    keep_best: bool = False
    results: dict[RunSpec, dict[str, Any]] = field(default_factory=dict)
    failures: dict[RunSpec, str] = field(default_factory=dict)

    def pending(self) -> list[RunSpec]:
        return [spec for spec in self.runs if load_result(spec, self.out) is None]

    def run(self, workers: int = 1, backend: LocalBackend | SlurmBackend | None = None) -> Experiment:
        """Run every unfinished run, then write the outputs.

        :param workers: local processes (when no ``backend`` is given)
        :param backend: where the runs execute (default: ``LocalBackend(workers)``)
        """
        from tqdm.auto import tqdm

        backend = backend or LocalBackend(workers)
        self.out.mkdir(parents=True, exist_ok=True)
        todo = self.pending()
        skipped = len(self.runs) - len(todo)
        if skipped:
            print(f"{skipped} of {len(self.runs)} runs already finished under {self.out}; skipping them")
        parallel = isinstance(backend, LocalBackend) and backend.workers > 1
        overall = tqdm(
            total=len(todo),
            desc="runs",
            unit="run",
            position=0 if parallel else None,
            disable=not todo,
            mininterval=1.0 if sys.stderr.isatty() else 30.0,
        )
        if self.keep_best:
            self._check_keep_best()
        outcomes = backend.run(
            run_one, todo, self.out, checkpoint_every=self.checkpoint_every, keep_best=self.keep_best
        )
        for outcome in outcomes:
            self._collect(*outcome)
            overall.update()
        overall.close()
        for spec in self.runs:
            if spec not in self.results and spec not in self.failures:
                result = load_result(spec, self.out)
                if result is not None:
                    self.results[spec] = result
        self.write_outputs()
        for spec, error in self.failures.items():
            print(f"run {spec.row} seed {spec.seed} failed:\n{error}", file=sys.stderr)
        return self

    def _check_keep_best(self) -> None:
        """Refuse ``keep_best`` before any run starts where it cannot be honoured (no curve, old results)."""
        for spec in self.runs:
            check_keep_best(spec, self.out)

    def _collect(self, spec: RunSpec, result: dict[str, Any] | None, error: str | None) -> None:
        if result is not None:
            self.results[spec] = result
        else:
            self.failures[spec] = error or "unknown error"
            (spec.run_dir(self.out)).mkdir(parents=True, exist_ok=True)
            (spec.run_dir(self.out) / ERROR_FILE).write_text(error or "")

    # ---- outputs ------------------------------------------------------------------------
    def rows(self) -> list[str]:
        seen: list[str] = []
        for spec in self.runs:
            if spec.row not in seen:
                seen.append(spec.row)
        return seen

    def write_outputs(self) -> None:
        from sb3_mqlc.experiments.plots import plot_curves

        failed = [spec.row for spec in self.failures]
        write_report(self.results, self.rows(), self.out, failed, self.title, self.command, self.runs)
        every: dict[str, list[Any]] = {
            row: [r["curve"] for s, r in self.results.items() if s.row == row and r["curve"]] for row in self.rows()
        }
        curves: dict[str, Sequence[Sequence[dict[Any, Any]]]] = {row: c for row, c in every.items() if c}
        finals: dict[str, Sequence[float]] = {
            row: list(seed_means([r for s, r in self.results.items() if s.row == row], "reward"))
            for row in self.rows()
            if any(s.row == row for s in self.results)
        }
        if curves:
            per_point = sorted({s.curve_episodes for s in self.results})
            plot_curves(
                curves,
                self.out / "curves.png",
                title=self.title,
                finals=finals,
                episodes_per_point=per_point[0] if len(per_point) == 1 else None,
            )

    def markdown(self) -> str:
        """Table 5's layout: Length, Speed, Reward as mean ± 95 % CI over the training seeds, IQM, P(MQLC >)
        (and the best curve points' table where the runs kept them): what ``table.md`` holds."""
        failed = [spec.row for spec in self.failures]
        return full_markdown(self.results, self.rows(), failed, self.title, self.command, self.runs)


def comparison(
    algos: Sequence[str],
    seeds: Sequence[int],
    *,
    labels: Sequence[str] | None = None,
    hyperparams: Sequence[dict[str, Any]] | None = None,
    env_overrides: Sequence[dict[str, Any]] | None = None,
    **common: Any,
) -> list[RunSpec]:
    """The runs of ``algos`` (optionally with a label, hyperparams, env overrides each) x ``seeds``."""
    runs = []
    for i, algo in enumerate(algos):
        get_algo(algo)  # fail early on an unknown name
        for seed in seeds:
            runs.append(
                RunSpec(
                    algo=algo,
                    seed=int(seed),
                    label=labels[i] if labels else "",
                    hyperparams=dict(hyperparams[i]) if hyperparams else {},
                    env_overrides=dict(env_overrides[i]) if env_overrides else {},
                    **common,
                )
            )
    return runs


def load_experiment(out: str | Path) -> dict[RunSpec, dict[str, Any]]:
    """Every finished run under an experiment folder, keyed by its :class:`RunSpec`."""
    results = {}
    for path in sorted(Path(out).glob(f"runs/*/seed*/{RESULT_FILE}")):
        result = json.loads(path.read_text())
        results[RunSpec(**result["spec"])] = result
    return results


def combined_table(folders: Sequence[str | Path], rows: Sequence[str] | None = None) -> str:
    """Table 5's full layout: one Length / Speed / Reward column group per experiment folder (scenario).

    :param rows: row order (default: the order of the algorithms in ``ALGOS``)
    """
    from sb3_mqlc.experiments.algos import ALGOS

    experiments = [(Path(f), load_experiment(f)) for f in folders]
    rank = {name: i for i, name in enumerate(ALGOS)}
    found = sorted({(rank.get(s.algo, len(rank)), s.row) for _, results in experiments for s in results})
    order: list[str] = list(rows or [])
    order += [row for _, row in found if row not in order]
    named = []
    for folder, results in experiments:
        specs = list(results)
        name = f"{specs[0].scenario} ({specs[0].joint_steps} steps)" if specs else folder.name
        preset = specs[0].config.get("preset", "default") if specs else "default"
        named.append((name if preset == "default" else f"{name}, preset {preset}", results))
    return _combined_table(named, order)
