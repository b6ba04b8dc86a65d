"""Fixtures shared by every test; the plain helpers they use are in ``tests/helpers.py``."""

from __future__ import annotations

from collections.abc import Iterator

import gymnasium as gym
import pytest
import torch as th

from tests.helpers import TINY, make_tiny_env

__all__ = ["TINY"]  # re-exported for tests written before tests/helpers.py; import from tests.helpers


@pytest.fixture
def tiny_env() -> Iterator[gym.Env]:
    """A :data:`~tests.helpers.TINY` env, closed after the test."""
    env = make_tiny_env()
    yield env
    env.close()


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Iterator[None]:
    """One torch thread per test: the networks are tiny, and on a busy 2-core machine extra threads only spin."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)
