"""One validator of the multi-agent spaces: every adapter and algorithm raises the same error."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_mqlc import MQLC
from sb3_mqlc.baselines import JointActionVecEnv
from sb3_mqlc.common.spaces import agent_space, check_joint_spaces, flat_space
from sb3_mqlc.envs.wrappers import AgentVecEnv, JointActionWrapper
from tests.helpers import SpacesEnv, joint_box

BAD_SPACES = [
    (joint_box(2), spaces.Discrete(5), TypeError, "MultiDiscrete"),
    (joint_box(2), spaces.MultiDiscrete([5, 3]), ValueError, "same number of actions"),
    (joint_box(3), spaces.MultiDiscrete([5, 5]), ValueError, r"Box\(N, V, F\) observation with N = 2"),
    (spaces.Discrete(3), spaces.MultiDiscrete([5, 5]), TypeError, r"Box\(N, V, F\) observation space"),
]


@pytest.mark.parametrize(("obs_space", "act_space", "error", "match"), BAD_SPACES)
@pytest.mark.parametrize(
    "adapter",
    [
        lambda env: AgentVecEnv(DummyVecEnv([lambda: env])),
        lambda env: JointActionVecEnv(DummyVecEnv([lambda: env])),
        JointActionWrapper,
        lambda env: MQLC("MlpPolicy", env),
    ],
    ids=["AgentVecEnv", "JointActionVecEnv", "JointActionWrapper", "MQLC"],
)
def test_every_user_of_the_joint_spaces_raises_the_same_error(adapter, obs_space, act_space, error, match):
    with pytest.raises(error, match=match):
        adapter(SpacesEnv(obs_space, act_space))


def test_bound_on_the_global_head_is_optional():
    box, act = joint_box(7), spaces.MultiDiscrete([5] * 7)
    with pytest.raises(ValueError, match="max_joint_actions=15625"):
        check_joint_spaces(box, act)
    assert check_joint_spaces(box, act, max_joint_actions=None) == (7, 5)


def test_agent_and_flat_spaces_keep_bounds_and_dtype():
    low = np.arange(2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4)
    box = spaces.Box(low=low, high=low + 1, dtype=np.float32)
    assert agent_space(box) == spaces.Box(low[0], low[0] + 1, dtype=np.float32)
    flat = flat_space(box)
    assert flat.shape == (24,) and np.array_equal(flat.low, low.ravel()) and flat.dtype == np.float32
    assert isinstance(gym.spaces.utils.flatten_space(box), spaces.Box)
