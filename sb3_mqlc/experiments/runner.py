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

With ``keep_best`` a run also keeps the model of its best curve point (the highest mean reward on
the curve seeds among the trained points, the final model included; the untrained model at step 0
is not a candidate), as SB3's ``EvalCallback(best_model_save_path=...)`` does (its first
evaluation comes after ``eval_freq`` steps), and evaluates it on the same final evaluation seeds
as the final model: the selection uses the curve seeds only, so its score on the disjoint
evaluation seeds is not biased by the choice.
The result gets a ``best`` entry, the run folder ``best_model.zip``, and the report a second table
(:func:`~sb3_mqlc.experiments.report.write_report`).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR
from sb3_mqlc.common.threads import default_threads, set_threads
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.backends import LocalBackend, SlurmBackend
from sb3_mqlc.experiments.metrics import EpisodeMetrics, evaluate
from sb3_mqlc.experiments.protocol import CURVE_SEED_OFFSET, eval_seeds
from sb3_mqlc.experiments.report import combined_table as _combined_table
from sb3_mqlc.experiments.report import full_markdown, seed_means, write_curves_csv, write_episodes_csv, write_report
from sb3_mqlc.experiments.session import open_session
from sb3_mqlc.experiments.stats import format_ci, mean_ci

__all__ = [
    "CURVE_SEED_OFFSET",
    "Experiment",
    "RunSpec",
    "combined_table",
    "comparison",
    "format_ci",
    "load_experiment",
    "load_result",
    "mean_ci",
    "run_one",
    "seed_means",
    "write_curves_csv",
    "write_episodes_csv",
]

RESULT_FILE = "result.json"
ERROR_FILE = "error.txt"
"""Written into a run folder when the run fails; removed when a later attempt succeeds."""


