"""Seeds of the evaluation protocol: evaluation seeds never overlap training seeds."""

from __future__ import annotations

EVAL_SEED_OFFSET = 1_000_000
"""Evaluation episodes use seeds from here on; training seeds are small integers below it."""

CURVE_SEED_OFFSET = EVAL_SEED_OFFSET + 500_000
"""Seeds of the periodic (training-curve) evaluations: disjoint from training and final seeds."""


def eval_seeds(n_episodes: int, offset: int = EVAL_SEED_OFFSET) -> list[int]:
    """The fixed seeds of ``n_episodes`` evaluation episodes."""
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    return list(range(offset, offset + n_episodes))


def check_training_seed(seed: int) -> int:
    """``seed`` if it is a valid training seed (in [0, EVAL_SEED_OFFSET)), else ``ValueError``."""
    if not 0 <= int(seed) < EVAL_SEED_OFFSET:
        raise ValueError(
            f"training seeds must lie in [0, {EVAL_SEED_OFFSET}) to stay disjoint from evaluation seeds, got {seed}"
        )
    return int(seed)
