"""``sb3-mqlc predictor collect | train | evaluate``.

:func:`add_predictor_parser` adds the subparsers to ``sb3-mqlc``; the parsed namespace carries its
handler in ``args.func`` (:func:`run_predictor_command`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from sb3_mqlc.cli.options import (
    add_common_options,
    existing_file,
    fraction,
    non_negative_float,
    non_negative_int,
    positive_float,
    positive_int,
    torch_device,
)


def _name_path(text: str) -> tuple[str, str]:
    """``NAME=PATH`` of a learned predictor's weights."""
    name, sep, path = text.partition("=")
    if not (sep and name and path):
        raise argparse.ArgumentTypeError(f"expected NAME=PATH, got {text!r}")
    return name, path


def add_predictor_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``predictor`` with its ``collect``, ``train`` and ``evaluate`` subcommands."""
    parser = subparsers.add_parser(
        "predictor",
        help="trajectory predictors for the intention features",
        description="Collect trajectory data, train and evaluate predictors.",
    )
    sub = parser.add_subparsers(dest="predictor_command", required=True)

    collect = sub.add_parser("collect", help="record trajectories from MultiAgentHighway-v0")
    add_common_options(
        collect,
        seed_type=non_negative_int,
        seed_help="episode i uses reset(seed=seed + i)",
        out_help="output .npz",
    )
    collect.add_argument("--episodes", type=positive_int, default=20, help="episodes to record (not an evaluation)")
    collect.add_argument(
        "--policy",
        default="random_idle",
        choices=["random_idle", "random"],
        help="AV driving policy: IDLE with prob --idle-prob, else uniform available action",
    )
    collect.add_argument("--idle-prob", type=fraction, default=0.5, help="probability of IDLE in the driving policy")
    collect.add_argument("--no-progress", action="store_true", help="no progress bar")

    train = sub.add_parser("train", help="train a learned predictor with MSE")
    train.add_argument("--kind", default="gcn_gru", choices=["gcn_gru", "lstm"], help="predictor architecture")
    train.add_argument(
        "--data", nargs="+", type=existing_file, required=True, help="training .npz files (collect's output)"
    )
    add_common_options(
        train, scenario=None, config=False, seed_type=non_negative_int, seed_help="seed", out_help="output weights .pt"
    )
    train.add_argument("--epochs", type=positive_int, default=100, help="passes over the training set")
    train.add_argument("--batch-size", type=positive_int, default=64, help="samples per gradient step")
    train.add_argument("--lr", type=positive_float, default=1e-3, help="Adam learning rate")
    train.add_argument("--weight-decay", type=non_negative_float, default=0.0, help="Adam weight decay")
    train.add_argument("--val-fraction", type=fraction, default=0.15, help="share of episodes held out")
    train.add_argument("--patience", type=positive_int, default=10, help="early stopping: epochs without improvement")
    train.add_argument("--hidden", type=positive_int, default=256, help="hidden width (the paper's 256)")
    train.add_argument("--readout", default="flatten", choices=["flatten", "mean"], help="gcn_gru only")
    train.add_argument("--no-skip", action="store_true", help="gcn_gru only: no skip of the node features")
    train.add_argument("--no-residual", action="store_true", help="predict positions, not a CV correction")
    train.add_argument(
        "--inputs",
        default="position_velocity",
        choices=["position_velocity", "position"],
        help="node features per frame (see GCNGRUPredictor)",
    )
    train.add_argument("--device", type=torch_device, default="cpu", help="torch device (cpu, cuda, ...)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")

    evaluate = sub.add_parser("evaluate", help="ADE/FDE of every predictor on held-out data")
    evaluate.add_argument(
        "--data", nargs="+", type=existing_file, required=True, help="test .npz files (one table row group each)"
    )
    evaluate.add_argument(
        "--weights",
        nargs="*",
        type=_name_path,
        default=None,
        help="NAME=PATH of learned predictors (default: the shipped gcn_gru and lstm)",
    )
    evaluate.add_argument("--markdown", default=None, help="also write the table to this Markdown file")
    evaluate.add_argument("--json", default=None, help="also write the metrics as JSON")

    parser.set_defaults(func=run_predictor_command)
    return parser


def run_predictor_command(args: argparse.Namespace) -> int:
    """Handler of ``sb3-mqlc predictor ...``; returns the exit status."""
    if args.predictor_command == "collect":
        from sb3_mqlc.envs.trajectories import collect

        data = collect(
            args.scenario,
            args.episodes,
            args.seed,
            args.policy,
            args.idle_prob,
            config=args.config,
            progress=not args.no_progress,
        )
        path = data.save(args.out)
        print(f"wrote {len(data)} samples ({data.meta['env_steps']} env steps, {args.episodes} episodes) to {path}")
        return 0
    if args.predictor_command == "train":
        from sb3_mqlc.intent.data import TrajectoryDataset
        from sb3_mqlc.intent.training import TrainConfig, train_predictor
        from sb3_mqlc.intent.weights import save_predictor

        data = TrajectoryDataset.concatenate([TrajectoryDataset.load(p) for p in args.data])
        kwargs = {"hidden": args.hidden, "residual": not args.no_residual, "inputs": args.inputs}
        if args.kind == "gcn_gru":
            kwargs["readout"], kwargs["skip"] = args.readout, not args.no_skip
        config = TrainConfig(
            epochs=args.epochs,
            batch_size=args.batch_size,
            lr=args.lr,
            weight_decay=args.weight_decay,
            val_fraction=args.val_fraction,
            patience=args.patience,
            seed=args.seed,
            device=args.device,
            progress=not args.no_progress,
            threads=getattr(args, "threads", None),
        )
        predictor, report = train_predictor(args.kind, data, config, **kwargs)
        meta = {
            "data": [str(p) for p in args.data],
            "samples": len(data),
            "train": report,
            "command": "sb3-mqlc " + " ".join(sys.argv[1:]) if sys.argv else "",
        }
        path = save_predictor(predictor, args.out, meta)
        print(f"best val MSE {report['best_val_mse']:.4f} m^2 at epoch {report['best_epoch']}; wrote {path}")
        return 0
    if args.predictor_command == "evaluate":
        from sb3_mqlc.intent.evaluation import default_predictors, evaluate_all, markdown_table

        predictors = default_predictors(None if args.weights is None else dict(args.weights))
        results = evaluate_all(predictors, args.data)
        table = markdown_table(results)
        print(table)
        if args.markdown:
            Path(args.markdown).write_text(table + "\n")
        if args.json:
            Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        return 0
    raise SystemExit(f"unknown predictor command {args.predictor_command!r}")
