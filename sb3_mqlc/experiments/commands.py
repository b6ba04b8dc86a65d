"""The experiment subcommands of ``sb3-mqlc``: the paper's Tables 5-9 and Figures 5-9.

    sb3-mqlc compare --scenario normal --algos random dqn mqlc --timesteps 3000 --seeds 3 --out runs/normal
    sb3-mqlc ablate --scenario normal --timesteps 3000 --seeds 3 --out runs/ablation            # Table 8
    sb3-mqlc sweep --param reg_coef --values 0.1 0.3 0.5 --timesteps 3000 --out runs/lambda     # Table 6
    sb3-mqlc sweep --param urgency_threshold --values 0.5 1 1.5 --out runs/epsilon           # Table 7
    sb3-mqlc predictors --predictors gcn_gru lstm --out runs/predictors                      # Table 9
    sb3-mqlc urgency --scenario normal --steps 1000 --out docs/figures/urgency.png           # Figure 7
    sb3-mqlc record --algo mqlc --model runs/normal/runs/mqlc/seed0/model.zip --out ep.gif   # Figure 9
    sb3-mqlc table runs/sparse runs/normal runs/dense                                         # Table 5

Budgets (``--timesteps``) are joint env steps for every algorithm. Each subparser is added by its
``add_*_parser(subparsers)`` function; :func:`add_experiment_parsers` adds them all.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

import yaml

from sb3_mqlc.envs import SCENARIOS
from sb3_mqlc.envs.presets import PRESETS
from sb3_mqlc.experiments.algos import ABLATION_ALGOS, ALGOS, COMPARISON_ALGOS, load_hyperparams

PREDICTOR_LABELS = {
    "gcn_gru": "GCN+GRU",
    "lstm": "LSTM",
    "constant_velocity": "constant velocity",
    "polynomial": "polynomial",
}


def _command_line() -> str:
    return "sb3-mqlc " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def _add_budget_args(p: argparse.ArgumentParser, scenario: str = "normal") -> None:
    p.add_argument("--scenario", default=scenario, choices=sorted(SCENARIOS))
    p.add_argument("--timesteps", type=int, default=3000, help="training budget per run, in joint env steps")
    p.add_argument("--seeds", type=int, default=3, help="training seeds 0..K-1")
    p.add_argument("--seed-start", type=int, default=0, help="first training seed")
    p.add_argument("--eval-episodes", type=int, default=20, help="final evaluation episodes per run")
    p.add_argument("--eval-points", type=int, default=5, help="periodic evaluations during training (the curve)")
    p.add_argument("--curve-episodes", type=int, default=3, help="episodes per periodic evaluation")
    p.add_argument("--n-envs", type=int, default=1, help="parallel joint envs per run (DummyVecEnv)")
    p.add_argument("--workers", type=int, default=1, help="runs trained in parallel processes (local backend)")
    _add_backend_args(p)
    p.add_argument("--config", help='JSON of env config overrides, e.g. \'{"simulation": "fast"}\'')
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help="traffic preset (sb3_mqlc.envs.presets), the same as --config '{\"preset\": ...}'",
    )
    p.add_argument("--hyperparams", help="YAML mapping algo name -> keyword arguments (applies to that algo)")
    p.add_argument("--out", required=True, help="experiment folder (runs/, episodes.csv, table.md, curves.png)")


def _add_backend_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("cluster", "run each training run as a SLURM job (submitit); docs/experiments.md")
    g.add_argument("--backend", default="local", choices=["local", "slurm"], help="where runs execute")
    g.add_argument("--slurm-partition", help="SLURM partition (default: the cluster's default)")
    g.add_argument("--slurm-time", type=int, default=240, help="time limit per job [min]")
    g.add_argument("--slurm-mem-gb", type=float, default=4.0, help="memory per job [GB]")
    g.add_argument("--slurm-cpus", type=int, default=1, help="CPUs per job")
    g.add_argument("--slurm-array-parallelism", type=int, default=256, help="jobs of the array running at once")
    g.add_argument("--slurm-setup", action="append", default=[], help="shell line run in each job first (repeat)")
    g.add_argument(
        "--slurm-option", action="append", default=[], metavar="KEY=VALUE", help="extra #SBATCH option (repeat)"
    )


def _backend(args: argparse.Namespace) -> Any:
    from sb3_mqlc.experiments.backends import make_backend

    if args.backend == "local":
        return make_backend("local", workers=args.workers)
    options = {}
    for item in args.slurm_option:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--slurm-option must be KEY=VALUE, got {item!r}")
        options[key] = value
    return make_backend(
        "slurm",
        partition=args.slurm_partition,
        timeout_min=args.slurm_time,
        cpus_per_task=args.slurm_cpus,
        mem_gb=args.slurm_mem_gb,
        array_parallelism=args.slurm_array_parallelism,
        setup=args.slurm_setup,
        additional=options,
    )


def _common(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "scenario": args.scenario,
        "joint_steps": args.timesteps,
        "eval_episodes": args.eval_episodes,
        "n_envs": args.n_envs,
        "eval_points": args.eval_points,
        "curve_episodes": args.curve_episodes,
        "config": _config(args),
    }


def _config(args: argparse.Namespace) -> dict[str, Any]:
    """``--config`` with ``--preset`` in it (``ValueError`` if the two name different presets)."""
    config = json.loads(args.config) if args.config else {}
    if args.preset is not None:
        if config.get("preset", args.preset) != args.preset:
            raise ValueError(f"--preset {args.preset!r} contradicts --config's preset {config['preset']!r}")
        config["preset"] = args.preset
    return config


def _hyperparams_file(path: str | None) -> dict[str, dict[str, Any]]:
    data = load_hyperparams(path or None)
    if not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f"{path}: expected a mapping algo name -> mapping of keyword arguments")
    return data


def _seeds(args: argparse.Namespace) -> list[int]:
    return list(range(args.seed_start, args.seed_start + args.seeds))


def _run(runs: list, args: argparse.Namespace, title: str) -> None:
    from sb3_mqlc.experiments.runner import Experiment

    exp = Experiment(runs, Path(args.out), title=title, command=_command_line()).run(backend=_backend(args))
    print(exp.markdown())
    print(f"wrote {args.out}/table.md, stats.md, stats.json, episodes.csv, curves.csv, curves.png")
    if exp.failures:
        raise SystemExit(f"{len(exp.failures)} run(s) failed; see error.txt in their run folders")


# ---- compare (Table 5, Figure 5) ------------------------------------------------------------
def cmd_compare(args: argparse.Namespace) -> None:
    from sb3_mqlc.experiments.runner import comparison

    hp = _hyperparams_file(args.hyperparams)
    runs = comparison(args.algos, _seeds(args), hyperparams=[hp.get(a, {}) for a in args.algos], **_common(args))
    _run(runs, args, title=f"Comparison on `{args.scenario}` (Table 5)")


def add_compare_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("compare", help="train and evaluate several algorithms x seeds (Table 5, Figure 5)")
    p.add_argument("--algos", nargs="+", default=list(COMPARISON_ALGOS), choices=sorted(ALGOS))
    _add_budget_args(p)
    p.set_defaults(func=cmd_compare)
    return p


# ---- ablate (Table 8, Figure 8) -------------------------------------------------------------
def cmd_ablate(args: argparse.Namespace) -> None:
    from sb3_mqlc.experiments.runner import comparison

    hp = _hyperparams_file(args.hyperparams).get("mqlc", {})
    runs = comparison(args.algos, _seeds(args), hyperparams=[hp] * len(args.algos), **_common(args))
    _run(runs, args, title=f"Ablation on `{args.scenario}` (Table 8)")


def add_ablate_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("ablate", help="MQLC without each of its parts (Table 8, Figure 8)")
    p.add_argument("--algos", nargs="+", default=list(ABLATION_ALGOS), choices=sorted(ALGOS))
    _add_budget_args(p)
    p.set_defaults(func=cmd_ablate)
    return p


# ---- sweep (Tables 6, 7; Figure 6) ----------------------------------------------------------
def cmd_sweep(args: argparse.Namespace) -> None:
    from sb3_mqlc.experiments.runner import comparison

    base = _hyperparams_file(args.hyperparams).get(args.algo, {})
    values = [yaml.safe_load(v) for v in args.values]
    labels = [f"{args.param}={v}" for v in values]
    runs = comparison(
        [args.algo] * len(values),
        _seeds(args),
        labels=labels,
        hyperparams=[{**base, args.param: v} for v in values],
        **_common(args),
    )
    _run(runs, args, title=f"{args.algo}: sweep of {args.param} on `{args.scenario}` (Tables 6-7)")


def add_sweep_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("sweep", help="one hyperparameter over several values (Tables 6-7, Figure 6)")
    p.add_argument("--algo", default="mqlc", choices=sorted(ALGOS))
    p.add_argument("--param", required=True, help="keyword argument of the algorithm, e.g. reg_coef, urgency_threshold")
    p.add_argument("--values", nargs="+", required=True, help="values (parsed as YAML: 0.3, 2, true, ...)")
    _add_budget_args(p)
    p.set_defaults(func=cmd_sweep)
    return p


# ---- predictors (Table 9) -------------------------------------------------------------------
def cmd_predictors(args: argparse.Namespace) -> None:
    from sb3_mqlc.experiments.runner import comparison

    hp = _hyperparams_file(args.hyperparams).get(args.algo, {})
    labels = [f"{ALGOS[args.algo]().label} + {PREDICTOR_LABELS.get(p, p)}" for p in args.predictors]
    runs = comparison(
        [args.algo] * len(args.predictors),
        _seeds(args),
        labels=labels,
        hyperparams=[hp] * len(args.predictors),
        env_overrides=[{"intention": p} for p in args.predictors],
        **_common(args),
    )
    _run(runs, args, title=f"Intention predictor on `{args.scenario}` (Table 9)")


def add_predictors_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("predictors", help="MQLC with each intention predictor (Table 9)")
    p.add_argument("--algo", default="mqlc", choices=sorted(ALGOS))
    p.add_argument(
        "--predictors",
        nargs="+",
        default=["gcn_gru", "lstm"],
        help="env intention options: gcn_gru, lstm, constant_velocity, polynomial or a weights path",
    )
    _add_budget_args(p)
    p.set_defaults(func=cmd_predictors)
    return p


# ---- urgency (Figure 7) ---------------------------------------------------------------------
def collect_urgency(
    scenario: str = "normal",
    steps: int = 1000,
    seed: int = 0,
    config: dict | None = None,
    algo: str = "mqlc",
    hyperparams: dict | None = None,
):
    """Urgency of every agent at every decision of a ``steps``-joint-step training run of ``algo``."""
    import numpy as np
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    from sb3_mqlc.common.urgency import urgency
    from sb3_mqlc.envs import make_joint_vec_env
    from sb3_mqlc.experiments.algos import get_algo

    torch.set_num_threads(1)
    spec = get_algo(algo)
    venv = make_joint_vec_env(scenario, n_envs=1, seed=seed, config=spec.make_env_config(config))
    model = spec.build(venv, seed, dict(hyperparams or {}))
    values: list = []

    class Collect(BaseCallback):
        def _on_step(self) -> bool:  # _last_obs is still the observation the decision was made on
            values.append(np.asarray(urgency(np.asarray(self.model._last_obs), model.policy.urgency_config)))
            return True

    model.learn(
        total_timesteps=spec.timesteps(steps, int(venv.action_space.nvec.size)), callback=Collect(), progress_bar=True
    )
    return np.concatenate([v.ravel() for v in values]), model


def cmd_urgency(args: argparse.Namespace) -> None:
    import numpy as np

    from sb3_mqlc.experiments.plots import plot_urgency, urgency_fractions

    config = json.loads(args.config) if args.config else None
    values, model = collect_urgency(args.scenario, args.steps, args.seed, config, args.algo)
    out = Path(args.out)
    plot_urgency(
        values,
        out,
        threshold=model.urgency_threshold,
        title=f"urgency of every decision over {args.steps} training joint steps, `{args.scenario}`",
    )
    np.savetxt(out.with_suffix(".csv"), values, fmt="%.5f", header="urgency", comments="")
    fractions = urgency_fractions(values)
    print(f"{values.size} decisions; " + ", ".join(f"{k}: {v:.1%}" for k, v in fractions.items()))
    print(f"wrote {out} and {out.with_suffix('.csv')}")


def add_urgency_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("urgency", help="histogram and pie chart of decision urgency (Figure 7)")
    p.add_argument("--scenario", default="normal", choices=sorted(SCENARIOS))
    p.add_argument("--algo", default="mqlc", choices=sorted(ALGOS))
    p.add_argument("--steps", type=int, default=1000, help="training joint env steps to collect over")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--config", help="JSON of env config overrides")
    p.add_argument("--out", default="docs/figures/urgency.png", help="PNG path (a .csv of the values beside it)")
    p.set_defaults(func=cmd_urgency)
    return p


# ---- record (Figure 9) ----------------------------------------------------------------------
def cmd_record(args: argparse.Namespace) -> None:
    import gymnasium as gym

    from sb3_mqlc.baselines.random_agent import RandomAgent
    from sb3_mqlc.envs import register_envs
    from sb3_mqlc.experiments.algos import get_algo
    from sb3_mqlc.experiments.record import record_episode, save_gif, save_strip

    register_envs()
    spec = get_algo(args.algo)
    config = spec.make_env_config(json.loads(args.config) if args.config else None)
    threshold, urgency_config = args.threshold, None
    if args.algo == "random" or args.model is None:
        if args.algo != "random":
            raise SystemExit(f"--model is required to record {args.algo!r}")
        env = gym.make("MultiAgentHighway-v0", scenario=args.scenario, config=config)
        policy = RandomAgent.from_env(env, seed=args.seed)
        env.close()
    else:
        from sb3_mqlc.envs import make_joint_vec_env

        venv = make_joint_vec_env(args.scenario, n_envs=1, seed=0, config=config)
        policy = spec.model_class.load(args.model, env=venv, device="cpu")
        if hasattr(policy, "urgency_threshold"):
            threshold = policy.urgency_threshold if threshold is None else threshold
            urgency_config = getattr(policy.policy, "urgency_config", None)
    threshold = 1.0 if threshold is None else threshold
    frames, info = record_episode(policy, args.scenario, args.seed, config, threshold, urgency_config)
    out = save_gif(frames, args.out, fps=args.fps)
    strip = save_strip(frames, Path(args.out).with_suffix(".png"), end=args.strip_end)
    print(f"episode of {info['length']} steps (crashed: {info['crashed']}) -> {out} and {strip}")


def add_record_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("record", help="render an episode with agent ids and priorities (Figure 9)")
    p.add_argument("--algo", default="mqlc", choices=sorted(ALGOS))
    p.add_argument("--model", help="saved model.zip (not needed for --algo random)")
    p.add_argument("--scenario", default="normal", choices=sorted(SCENARIOS))
    p.add_argument("--seed", type=int, default=1_000_000, help="episode seed (default: the first evaluation seed)")
    p.add_argument("--config", help="JSON of env config overrides")
    p.add_argument("--threshold", type=float, help="urgency threshold (default: the model's, else 1)")
    p.add_argument("--fps", type=float, default=2.0)
    p.add_argument("--strip-end", type=int, help="last frame of the 3-frame PNG strip (default: the last)")
    p.add_argument("--out", default="docs/figures/episode.gif", help=".gif (Pillow) or .mp4 (needs imageio-ffmpeg)")
    p.set_defaults(func=cmd_record)
    return p


# ---- table (Table 5 across scenarios) -------------------------------------------------------
def cmd_table(args: argparse.Namespace) -> None:
    from sb3_mqlc.experiments.runner import combined_table

    text = combined_table(args.dirs)
    if args.out:
        Path(args.out).write_text(text)
    print(text)


def add_table_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("table", help="Table 5 side by side from several compare folders (one per scenario)")
    p.add_argument("dirs", nargs="+", help="experiment folders written by compare")
    p.add_argument("--out", help="write the Markdown table here too")
    p.set_defaults(func=cmd_table)
    return p


def add_experiment_parsers(subparsers: Any) -> None:
    """Add compare, ablate, sweep, predictors, urgency, record and table to ``sb3-mqlc``."""
    for add in (
        add_compare_parser,
        add_ablate_parser,
        add_sweep_parser,
        add_predictors_parser,
        add_urgency_parser,
        add_record_parser,
        add_table_parser,
    ):
        add(subparsers)
