import numpy as np
import pytest
from gymnasium import spaces

from sb3_mqlc.common.buffers import JointReplayBuffer

OBS = spaces.Box(-1, 1, (2, 5, 5), dtype=np.float32)
ACT = spaces.MultiDiscrete([5, 5])


def test_stores_agent_rewards_and_serves_both_views():
    buf = JointReplayBuffer(10, OBS, ACT, device="cpu", n_envs=2)
    obs = np.zeros((2, 2, 5, 5), dtype=np.float32)
    infos = [
        {"agent_rewards": np.array([0.1, 0.2])},
        {"agent_rewards": np.array([0.5, -1.0]), "TimeLimit.truncated": True},
    ]
    buf.add(obs, obs + 1, np.array([[1, 2], [3, 4]]), np.array([0.3, -0.5]), np.array([False, True]), infos)
    np.random.seed(0)  # noqa: NPY002  (SB3 buffers sample with the global RNG)
    sample = buf.sample(64)
    assert sample.agent_rewards.shape == (64, 2) and sample.actions.shape == (64, 2)
    assert sample.observations.shape == (64, 2, 5, 5)
    first = sample.actions[:, 0] == 1
    assert np.allclose(sample.agent_rewards[first].numpy(), [0.1, 0.2])
    assert np.allclose(sample.agent_rewards[~first].numpy(), [0.5, -1.0])
    assert np.allclose(sample.rewards[first].numpy(), 0.3)
    # a time-limit truncation is not terminal
    assert float(sample.dones.max()) == 0.0


def test_missing_agent_rewards_split_the_global_reward():
    buf = JointReplayBuffer(4, OBS, ACT, device="cpu")
    obs = np.zeros((1, 2, 5, 5), dtype=np.float32)
    with pytest.warns(UserWarning, match="agent_rewards"):
        buf.add(obs, obs, np.array([[0, 0]]), np.array([1.0]), np.array([True]), [{}])
    assert np.allclose(buf.agent_rewards[0, 0], [0.5, 0.5]) and buf.dones[0, 0] == 1.0


def test_needs_multidiscrete():
    with pytest.raises(TypeError, match="MultiDiscrete"):
        JointReplayBuffer(4, OBS, spaces.Discrete(5), device="cpu")