def machine() -> dict[str, Any]:
    """Where a run was made: a seed repeats its numbers on one CPU, not on another (torch's CPU kernels
    round differently), so every result says which processor and library versions made it."""
    import platform

    import torch

    model = platform.processor() or platform.machine()
    try:  # Linux names the processor here; platform.processor() gives only the architecture there
        with open("/proc/cpuinfo") as fh:
            model = next((line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")), model)
    except OSError:
        pass
    return {
        "cpu": model,
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),  # the vector kernels torch picked
        "cores": os.cpu_count(),
        "host": platform.node(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "numpy": np.__version__,
    }


@dataclass(frozen=True)
class RunSpec:
    """One training run.

    :param algo: a name of :data:`~sb3_mqlc.experiments.algos.ALGOS`
    :param seed: training seed (env seeds ``seed * 1000 + k``, model seed ``seed``)
    :param scenario: ``sparse`` | ``normal`` | ``dense``
    :param joint_steps: training budget in joint env steps
    :param eval_episodes: final evaluation episodes (seeds ``eval_seeds(eval_episodes)``)
    :param n_envs: parallel joint envs for training (DummyVecEnv)
    :param eval_points: periodic evaluations during training (at 0, T/k, ..., (k-1)T/k, and the
        final model at T), each on the same ``curve_episodes`` seeds (0: no curve)
    :param curve_episodes: episodes of each periodic evaluation
    :param config: env config overrides (the algorithm's own, e.g. MQLC's intention, go on top)
    :param env_overrides: env config applied last (e.g. the predictor comparison's ``intention``)
    :param hyperparams: keyword arguments of the algorithm
    :param label: the row name (defaults to the algorithm's)
    """

    algo: str
    seed: int
    scenario: str = "normal"
    joint_steps: int = 1000
    eval_episodes: int = 20
    n_envs: int = 1
    eval_points: int = 5
    curve_episodes: int = 3
    config: dict[str, Any] = field(default_factory=dict)
    env_overrides: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    def __hash__(self) -> int:
        return hash(json.dumps(self.settings(), sort_keys=True))

    @property
    def row(self) -> str:
        return self.label or get_algo(self.algo).label or self.algo

    def env_config(self) -> dict[str, Any]:
        return {**get_algo(self.algo).make_env_config(self.config), **self.env_overrides}

    def run_dir(self, out: str | Path) -> Path:
        return Path(out) / "runs" / slugify(self.row) / f"seed{self.seed}"

    def settings(self) -> dict[str, Any]:
        """What must match for a finished result to be reused."""
        return json.loads(json.dumps(asdict(self), sort_keys=True))


def slugify(text: str) -> str:
    """A folder name for a row label."""
    return re.sub(r"[^A-Za-z0-9.=+-]+", "_", text).strip("_").lower() or "run"


def load_result(spec: RunSpec, out: str | Path) -> dict[str, Any] | None:
    """The finished result of ``spec`` under ``out``, or None; ``ValueError`` if it was made differently."""
    path = spec.run_dir(out) / RESULT_FILE
    if not path.exists():
        return None
    result = json.loads(path.read_text())
    if result["spec"] != spec.settings():
        raise ValueError(
            f"{path} was made with other settings ({result['spec']}) than requested ({spec.settings()}); "
            "use another --out folder or delete that run"
        )
    return result


# --------------------------------------------------------------------------------------------
# one run
# --------------------------------------------------------------------------------------------
def _summary_point(joint_step: int, episodes: Sequence[EpisodeMetrics]) -> dict[str, float]:
    return {
        "joint_steps": int(joint_step),
        "length": float(np.mean([e.length for e in episodes])),
        "speed": float(np.mean([e.speed for e in episodes])),
        "reward": float(np.mean([e.reward for e in episodes])),
    }


def curve_seeds(spec: RunSpec) -> list[int]:
    """The fixed seeds of every periodic evaluation of a run (the same at every point)."""
    return eval_seeds(spec.curve_episodes, offset=CURVE_SEED_OFFSET) if spec.curve_episodes > 0 else []


@dataclass
class BestModel:
    """The parameters of the curve point with the highest mean reward so far (first one on a tie).

    What SB3's ``EvalCallback(best_model_save_path=...)`` keeps on disk, kept in memory (and in the
    run's checkpoints): ``model.get_parameters()`` at that point, restored with ``set_parameters``.
    """

    joint_steps: int = -1
    curve_reward: float = -math.inf
    parameters: dict[str, Any] | None = None

    def offer(self, model: Any, point: dict[str, float]) -> None:
        """Keep ``model``'s parameters if ``point`` (its curve evaluation) beats the best so far."""
        if point["reward"] > self.curve_reward:
            self.joint_steps, self.curve_reward = int(point["joint_steps"]), float(point["reward"])
            self.parameters = copy.deepcopy(model.get_parameters())


def _make_callback(
    eval_env: Any,
    spec: RunSpec,
    steps_per_joint: int,
    curve: list,
    position: int | None,
    next_eval: int = 0,
    best: BestModel | None = None,
):
    """An SB3 callback: periodic evaluation on fixed seeds (the curve) and a joint-step progress bar.

    ``next_eval``: the joint step of the next evaluation (0 for a new run; a resumed run's from its checkpoint).
    ``best``: offered every curve point (``keep_best``).
    """
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    seeds = curve_seeds(spec)
    every = max(spec.joint_steps // max(spec.eval_points, 1), 1)

    class CurveCallback(BaseCallback):
        def _on_training_start(self) -> None:
            self.next_eval = next_eval
            self.bar = tqdm(
                total=spec.joint_steps,
                desc=f"{spec.row[:28]} s{spec.seed}",
                unit="step",
                position=position,
                leave=position is None,
                dynamic_ncols=True,
                mininterval=1.0 if sys.stderr.isatty() else 30.0,
            )
            self._evaluate_if_due(self.num_timesteps // steps_per_joint)

        def _evaluate_if_due(self, joint: int) -> None:
            if spec.eval_points > 0 and joint >= self.next_eval and self.next_eval < spec.joint_steps:
                curve.append(_summary_point(joint, evaluate(self.model, eval_env, seeds)))
                if best is not None and joint > 0:  # the untrained model is on the curve, not a candidate
                    best.offer(self.model, curve[-1])
                self.next_eval += every

        def _on_step(self) -> bool:
            joint = self.num_timesteps // steps_per_joint
            self.bar.n = min(joint, spec.joint_steps)
            self.bar.refresh() if sys.stderr.isatty() else self.bar.update(0)
            self._evaluate_if_due(joint)
            return True

        def _on_training_end(self) -> None:
            self.bar.n = spec.joint_steps
            self.bar.close()

    return CurveCallback()


def run_one(
    spec: RunSpec,
    out: str | Path,
    position: int | None = None,
    save_model: bool = True,
    checkpoint_every: int | None = None,
    keep_best: bool = False,
) -> dict[str, Any]:
    """Train and evaluate one run (or load it if it has finished before); returns its result.

    :param checkpoint_every: joint env steps between checkpoints (``None``: none) under
        ``<run_dir>/checkpoints``; an unfinished run with a checkpoint resumes from it (exactly:
        :mod:`sb3_mqlc.common.checkpoint`), the checkpoints are deleted once ``result.json`` is written
    :param keep_best: also evaluate the model of the best curve point on the final evaluation seeds
        (the module docstring); needs ``spec.eval_points >= 1``
    """
    import gymnasium as gym
    import torch

    if keep_best:
        check_keep_best(spec, out)
    done = load_result(spec, out)
    if done is not None:
        return done
    set_threads(default_threads() or 1)  # one thread per run unless SB3_MQLC_THREADS / --threads says more
    env_config = spec.env_config()
    run_dir = spec.run_dir(out)
    run_dir.mkdir(parents=True, exist_ok=True)
    checkpoints = run_dir / CHECKPOINT_DIR
    session = open_session(
        spec.algo,
        spec.scenario,
        spec.seed,
        n_envs=spec.n_envs,
        config=env_config,
        hyperparams=spec.hyperparams,
        checkpoints=checkpoints if checkpoint_every else None,
        settings=spec.settings(),
    )
    model, n_agents, resumed = session.model, session.n_agents, session.resumed
    algo = session.algo
    eval_env = gym.make("MultiAgentHighway-v0", scenario=spec.scenario, config=env_config)
    curve: list[dict[str, float]] = []
    best = BestModel() if keep_best else None
    start = time.time()
    done_seconds = 0.0
    if algo.trainable:
        if resumed is not None:
            curve.extend(resumed.extra["curve"])
            done_seconds = resumed.extra["train_seconds"]
            if best is not None:
                _resume_best(best, resumed.extra, resumed.path)
        callback = _make_callback(
            eval_env, spec, session.timesteps(1), curve, position, resumed.extra["next_eval"] if resumed else 0, best
        )

        def checkpoint_state() -> dict[str, Any]:
            seconds = done_seconds + time.time() - start
            state = {"curve": list(curve), "next_eval": callback.next_eval, "train_seconds": seconds}
            return state if best is None else {**state, "best": copy.deepcopy(best.__dict__)}

        session.learn(spec.joint_steps, checkpoint_every, callback=callback, extra=checkpoint_state)
    train_seconds = done_seconds + time.time() - start
    start = time.time()
    episodes = evaluate(model, eval_env, eval_seeds(spec.eval_episodes))
    eval_seconds = time.time() - start
    final = _summary_point(spec.joint_steps, episodes)
    if spec.eval_points > 0:  # the curve's last point: the final model on the curve's own seeds
        last = _summary_point(spec.joint_steps, evaluate(model, eval_env, curve_seeds(spec)))
        if not algo.trainable:  # nothing changes during "training": a flat curve
            curve.append({**last, "joint_steps": 0})
        curve.append(last)
    if save_model and algo.trainable:
        model.save(run_dir / "model.zip")
    if best is not None:
        best_result = _evaluate_best(model, eval_env, spec, best, curve[-1], episodes, run_dir, save_model)
    session.close()
    eval_env.close()
    result = {
        "spec": spec.settings(),
        "row": spec.row,
        "n_agents": n_agents,
        "env_config": env_config,
        "episodes": [e.as_dict() for e in episodes],
        "curve": curve,
        "curve_seeds": curve_seeds(spec),
        "final": final,
        "train_seconds": train_seconds,
        "eval_seconds": eval_seconds,
        "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
        "torch_threads": torch.get_num_threads(),
        "machine": machine(),
    }
    if best is not None:
        result["best"] = best_result
    tmp = run_dir / (RESULT_FILE + ".tmp")
    tmp.write_text(json.dumps(result, indent=1))
    os.replace(tmp, run_dir / RESULT_FILE)
    shutil.rmtree(checkpoints, ignore_errors=True)
    (run_dir / ERROR_FILE).unlink(missing_ok=True)  # an earlier attempt's failure, now stale
    return result


def check_keep_best(spec: RunSpec, out: str | Path) -> None:
    """``ValueError`` where ``keep_best`` cannot be honoured: no curve, or a result finished without it."""
    if spec.eval_points < 1:
        raise ValueError(
            f"keep_best chooses the model on the curve's evaluations: it needs eval_points >= 1, got {spec.eval_points}"
        )
    done = load_result(spec, out)
    if done is not None and "best" not in done:
        raise ValueError(
            f"{spec.run_dir(out) / RESULT_FILE} was finished without keep_best, so its best model is unknown: "
            "delete that run to retrain it, or run without --keep-best"
        )


def _resume_best(best: BestModel, extra: dict[str, Any], path: Path) -> None:
    if "best" not in extra:
        raise ValueError(
            f"checkpoint {path} was written without keep_best: its curve's best model is unknown; "
            "delete the checkpoints to retrain the run, or run without --keep-best"
        )
    best.__dict__.update(extra["best"])


def _evaluate_best(
    model: Any,
    eval_env: Any,
    spec: RunSpec,
    best: BestModel,
    last: dict[str, float],
    final_episodes: list[EpisodeMetrics],
    run_dir: Path,
    save_model: bool,
) -> dict[str, Any]:
    """The ``best`` entry of a result: where the best curve point was, its episodes on the final seeds.

    The final model (its curve point ``last``) competes too; when it wins, or for an untrained
    policy, its final evaluation is the best model's. Otherwise ``model`` gets the best parameters
    (after the final model was evaluated and saved) and is evaluated on the same final seeds.
    """
    if not get_algo(spec.algo).trainable:  # nothing changed during "training": the policy is its own best
        best.joint_steps, best.curve_reward = int(last["joint_steps"]), float(last["reward"])
    else:
        best.offer(model, last)
    if best.joint_steps == int(last["joint_steps"]):
        episodes = final_episodes
        if save_model and (run_dir / "model.zip").exists():
            shutil.copyfile(run_dir / "model.zip", run_dir / "best_model.zip")
    else:
        model.set_parameters(best.parameters, exact_match=True, device=model.device)
        episodes = evaluate(model, eval_env, eval_seeds(spec.eval_episodes))
        if save_model:
            model.save(run_dir / "best_model.zip")
    return {
        "joint_steps": best.joint_steps,
        "curve_reward": best.curve_reward,
        "episodes": [e.as_dict() for e in episodes],
        "final": _summary_point(best.joint_steps, episodes),
    }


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
