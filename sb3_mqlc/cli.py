"""``sb3-mqlc``: train, evaluate and compare on MultiAgentHighway-v0.

sb3-mqlc train --algo dqn --scenario normal --timesteps 2000 --seed 0 --out runs/dqn
sb3-mqlc evaluate --algo dqn --model runs/dqn/model.zip --scenario normal --eval-episodes 20
sb3-mqlc evaluate --algo random --scenario normal --eval-episodes 20

Every subcommand speaks the options of :mod:`sb3_mqlc.cli_options`. A bad argument, or a value
the package refuses (``ValueError`` / ``TypeError`` / a missing file), ends with
``sb3-mqlc: error: ...`` and exit status 2, without a traceback (set ``SB3_MQLC_TRACEBACK=1``
to see one).
"""

from __future__ import annotations

import argparse
import os
import shutil
import time
from pathlib import Path

import gymnasium as gym

from sb3_mqlc.cli_options import (
    add_checkpoint_option,
    add_common_options,
    add_option,
    model_file,
    non_negative_int,
    positive_int,
)
from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR, learn_with_checkpoints, resume_latest
from sb3_mqlc.common.joint_off_policy import JointOffPolicyAlgorithm
from sb3_mqlc.common.threads import ENV_VARIABLE, set_threads
from sb3_mqlc.envs import make_joint_vec_env, register_envs
from sb3_mqlc.experiments.algos import ALGOS, algo_of_model, get_algo, hyperparams_for, load_hyperparams
from sb3_mqlc.experiments.metrics import evaluate, format_summary, random_policy, summarize
from sb3_mqlc.experiments.protocol import eval_seeds
from sb3_mqlc.intent.cli import add_predictor_parser


def cmd_train(args: argparse.Namespace) -> None:
    spec = get_algo(args.algo)
    if not spec.trainable:
        raise ValueError(f"{args.algo!r} has nothing to train; evaluate it directly")
    if (Path(args.out) / "model.zip").exists() and not args.force:  # before any work
        raise ValueError(f"{Path(args.out) / 'model.zip'} exists; pass --force to overwrite it, or another --out")
    config = spec.make_env_config(args.config)
    venv = make_joint_vec_env(args.scenario, n_envs=args.n_envs, seed=args.seed, config=config)
    hyperparams = hyperparams_for(load_hyperparams(args.hyperparams), args.algo, args.hyperparams)
    model = spec.build(venv, args.seed, hyperparams)
    start = time.time()
    n_agents = venv.action_space.nvec.size
    out = Path(args.out)
    checkpoints = out / CHECKPOINT_DIR
    settings = {k: getattr(args, k) for k in ("algo", "scenario", "seed", "n_envs", "config", "timesteps")}
    settings["hyperparams"] = hyperparams
    resumed = resume_latest(model, checkpoints, settings) if args.checkpoint_every else None
    if resumed is not None:
        print(f"resuming from {resumed.path} ({resumed.num_timesteps} timesteps done)")
    learn_with_checkpoints(
        model,
        spec.timesteps(args.timesteps, n_agents),
        checkpoints,
        spec.timesteps(args.checkpoint_every, n_agents) if args.checkpoint_every else None,
        resumed=resumed,
        settings=settings,
        progress_bar=args.progress_bar,
    )
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    shutil.rmtree(checkpoints, ignore_errors=True)  # the run is complete: a rerun trains anew
    print(f"trained {args.algo} for {args.timesteps} joint env steps in {time.time() - start:.0f} s -> {out}")


