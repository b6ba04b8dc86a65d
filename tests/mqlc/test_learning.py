"""Learning check (slow, excluded from CI): MQLC clearly beats a random policy on ``sparse``.

Run: ``pytest -m slow tests/mqlc/test_learning.py -s`` (about 15-25 minutes on 2 busy cores).
Measured figures are in docs/mqlc.md.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

from sb3_mqlc import MQLC

BUDGET = 5_000
"""Joint env steps of training."""
SEED = 0
SETTINGS = {"train_freq": 1}
"""Table 3 defaults, but one gradient step per joint step instead of one per 4 (MQLC's default)."""
EVAL_SEEDS = range(10_000, 10_020)
"""20 evaluation episodes, seeds disjoint from training."""


def episode_reward(env: gym.Env, act, seed: int) -> tuple[float, int]:
    obs, _ = env.reset(seed=seed)
    total, length, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(act(obs))
        total, length, done = total + reward, length + 1, terminated or truncated
    return total, length


@pytest.mark.slow
@pytest.mark.timeout(3600)
def test_mqlc_beats_random_on_sparse():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse")
    start = time.time()
    model = MQLC("MultiAgentHighway", env, seed=SEED, verbose=1, **SETTINGS)
    model.learn(BUDGET)
    train_s = time.time() - start
    eval_env = gym.make("MultiAgentHighway-v0", scenario="sparse")
    rng = np.random.default_rng(SEED)
    policies = {
        "mqlc": lambda obs: model.predict(obs, deterministic=True)[0],
        "random": lambda obs: rng.integers(0, 5, size=2),
    }
    results = {name: np.array([episode_reward(eval_env, act, s) for s in EVAL_SEEDS]) for name, act in policies.items()}
    for name, res in results.items():
        print(f"{name}: Reward {res[:, 0].mean():.2f} ± {res[:, 0].std():.2f}, Length {res[:, 1].mean():.2f}")
    print(f"training {BUDGET} joint steps took {train_s:.0f} s")
    mqlc, random = results["mqlc"][:, 0], results["random"][:, 0]
    assert mqlc.mean() > 1.25 * random.mean(), (mqlc.mean(), random.mean())
