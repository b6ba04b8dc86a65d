"""Joint actions: the encoding between a tuple of N agent actions and one index of the global Q.

The global Q network has one output per joint action ``a = (a_0, ..., a_{N-1})``, each ``a_i`` in
``[0, n_actions)``, at index ``sum_i a_i * n_actions**i`` (agent 0 the least significant digit,
as in the authors' code: ``a0 + 5 a1 + 25 a2``). The functions accept NumPy arrays and torch
tensors alike and work on any leading batch shape.
"""

from __future__ import annotations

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


def joint_index(actions, n_actions: int = N_ACTIONS):
    """Encode agent actions ``(..., N)`` as joint indices ``(...,)``: ``sum_i a_i * n_actions**i``.

    :param actions: integer array or tensor, last axis the N agents
    :param n_actions: actions per agent
    :return: the joint indices, same library and integer dtype family as ``actions``
    """
    n_agents = actions.shape[-1]
    if isinstance(actions, th.Tensor):
        weights = n_actions ** th.arange(n_agents, device=actions.device, dtype=th.long)
        return (actions.long() * weights).sum(dim=-1)
    actions = np.asarray(actions)
    weights = n_actions ** np.arange(n_agents, dtype=np.int64)
    return (actions.astype(np.int64) * weights).sum(axis=-1)


def joint_tuple(index, n_agents: int, n_actions: int = N_ACTIONS):
    """Decode joint indices ``(...,)`` into agent actions ``(..., N)`` (inverse of :func:`joint_index`).

    :param index: integer array, tensor or Python int
    :param n_agents: N
    :param n_actions: actions per agent
    """
    if isinstance(index, th.Tensor):
        powers = n_actions ** th.arange(n_agents, device=index.device, dtype=th.long)
        return (index.long().unsqueeze(-1) // powers) % n_actions
    index = np.asarray(index, dtype=np.int64)
    powers = n_actions ** np.arange(n_agents, dtype=np.int64)
    return (index[..., None] // powers) % n_actions


def joint_action_table(n_agents: int, n_actions: int = N_ACTIONS, device: th.device | str = "cpu") -> th.Tensor:
    """``(n_actions**N, N)`` long tensor: row ``j`` holds the agent actions of joint index ``j``."""
    return joint_tuple(th.arange(n_joint_actions(n_agents, n_actions), device=device), n_agents, n_actions)
