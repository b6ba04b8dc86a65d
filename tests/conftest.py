"""Shared fixtures: tiny scenarios keep the suite fast on a 2-core CPU."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch as th

import sb3_mqlc  # noqa: F401  (registers the env)

TINY = {"controlled_vehicles": 2, "vehicles_count": 4, "duration": 8}
"""2 AVs + 4 human drivers for 8 s: an episode costs well under a second."""


@pytest.fixture
def tiny_env():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    yield env
    env.close()


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One torch thread per test: the networks are tiny, and on a busy 2-core machine extra threads only spin."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)
