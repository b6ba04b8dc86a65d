"""The paper's metrics against a hand-computed scripted episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sb3_mqlc.experiments.metrics import EpisodeMetrics, evaluate, run_episode, summarize
from sb3_mqlc.experiments.protocol import EVAL_SEED_OFFSET, check_training_seed, eval_seeds
from tests.helpers import TINY


def test_metrics_equal_a_hand_computed_scripted_episode():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    actions = [np.array([3, 1]), np.array([1, 4]), np.array([0, 2])] * 3
    obs, _ = env.reset(seed=11)
    length, speeds, reward = 0, [], 0.0
    for action in actions:
        obs, r, terminated, truncated, info = env.step(action)
        length += 1
        speeds.append(info["speeds"].mean())
        reward += info["agent_rewards"].sum()
        if terminated or truncated:
            break
    script = iter(actions)
    metrics = run_episode(env, lambda obs: next(script), seed=11)
    assert metrics.length == length
    assert metrics.speed == pytest.approx(np.mean(speeds))
    assert metrics.reward == pytest.approx(reward)


def test_evaluate_counts_every_episode_and_summarize():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    episodes = evaluate(lambda obs: np.array([1, 1]), env, seeds=[1, 2, 3])
    assert [e.seed for e in episodes] == [1, 2, 3]
    summary = summarize(episodes)
    assert summary["episodes"] == 3
    assert summary["length_mean"] == pytest.approx(np.mean([e.length for e in episodes]))


def test_summarize_by_hand():
    eps = [EpisodeMetrics(0, 40, 25.0, 60.0, False), EpisodeMetrics(1, 10, 21.0, 12.0, True)]
    s = summarize(eps)
    assert s["length_mean"] == 25 and s["length_std"] == 15
    assert s["speed_mean"] == 23 and s["reward_mean"] == 36 and s["crash_rate"] == 0.5


def test_eval_seeds_are_disjoint_from_training_seeds():
    assert eval_seeds(3) == [EVAL_SEED_OFFSET, EVAL_SEED_OFFSET + 1, EVAL_SEED_OFFSET + 2]
    with pytest.raises(ValueError, match="training seeds"):
        check_training_seed(EVAL_SEED_OFFSET)
