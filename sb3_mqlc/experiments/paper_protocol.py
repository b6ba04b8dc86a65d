"""The paper's evaluation protocol, applied after the fact to the saved models of an experiment.

The authors' result scripts (``result/random_result.py`` of their code) test a model on 100
episodes in which only the first AV's crash ends an episode, and report the mean of the best 90
episodes by reward. Our protocol (:mod:`sb3_mqlc.experiments.protocol`) counts every episode and
ends one on any AV's crash. :func:`evaluate_run` replays a finished run's saved models (the final
``model.zip`` and, with ``--keep-best``, ``best_model.zip``; the constant and random rows need
none) on ``episodes`` evaluation seeds (``1 000 000 ...``, disjoint from training) with
``termination="first"``, and records both the mean over every episode and the mean over the best
``keep``. :func:`paper_protocol_markdown` puts them beside our score and the paper's Table 5.

``sb3-mqlc paper-eval OUT`` runs it over a ``compare`` folder (docs/experiments.md).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.metrics import EpisodeMetrics, evaluate
from sb3_mqlc.experiments.protocol import EVAL_SEED_OFFSET, RUN_SEED_STRIDE, eval_seeds
from sb3_mqlc.experiments.stats import format_ci, format_interval, probability_of_improvement_ci

PAPER_EPISODES = 100
"""Test episodes of the authors' result scripts."""
PAPER_KEPT = 90
"""Episodes of those kept (the best by reward) in the reported mean."""
PROTOCOL_FILE = "paper_protocol.json"
"""Written into each run folder by :func:`evaluate_run`."""

PAPER_TABLE5: dict[str, dict[str, tuple[float, float, float]]] = {
    "sparse": {
        "Random": (10.31, 24.13, 20.99),
        "DDPG": (14.84, 23.86, 25.60),
        "DDPG-MBE": (12.77, 23.11, 23.42),
        "DQN": (30.67, 20.69, 42.50),
        "Double DQN": (33.28, 24.13, 43.21),
        "D3QN": (28.76, 23.69, 39.78),
        "QCOMBO": (25.04, 24.25, 34.11),
        "MQLC": (33.86, 23.80, 42.89),
    },
    "normal": {
        "Random": (8.64, 23.00, 18.33),
        "DDPG": (8.34, 23.19, 19.29),
        "DDPG-MBE": (7.71, 22.87, 17.62),
        "DQN": (22.22, 23.03, 49.47),
        "Double DQN": (29.93, 21.86, 63.09),
        "D3QN": (31.84, 22.49, 67.72),
        "QCOMBO": (29.18, 25.60, 66.23),
        "MQLC": (34.89, 24.94, 71.52),
    },
    "dense": {
        "Random": (9.13, 21.06, 25.71),
        "DDPG": (9.14, 22.52, 27.35),
        "DDPG-MBE": (6.37, 22.40, 18.29),
        "DQN": (18.32, 19.70, 48.52),
        "Double DQN": (23.60, 20.94, 67.49),
        "D3QN": (23.08, 22.97, 65.74),
        "QCOMBO": (25.76, 22.37, 75.52),
        "MQLC": (28.81, 25.08, 85.77),
    },
}
"""The paper's Table 5: (Length, Speed, Reward) per scenario and row."""


def paper_row(label: str) -> str:
    """The paper's row a label stands for: ``"MQLC (authors' schedule)"`` -> ``"MQLC"``."""
    return label.split(" (")[0]


def best_mean(values: Sequence[float], order: Sequence[float], keep: int) -> float:
    """The mean of ``values`` over the ``keep`` episodes with the highest ``order`` (the reward).

    Ties at the cut are broken by episode order (a stable sort), so the choice is reproducible.
    """
    if not 1 <= keep <= len(values) or len(order) != len(values):
        raise ValueError(f"keep must lie in [1, {len(values)}] with one order value per episode, got keep={keep!r}")
    ranked = np.argsort(-np.asarray(order, dtype=np.float64), kind="stable")[:keep]
    return float(np.mean(np.asarray(values, dtype=np.float64)[ranked]))


def summarize_paper(episodes: Sequence[EpisodeMetrics], keep: int) -> dict[str, Any]:
    """Means over every episode and over the best ``keep`` by reward, and the crash rate."""
    rewards = [e.reward for e in episodes]
    out: dict[str, Any] = {"episodes": len(episodes), "kept": keep}
    for metric in ("length", "speed", "reward"):
        values = [getattr(e, metric) for e in episodes]
        out[f"{metric}_all"] = float(np.mean(values))
        out[f"{metric}_best"] = best_mean(values, rewards, keep)
    out["crash_rate"] = float(np.mean([e.crashed for e in episodes]))
    return out


