"""Fixtures of the MQLC tests: tiny scenarios, small networks."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import sb3_mqlc  # noqa: F401  (registers the env)
from sb3_mqlc.common.torch_layers import HOriExtractor, MQLCExtractor

TINY = {"controlled_vehicles": 2, "vehicles_count": 3, "duration": 6}
"""2 AVs + 3 human drivers for 6 s."""

SMALL_NETS = {
    "MultiAgentHighway": dict(
        features_extractor_class=MQLCExtractor, features_extractor_kwargs=dict(gcn_dim=16, ori_arch=(16, 16))
    ),
    "MlpPolicy": dict(features_extractor_class=HOriExtractor, features_extractor_kwargs=dict(net_arch=(16, 16))),
}
"""policy_kwargs shrinking each policy's networks for speed."""


def make_tiny_env(**overrides):
    return gym.make("MultiAgentHighway-v0", scenario="sparse", config={**TINY, **overrides})


@pytest.fixture
def tiny_env():
    env = make_tiny_env()
    yield env
    env.close()


class SpacesEnv(gym.Env):
    """A stand-in env with given spaces (for the space checks)."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def joint_box(n_agents: int, vehicles: int = 5, features: int = 5) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (n_agents, vehicles, features), dtype=np.float32)
