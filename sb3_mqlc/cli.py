"""``sb3-mqlc``: train, evaluate and compare on MultiAgentHighway-v0.

sb3-mqlc train --algo dqn --scenario normal --joint-steps 2000 --seed 0 --out runs/dqn
sb3-mqlc evaluate --algo dqn --model runs/dqn/model.zip --scenario normal --episodes 20
sb3-mqlc evaluate --algo random --scenario normal --episodes 20
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import gymnasium as gym

from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR, add_checkpoint_argument, learn_with_checkpoints, resume_latest
from sb3_mqlc.envs import SCENARIOS, make_joint_vec_env, register_envs
from sb3_mqlc.experiments.algos import ALGOS, get_algo, load_hyperparams
from sb3_mqlc.experiments.metrics import evaluate, format_summary, random_policy, summarize
from sb3_mqlc.experiments.protocol import check_training_seed, eval_seeds
from sb3_mqlc.intent.cli import add_predictor_parser


def cmd_train(args: argparse.Namespace) -> None:
    spec = get_algo(args.algo)
    seed = check_training_seed(args.seed)
    if not spec.trainable:
        raise ValueError(f"{args.algo!r} has nothing to train; evaluate it directly")
    config = spec.make_env_config(json.loads(args.config) if args.config else None)
    venv = make_joint_vec_env(args.scenario, n_envs=args.n_envs, seed=seed, config=config)
    hyperparams = load_hyperparams(args.hyperparams)
    model = spec.build(venv, seed, hyperparams)
    start = time.time()
    n_agents = venv.action_space.nvec.size
    out = Path(args.out)
    checkpoints = out / CHECKPOINT_DIR
    settings = {k: getattr(args, k) for k in ("algo", "scenario", "seed", "n_envs", "config", "joint_steps")}
    settings["hyperparams"] = hyperparams
    resumed = resume_latest(model, checkpoints, settings) if args.checkpoint_every else None
    if resumed is not None:
        print(f"resuming from {resumed.path} ({resumed.num_timesteps} timesteps done)")
    learn_with_checkpoints(
        model,
        spec.timesteps(args.joint_steps, n_agents),
        checkpoints,
        spec.timesteps(args.checkpoint_every, n_agents) if args.checkpoint_every else None,
        resumed=resumed,
        settings=settings,
        progress_bar=args.progress_bar,
    )
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    shutil.rmtree(checkpoints, ignore_errors=True)  # the run is complete: a rerun trains anew
    print(f"trained {args.algo} for {args.joint_steps} joint env steps in {time.time() - start:.0f} s -> {out}")


def cmd_evaluate(args: argparse.Namespace) -> None:
    spec = get_algo(args.algo)
    config = spec.make_env_config(json.loads(args.config) if args.config else None)
    env = gym.make("MultiAgentHighway-v0", scenario=args.scenario, config=config)
    if not spec.trainable:
        policy = random_policy(env, seed=args.seed)
    else:
        if args.model is None:
            raise ValueError(f"--model is required to evaluate {args.algo!r}")
        policy = spec.model_class.load(args.model, device="cpu")
    print(format_summary(args.algo, summarize(evaluate(policy, env, eval_seeds(args.episodes)))))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-mqlc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    train = sub.add_parser("train", help="train one algorithm and save it")
    train.add_argument("--algo", default="dqn", choices=sorted(ALGOS))
    train.add_argument("--out", required=True, help="output folder (model.zip)")
    train.add_argument("--joint-steps", type=int, default=2000, help="budget in joint env steps")
    train.add_argument("--n-envs", type=int, default=1)
    train.add_argument("--hyperparams", help="YAML file of algorithm keyword arguments")
    train.add_argument("--progress-bar", action="store_true")
    add_checkpoint_argument(train)
    train.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="evaluate a saved model (or a random policy) on fixed seeds")
    ev.add_argument("--algo", default="dqn", choices=sorted(ALGOS))
    ev.add_argument("--model", help="path of a saved model.zip")
    ev.add_argument("--episodes", type=int, default=20)
    ev.set_defaults(func=cmd_evaluate)

    for p in (train, ev):
        p.add_argument("--scenario", default="normal", choices=sorted(SCENARIOS))
        p.add_argument("--config", help="JSON of env config overrides, e.g. '{\"duration\": 10}'")
        p.add_argument("--seed", type=int, default=0)

    add_predictor_parser(sub)  # sb3-mqlc predictor collect | train | evaluate (sb3_mqlc.intent.cli)
    from sb3_mqlc.experiments.commands import add_experiment_parsers  # compare ablate sweep predictors urgency record

    add_experiment_parsers(sub)
    from sb3_mqlc.tuning.cli import add_tune_parser  # sb3-mqlc tune (Optuna)

    add_tune_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> None:
    register_envs()
    args = build_parser().parse_args(argv)
    args.func(args)


if __name__ == "__main__":
    main()
