"""Shared fixtures: tiny scenarios keep the suite fast on a 2-core CPU."""

from __future__ import annotations

import gymnasium as gym
import pytest

import sb3_mqlc  # noqa: F401  (registers the env)

TINY = {"controlled_vehicles": 2, "vehicles_count": 4, "duration": 8}
"""2 AVs + 4 human drivers for 8 s: an episode costs well under a second."""


@pytest.fixture
def tiny_env():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    yield env
    env.close()