def cmd_evaluate(args: argparse.Namespace) -> None:
    if args.model is None and args.algo not in (None, "random"):
        raise ValueError(f"--model is required to evaluate {args.algo!r}")
    algo = "random" if args.model is None else algo_of_model(args.model, args.algo)  # the zip names its class
    spec = get_algo(algo)
    config = spec.make_env_config(args.config)
    env = gym.make("MultiAgentHighway-v0", scenario=args.scenario, config=config)
    if not spec.trainable:
        policy = random_policy(env, seed=args.seed)
    else:
        joint = issubclass(spec.model_class, JointOffPolicyAlgorithm)  # its load names both agent counts
        venv = make_joint_vec_env(args.scenario, config=config) if joint else None
        policy = spec.model_class.load(args.model, env=venv, device="cpu")
    print(format_summary(algo, summarize(evaluate(policy, env, eval_seeds(args.eval_episodes)))))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-mqlc", description=(__doc__ or "").splitlines()[0])
    version = (Path(__file__).parent / "version.txt").read_text().strip()
    parser.add_argument("--version", action="version", version=f"sb3-mqlc {version}")
    sub = parser.add_subparsers(dest="command", required=True)

    train = sub.add_parser("train", help="train one algorithm and save it")
    train.add_argument("--algo", default="dqn", choices=sorted(ALGOS), help="the row to train (docs/experiments.md)")
    add_common_options(
        train, timesteps=2000, out_help="output folder (model.zip)", deprecated={"--timesteps": ["--joint-steps"]}
    )
    add_option(train, "--n-envs", type=positive_int, default=1, help="parallel joint envs (DummyVecEnv)")
    train.add_argument("--hyperparams", help="YAML file of algorithm keyword arguments")
    train.add_argument("--progress-bar", action="store_true", help="show SB3's progress bar")
    add_checkpoint_option(train)
    train.add_argument("--force", action="store_true", help="overwrite an existing OUT/model.zip")
    train.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="evaluate a saved model (or a random policy) on fixed seeds")
    ev.add_argument(
        "--algo",
        default=None,
        choices=sorted(ALGOS),
        help="the row the model belongs to (default: read from the model file; random without --model)",
    )
    add_option(ev, "--model", type=model_file, help="path of a saved model.zip")
    add_common_options(
        ev,
        seed_type=non_negative_int,
        seed_help="seed of the random policy (--algo random)",
        eval_episodes=20,
        out=False,
        deprecated={"--eval-episodes": ["--episodes"]},
    )
    ev.set_defaults(func=cmd_evaluate)

    add_predictor_parser(sub)  # sb3-mqlc predictor collect | train | evaluate (sb3_mqlc.intent.cli)
    from sb3_mqlc.experiments.commands import add_experiment_parsers  # compare ablate sweep predictors urgency record

    add_experiment_parsers(sub)
    from sb3_mqlc.tuning.cli import add_tune_parser  # sb3-mqlc tune (Optuna)

    add_tune_parser(sub)
    threads_help = (
        "torch CPU threads (default 1, or $SB3_MQLC_THREADS; compare / tune runs pass it to their workers; "
        "a seed repeats its numbers only at the same thread count)"
    )
    parser.add_argument("--threads", type=positive_int, default=None, help=threads_help)
    for leaf in _leaf_parsers(parser):  # also after the command: sb3-mqlc train --threads 2 ...
        leaf.add_argument("--threads", type=positive_int, default=argparse.SUPPRESS, help=threads_help)
    for each in [parser, *_all_parsers(parser)]:  # every --help shows the defaults
        each.formatter_class = argparse.ArgumentDefaultsHelpFormatter
    return parser


def _all_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                found += [sub, *_all_parsers(sub)]
    return found


def _leaf_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """The parsers of :func:`_all_parsers` that have no subcommands of their own."""
    return [p for p in _all_parsers(parser) if not any(isinstance(a, argparse._SubParsersAction) for a in p._actions)]


def main(argv: list[str] | None = None) -> None:
    """Parse ``argv`` (default ``sys.argv[1:]``) and run the subcommand."""
    register_envs()
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.threads is not None:
        os.environ[ENV_VARIABLE] = str(args.threads)  # for the runs' worker processes too
        set_threads(args.threads)
    try:
        args.func(args)
    except (ValueError, TypeError, FileNotFoundError) as exc:
        if os.environ.get("SB3_MQLC_TRACEBACK"):
            raise
        parser.exit(2, f"{parser.prog}: error: {exc}\n")


if __name__ == "__main__":
    main()
