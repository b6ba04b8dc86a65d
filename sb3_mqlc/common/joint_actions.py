"""Joint actions: the encoding between a tuple of N agent actions and one index of the global Q.

The global Q network has one output per joint action ``a = (a_0, ..., a_{N-1})``, each ``a_i`` in
``[0, n_actions)``, at index ``sum_i a_i * n_actions**i`` (agent 0 the least significant digit,
as in the authors' code: ``a0 + 5 a1 + 25 a2``). :func:`joint_index` encodes and
:func:`joint_tuple` decodes; they are the only implementation of the encoding in the package
(the global Q, the arbiter's table, D3QN's centralised agent and the ``JointAction*`` adapters
all call them). Both accept NumPy arrays and torch tensors alike, on any leading batch shape.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import overload

import numpy as np
import torch as th

N_ACTIONS = 5
"""Meta-actions per agent: 0 LANE_LEFT, 1 IDLE, 2 LANE_RIGHT, 3 FASTER, 4 SLOWER."""

MAX_JOINT_ACTIONS = N_ACTIONS**6
"""Default bound on the global Q head's size (15 625 outputs: up to 6 agents with 5 actions).

The head is a dense layer of ``features_dim x n_actions**N`` weights and the arbiter scores every
joint action, so its size grows as 5^N; above this bound ``MQLCPolicy`` raises ``ValueError``
(raise ``max_joint_actions`` if you really mean it)."""


def n_joint_actions(n_agents: int, n_actions: int = N_ACTIONS) -> int:
    """Number of joint actions, ``n_actions ** n_agents``."""
    return int(n_actions) ** int(n_agents)


@overload
def joint_index(actions: th.Tensor, n_actions: int = N_ACTIONS) -> th.Tensor: ...
@overload
def joint_index(actions: np.ndarray | Sequence[int], n_actions: int = N_ACTIONS) -> np.ndarray: ...
def joint_index(actions: th.Tensor | np.ndarray | Sequence[int], n_actions: int = N_ACTIONS) -> th.Tensor | np.ndarray:
    """Encode agent actions ``(..., N)`` as joint indices ``(...,)``: ``sum_i a_i * n_actions**i``.

    :param actions: integer array or tensor, last axis the N agents
    :param n_actions: actions per agent
    :return: the joint indices, a long tensor for a tensor, else an int64 array
    """
    if isinstance(actions, th.Tensor):
        weights = n_actions ** th.arange(actions.shape[-1], device=actions.device, dtype=th.long)
        return (actions.long() * weights).sum(dim=-1)
    array = np.asarray(actions, dtype=np.int64)
    return (array * n_actions ** np.arange(array.shape[-1], dtype=np.int64)).sum(axis=-1)


@overload
def joint_tuple(index: th.Tensor, n_agents: int, n_actions: int = N_ACTIONS) -> th.Tensor: ...
@overload
def joint_tuple(index: int | np.ndarray | Sequence[int], n_agents: int, n_actions: int = N_ACTIONS) -> np.ndarray: ...
def joint_tuple(
    index: th.Tensor | int | np.ndarray | Sequence[int], n_agents: int, n_actions: int = N_ACTIONS
) -> th.Tensor | np.ndarray:
    """Decode joint indices ``(...,)`` into agent actions ``(..., N)`` (inverse of :func:`joint_index`).

    :param index: integer array, tensor or Python int
    :param n_agents: N
    :param n_actions: actions per agent
    :return: a long tensor for a tensor, else an int64 array
    """
    if isinstance(index, th.Tensor):
        powers = n_actions ** th.arange(n_agents, device=index.device, dtype=th.long)
        return (index.long().unsqueeze(-1) // powers) % n_actions
    array = np.asarray(index, dtype=np.int64)
    return (array[..., None] // n_actions ** np.arange(n_agents, dtype=np.int64)) % n_actions


def joint_action_table(n_agents: int, n_actions: int = N_ACTIONS, device: th.device | str = "cpu") -> th.Tensor:
    """``(n_actions**N, N)`` long tensor: row ``j`` holds the agent actions of joint index ``j``."""
    return joint_tuple(th.arange(n_joint_actions(n_agents, n_actions), device=device), n_agents, n_actions)
