"""The one vocabulary of ``sb3-mqlc``: options every command shares, and argument checkers.

Every subcommand spells a meaning the same way, defined once here:

==================== ================================================ ==========================
option               meaning                                          deprecated spellings
==================== ================================================ ==========================
``--scenario``       ``sparse``, ``normal`` or ``dense`` (the env's)
``--config``         JSON object of env config overrides
``--seed``           the (first) seed of the command                  ``--seed-start``
``--timesteps``      training budget in joint env steps               ``--joint-steps``, ``--steps``
``--eval-episodes``  evaluation episodes                              ``--episodes``, ``--n-eval-episodes``
``--out``            the output file or folder
==================== ================================================ ==========================

A deprecated spelling still works for one release and prints ``sb3-mqlc: warning: ...`` on
stderr. The ``type=`` checkers turn a bad value into argparse's own error (``sb3-mqlc: error:
argument --timesteps: must be >= 1, got -5``, exit status 2, no traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sb3_mqlc.envs.scenarios import SCENARIOS
from sb3_mqlc.experiments.protocol import EVAL_SEED_OFFSET, MAX_RUN_SEED, RUN_SEED_STRIDE

REQUIRED = object()
"""``out=REQUIRED``: the option must be given."""


# --- argument checkers (argparse ``type=``) ---------------------------------------------------
def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1 (budgets, episode and seed counts, workers)."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def training_seed(text: str) -> int:
    """A training seed, in ``[0, 1_000_000)`` (disjoint from the evaluation seeds)."""
    value = _integer(text)
    if not 0 <= value < EVAL_SEED_OFFSET:
        raise argparse.ArgumentTypeError(
            f"training seeds must lie in [0, {EVAL_SEED_OFFSET}) to stay disjoint from evaluation seeds, got {value}"
        )
    return value


def run_seed(text: str) -> int:
    """A run's training seed, in ``[0, 999]``: its envs are seeded ``1000 * seed + k``
    (:func:`~sb3_mqlc.experiments.protocol.check_run_seed`), below the evaluation seeds."""
    value = _integer(text)
    if not 0 <= value <= MAX_RUN_SEED:
        raise argparse.ArgumentTypeError(
            f"a run's training seed must lie in [0, {MAX_RUN_SEED}] (its envs are seeded {RUN_SEED_STRIDE} * seed + k, "
            f"below the evaluation seeds {EVAL_SEED_OFFSET}+), got {value}"
        )
    return value


def _number(text: str, ok: Callable[[float], bool], allowed: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not ok(value):  # nan fails every comparison
        raise argparse.ArgumentTypeError(f"must be {allowed}, got {text}")
    return value


def finite_float(text: str) -> float:
    """A finite float."""
    return _number(text, math.isfinite, "a finite number")


def positive_float(text: str) -> float:
    """A finite float > 0."""
    return _number(text, lambda v: math.isfinite(v) and v > 0, "a finite number > 0")


def non_negative_float(text: str) -> float:
    """A finite float >= 0."""
    return _number(text, lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0")


def fraction(text: str) -> float:
    """A float in [0, 1]."""
    return _number(text, lambda v: 0.0 <= v <= 1.0, "a number in [0, 1]")


def json_object(text: str) -> dict[str, Any]:
    """A JSON object, e.g. ``'{"duration": 10}'``."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"expected a JSON object such as '{{\"duration\": 10}}': {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object such as '{{\"duration\": 10}}', got {text!r}")
    return value


def existing_file(text: str) -> str:
    """A path to an existing file."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text!r}")
    return text


def torch_device(text: str) -> str:
    """A torch device this machine has: ``cpu``, or ``cuda`` / ``cuda:K`` / ``mps`` where available."""
    import torch

    try:
        device = torch.device(text)
    except (RuntimeError, ValueError):
        raise argparse.ArgumentTypeError(f"not a torch device: {text!r} (e.g. cpu, cuda, cuda:0)") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise argparse.ArgumentTypeError(
            f"{text!r}: this torch has no CUDA device (torch {torch.__version__}); use cpu"
        )
    if device.type == "mps" and not torch.backends.mps.is_available():
        raise argparse.ArgumentTypeError(f"{text!r}: no MPS device here; use cpu")
    return text


def existing_experiment(text: str) -> str:
    """An experiment folder written by ``compare`` / ``ablate`` / ``sweep`` (it holds ``runs/``)."""
    if not Path(text, "runs").is_dir():
        what = "no such folder" if not Path(text).is_dir() else "not an experiment folder (no runs/ inside)"
        raise argparse.ArgumentTypeError(f"{what}: {text!r}")
    return text


def model_file(text: str) -> str:
    """A saved model: an existing ``PATH`` or ``PATH.zip`` (SB3's ``load`` adds ``.zip``)."""
    if Path(text).is_file() or Path(f"{text}.zip").is_file():
        return text
    raise argparse.ArgumentTypeError(f"no such model file: {text!r}")


def add_checkpoint_option(parser: argparse.ArgumentParser) -> None:
    """``--checkpoint-every N`` (joint env steps) of the training commands
    (:mod:`sb3_mqlc.common.checkpoint`)."""
    parser.add_argument(
        "--checkpoint-every",
        type=positive_int,
        default=None,
        help="save a checkpoint every N joint env steps (last 2 kept); the same command run again resumes from it",
    )


# --- deprecated spellings ---------------------------------------------------------------------
class DeprecatedAlias(argparse.Action):
    """An old spelling of an option: stores into the same ``dest`` and warns on stderr."""

    def __init__(self, option_strings: Sequence[str], dest: str, canonical: str = "", **kwargs: Any) -> None:
        self.canonical = canonical
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        print(
            f"sb3-mqlc: warning: {option_string} is deprecated and will be removed in the next release; "
            f"use {self.canonical}",
            file=sys.stderr,
        )
        setattr(namespace, self.dest, values)


def add_option(
    parser: argparse.ArgumentParser,
    name: str,
    *,
    deprecated: Sequence[str] = (),
    type: Callable[[str], Any] | None = None,  # noqa: A002  (argparse's name)
    **kwargs: Any,
) -> None:
    """``parser.add_argument(name, ...)`` plus its hidden deprecated spellings.

    :param parser: the subcommand's parser
    :param name: the canonical spelling, e.g. ``"--timesteps"``
    :param deprecated: old spellings, accepted with a warning on stderr
    :param type: argparse ``type=`` checker, applied to every spelling
    :param kwargs: the rest of ``add_argument``'s arguments (``default``, ``help``, ...)
    """
    if type is not None:
        kwargs["type"] = type
    action = parser.add_argument(name, **kwargs)
    alias_kwargs = {key: kwargs[key] for key in ("type", "choices", "nargs") if key in kwargs}
    for old in deprecated:
        parser.add_argument(
            old,
            dest=action.dest,
            action=DeprecatedAlias,
            canonical=name,
            default=argparse.SUPPRESS,
            help=argparse.SUPPRESS,
            **alias_kwargs,
        )


def add_common_options(
    parser: argparse.ArgumentParser,
    *,
    scenario: str | None = "normal",
    config: bool = True,
    seed: int | None = 0,
    seed_type: Callable[[str], int] = training_seed,
    seed_help: str = "training seed",
    timesteps: int | None = None,
    timesteps_help: str = "training budget, in joint env steps",
    eval_episodes: int | None = None,
    eval_episodes_help: str = "evaluation episodes (seeds 1 000 000, 1 000 001, ...)",
    out: Any = REQUIRED,
    out_help: str = "output folder",
    deprecated: dict[str, Sequence[str]] | None = None,
) -> None:
    """Add the shared options a command takes (``None``/``False``: that option is not taken).

    :param parser: the subcommand's parser
    :param scenario: default of ``--scenario``
    :param config: whether ``--config`` (JSON env overrides) is taken
    :param seed: default of ``--seed``
    :param seed_type: its checker (:func:`training_seed` or :func:`non_negative_int`)
    :param seed_help: its help
    :param timesteps: default of ``--timesteps`` (the budget in joint env steps)
    :param timesteps_help: its help
    :param eval_episodes: default of ``--eval-episodes``
    :param eval_episodes_help: its help
    :param out: default of ``--out`` (:data:`REQUIRED`: required)
    :param out_help: its help
    :param deprecated: old spellings of these options this command accepted, e.g.
        ``{"--timesteps": ["--joint-steps"]}``
    """
    old = deprecated or {}
    if scenario is not None:
        add_option(parser, "--scenario", default=scenario, choices=sorted(SCENARIOS), help="traffic scenario")
    if config:
        add_option(
            parser,
            "--config",
            type=json_object,
            default=None,
            help="JSON of env config overrides, e.g. '{\"duration\": 10}'",
        )
    if seed is not None:
        add_option(parser, "--seed", type=seed_type, default=seed, help=seed_help, deprecated=old.get("--seed", ()))
    if timesteps is not None:
        add_option(
            parser,
            "--timesteps",
            type=positive_int,
            default=timesteps,
            help=timesteps_help,
            deprecated=old.get("--timesteps", ()),
        )
    if eval_episodes is not None:
        add_option(
            parser,
            "--eval-episodes",
            type=positive_int,
            default=eval_episodes,
            help=eval_episodes_help,
            deprecated=old.get("--eval-episodes", ()),
        )
    if out is REQUIRED:
        add_option(parser, "--out", required=True, help=out_help)
    elif out is not False:
        add_option(parser, "--out", default=out, help=out_help)
