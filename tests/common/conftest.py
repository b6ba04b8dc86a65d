"""Fixtures of the common-module tests."""

from __future__ import annotations

import pytest
import torch as th


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Two threads on a busy 2-core machine are many times slower than one."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)
