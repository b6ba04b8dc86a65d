"""What a policy is worth under the discount a learner optimises, next to the undiscounted metric.

Every learned row is trained to maximise the per-agent discounted return
``G_t = sum_k gamma^k r_{i,t+k}`` (gamma = 0.8 in the paper's Table 3, a horizon of about five
steps), while Table 5 reports the *undiscounted* 40-step return summed over agents. When the two
rank the same policies differently, a learner that does its job well still loses on the table.
:func:`policy_values` measures that ranking directly: it plays a policy on fixed seeds and returns
each agent's ``G_0`` for several discounts (``gamma = 1`` is the table's Reward divided by N).
``studies/why_fast/discount_control.py`` prints it for the constant policies and saved models.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import gymnasium as gym
import numpy as np
from scipy.signal import lfilter

from sb3_mqlc.experiments.metrics import Policy


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """``G_t = r_t + gamma G_{t+1}`` for every step of one episode, with ``G_T = 0`` after its end.

    :param rewards: ``(T,)`` or ``(T, N)`` rewards of one episode, time first
    :param gamma: discount in ``[0, 1]``
    :return: an array of the same shape; ``[0]`` is the return from the first state
    """
    if not 0.0 <= float(gamma) <= 1.0 or np.isnan(gamma):
        raise ValueError(f"gamma must lie in [0, 1], got {gamma!r}")
    rewards = np.asarray(rewards, dtype=np.float64)
    if rewards.ndim not in (1, 2) or rewards.shape[0] == 0:
        raise ValueError(f"rewards must be a non-empty (T,) or (T, N) array, got shape {rewards.shape}")
    # The linear recurrence y_t = x_t + gamma y_{t-1}, run backwards in time (scipy's IIR filter).
    return lfilter([1.0], [1.0, -float(gamma)], rewards[::-1], axis=0)[::-1]


def agent_rewards_trace(env: gym.Env, policy: Policy, seed: int) -> np.ndarray:
    """``(T, N)`` per-agent rewards ``info["agent_rewards"]`` of one episode from ``env.reset(seed=seed)``."""
    obs, _ = env.reset(seed=int(seed))
    trace, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        trace.append(np.asarray(info["agent_rewards"], dtype=np.float64))
        done = terminated or truncated
    return np.stack(trace)


def policy_values(
    env: gym.Env, policy: Policy, seeds: Iterable[int], gammas: Sequence[float]
) -> dict[float, np.ndarray]:
    """Each agent's discounted return from the first state, per discount, over episodes on ``seeds``.

    :param env: a joint ``MultiAgentHighway-v0`` env (``info["agent_rewards"]`` each step)
    :param policy: joint observation -> joint action (:func:`~sb3_mqlc.experiments.metrics.as_policy`)
    :param seeds: one episode per seed
    :param gammas: the discounts; ``1.0`` gives the undiscounted return per agent
    :return: ``{gamma: (episodes * N,)}`` values ``G_0`` of every agent of every episode
    """
    traces = [agent_rewards_trace(env, policy, seed) for seed in seeds]
    if not traces:
        raise ValueError("seeds is empty: no episode to value")
    return {float(g): np.concatenate([discounted_returns(t, g)[0] for t in traces]) for g in gammas}