def _policies(spec: Any, run_dir: Path) -> dict[str, Any]:
    """The run's models by name (``final``, ``best``), or the untrained policy of a constant / random row."""
    from sb3_mqlc.envs import make_joint_vec_env

    algo = get_algo(spec.algo)
    if not algo.trainable:
        venv = make_joint_vec_env(spec.scenario, seed=spec.seed * RUN_SEED_STRIDE, config=spec.env_config())
        return {"final": algo.build(venv, spec.seed, dict(spec.hyperparams))}
    models = {}
    for name, file in (("final", "model.zip"), ("best", "best_model.zip")):
        if (run_dir / file).exists():
            models[name] = algo.model_class.load(run_dir / file, device="cpu")
    if "final" not in models:
        raise ValueError(f"{run_dir}: no model.zip to evaluate (was the run made with save_model=False?)")
    return models


def evaluate_run(spec: Any, out: str | Path, episodes: int = PAPER_EPISODES, keep: int = PAPER_KEPT) -> dict[str, Any]:
    """Evaluate one finished run under the paper's protocol; cached in its ``paper_protocol.json``.

    :param spec: the run's :class:`~sb3_mqlc.experiments.runner.RunSpec`
    :param out: the experiment folder
    :param episodes: test episodes (seeds ``1 000 000 ...``)
    :param keep: the best episodes by reward kept in the ``*_best`` means
    :return: ``{"settings": ..., "final": summary, "best": summary (with --keep-best)}``, each
        summary with its per-episode metrics
    """
    import gymnasium as gym
    import torch

    from sb3_mqlc.envs import register_envs

    if not 1 <= int(keep) <= int(episodes):
        raise ValueError(f"keep must lie in [1, episodes={episodes}], got {keep!r}")
    run_dir = spec.run_dir(out)
    settings = {"episodes": int(episodes), "keep": int(keep), "termination": "first", "spec": spec.settings()}
    path = run_dir / PROTOCOL_FILE
    if path.exists():
        cached = json.loads(path.read_text())
        if cached.get("settings") == settings:
            return cached
    torch.set_num_threads(1)
    register_envs()
    env = gym.make("MultiAgentHighway-v0", scenario=spec.scenario, config={**spec.env_config(), "termination": "first"})
    result: dict[str, Any] = {"settings": settings}
    for name, policy in _policies(spec, run_dir).items():
        played = evaluate(policy, env, eval_seeds(int(episodes)))
        result[name] = {**summarize_paper(played, int(keep)), "per_episode": [e.as_dict() for e in played]}
    env.close()
    path.write_text(json.dumps(result, indent=1))
    return result


def _ours(result: dict[str, Any], which: str) -> float:
    """Our protocol's mean reward of a run (every episode of the final model or of the best point)."""
    episodes = result["episodes"] if which == "final" else result["best"]["episodes"]
    return float(np.mean([e["reward"] for e in episodes]))


