"""Discounted returns of a policy (sb3_mqlc.experiments.discount), against hand-computed values and
against the evaluation metric they must agree with at gamma = 1."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mqlc.baselines.constant_agent import ConstantAgent
from sb3_mqlc.experiments.discount import agent_rewards_trace, discounted_returns, policy_values
from sb3_mqlc.experiments.metrics import as_policy, run_episode
from tests.helpers import make_tiny_env


def test_discounted_returns_by_hand() -> None:
    # G_2 = 3, G_1 = 2 + 0.5 * 3 = 3.5, G_0 = 1 + 0.5 * 3.5 = 2.75
    np.testing.assert_allclose(discounted_returns(np.array([1.0, 2.0, 3.0]), 0.5), [2.75, 3.5, 3.0])
    two_agents = discounted_returns(np.array([[1.0, 0.0], [1.0, 2.0]]), 0.8)
    np.testing.assert_allclose(two_agents, [[1.8, 1.6], [1.0, 2.0]])
    np.testing.assert_allclose(discounted_returns(np.ones(4), 1.0), [4.0, 3.0, 2.0, 1.0])
    np.testing.assert_allclose(discounted_returns(np.array([5.0, 7.0]), 0.0), [5.0, 7.0])


@pytest.mark.parametrize("gamma", [-0.1, 1.5, float("nan")])
def test_bad_gamma_is_refused(gamma: float) -> None:
    with pytest.raises(ValueError, match="gamma must lie in"):
        discounted_returns(np.ones(3), gamma)


def test_empty_or_badly_shaped_rewards_are_refused() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        discounted_returns(np.zeros(0), 0.9)
    with pytest.raises(ValueError, match="non-empty"):
        discounted_returns(np.zeros((2, 2, 2)), 0.9)


def test_undiscounted_value_is_the_evaluation_reward() -> None:
    env = make_tiny_env()
    policy = as_policy(ConstantAgent(2, 3))
    seeds = [1_000_000, 1_000_001, 1_000_002]
    values = policy_values(env, policy, seeds, [0.8, 1.0])
    rewards = [run_episode(env, policy, seed).reward for seed in seeds]
    np.testing.assert_allclose(values[1.0].reshape(3, 2).sum(axis=1), rewards, rtol=1e-12)
    assert values[0.8].shape == (6,) and np.all(values[0.8] < values[1.0])
    trace = agent_rewards_trace(env, policy, seeds[0])
    assert trace.shape[1] == 2 and np.isclose(trace.sum(), rewards[0])


def test_no_seeds_is_refused() -> None:
    with pytest.raises(ValueError, match="seeds is empty"):
        policy_values(make_tiny_env(), as_policy(ConstantAgent(2, 1)), [], [0.9])