def paper_protocol_markdown(
    results: dict[Any, dict[str, Any]],
    protocol: dict[Any, dict[str, Any]],
    rows: Sequence[str],
    scenario: str,
    reference: str = "MQLC",
) -> str:
    """Reward per row: the paper's Table 5, ours, and the paper's protocol (all and best-``keep``
    episodes, first-AV termination), for the final model and the best curve point; mean ± 95 % t
    over training seeds, and P(reference >) under the paper's protocol with its bootstrap CI."""
    paper = PAPER_TABLE5.get(scenario, {})
    first = next(iter(protocol.values()))["settings"]
    n, keep = first["episodes"], first["keep"]
    has_best = any("best" in p for p in protocol.values())
    columns = [
        "paper (Table 5)",
        "ours: final, every episode",
        f"final, first-AV: all {n}",
        f"final, first-AV: best {keep}",
    ]
    if has_best:
        columns += ["ours: best point", f"best point, first-AV: all {n}", f"best point, first-AV: best {keep}"]
    columns += [f"P({reference} >), final best {keep}", "crash rate (first AV)"]
    lines = ["| Method | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]

    def by_row(row: str) -> list[Any]:
        return sorted((s for s in protocol if s.row == row), key=lambda s: s.seed)

    ref_scores = [protocol[s]["final"]["reward_best"] for s in by_row(reference)]
    for row in rows:
        specs = by_row(row)
        if not specs:
            continue
        final = [protocol[s]["final"] for s in specs]
        cells = [
            f"{paper[paper_row(row)][2]:.2f}" if paper_row(row) in paper else "—",
            format_ci([_ours(results[s], "final") for s in specs]),
            format_ci([f["reward_all"] for f in final]),
            format_ci([f["reward_best"] for f in final]),
        ]
        if has_best:
            best: list[dict[str, Any]] = [protocol[s]["best"] for s in specs if "best" in protocol[s]]
            if len(best) == len(specs) and all("best" in results[s] for s in specs):
                cells += [
                    format_ci([_ours(results[s], "best") for s in specs]),
                    format_ci([b["reward_all"] for b in best]),
                    format_ci([b["reward_best"] for b in best]),
                ]
            else:
                cells += ["—", "—", "—"]
        scores = [f["reward_best"] for f in final]
        if row == reference or not ref_scores:
            cells.append("—")
        elif len(ref_scores) < 2 or len(scores) < 2:
            cells.append(f"n/a ({min(len(ref_scores), len(scores))} seed)")
        else:
            cells.append(format_interval(*probability_of_improvement_ci(ref_scores, scores)))
        cells.append(f"{np.mean([f['crash_rate'] for f in final]):.2f}")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    note = (
        f"Reward, mean ± 95 % t-interval over training seeds. The paper's protocol: {n} test episodes "
        f"on seeds {EVAL_SEED_OFFSET}+, only the first AV's crash ends an episode, the mean of the best "
        f"{keep} by reward ('best {keep}') beside the mean of all {n}; 'ours': {first['spec']['eval_episodes']} "
        "episodes, any crash ends one, every episode counted. P: a random run of the reference scores "
        "higher under the paper's protocol."
    )
    return "\n".join([note, "", *lines, ""])


def evaluate_experiment(
    out: str | Path,
    episodes: int = PAPER_EPISODES,
    keep: int = PAPER_KEPT,
    rows: Sequence[str] | None = None,
    reference: str = "MQLC",
    progress: bool = True,
) -> str:
    """:func:`evaluate_run` for every finished run under ``out`` (of ``rows`` only, if given), then
    ``out/paper_protocol.md`` over every run evaluated so far; returns its text."""
    from sb3_mqlc.experiments.runner import load_experiment

    if not 1 <= int(keep) <= int(episodes):
        raise ValueError(f"--keep must lie in [1, --eval-episodes]; got --eval-episodes {episodes}, --keep {keep}")
    results = load_experiment(out)
    if not results:
        raise ValueError(f"{out}: no finished run (no runs/*/seed*/result.json); is it a compare folder?")
    from sb3_mqlc.experiments.algos import ALGOS

    rank = {name: i for i, name in enumerate(ALGOS)}  # the rows in the order of table.md
    order = list(dict.fromkeys(s.row for s in sorted(results, key=lambda s: (rank.get(s.algo, len(rank)), s.row))))
    if rows is not None:
        unknown = sorted(set(rows) - set(order))
        if unknown:
            raise ValueError(f"no finished runs of {unknown} under {out}; rows there: {order}")
    todo = [s for s in sorted(results, key=lambda s: (order.index(s.row), s.seed)) if rows is None or s.row in rows]
    for i, spec in enumerate(todo):
        if progress:
            print(f"[{i + 1}/{len(todo)}] {spec.row} seed {spec.seed}", flush=True)
        evaluate_run(spec, out, episodes, keep)
    protocol = {}
    for spec in results:
        path = spec.run_dir(out) / PROTOCOL_FILE
        if path.exists():
            cached = json.loads(path.read_text())
            if cached["settings"]["episodes"] == int(episodes) and cached["settings"]["keep"] == int(keep):
                protocol[spec] = cached
    scenario = next(iter(results)).scenario
    text = paper_protocol_markdown(
        results, protocol, [r for r in order if r != reference] + [reference], scenario, reference
    )
    Path(out, "paper_protocol.md").write_text(text)
    return text


__all__ = [
    "PAPER_EPISODES",
    "PAPER_KEPT",
    "PAPER_TABLE5",
    "best_mean",
    "evaluate_experiment",
    "evaluate_run",
    "paper_protocol_markdown",
    "paper_row",
    "summarize_paper",
]
