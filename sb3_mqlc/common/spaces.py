"""Validation of a multi-agent env's spaces, shared by every algorithm of the package."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from sb3_mqlc.common.joint_actions import MAX_JOINT_ACTIONS, n_joint_actions


def check_joint_spaces(
    observation_space: spaces.Space, action_space: spaces.Space, max_joint_actions: int | None = MAX_JOINT_ACTIONS
) -> tuple[int, int]:
    """Validate a multi-agent env's spaces for MQLC and return ``(n_agents, n_actions)``.

    :param max_joint_actions: bound on ``n_actions ** N`` (a global head with one output per joint
        action); ``None``: no bound (VDN, QMIX, MQLC's action-input global head)

    :raises TypeError: the action space is not ``MultiDiscrete`` or the observation not a ``Box``
    :raises ValueError: unequal or multi-dimensional action sizes, an observation that is not
        ``(N, V, F)`` with the same N, or a global head above ``max_joint_actions``
    """
    if not isinstance(action_space, spaces.MultiDiscrete):
        raise TypeError(
            f"MQLC needs a MultiDiscrete([n] * N) action space (one discrete action per agent), got {action_space}"
        )
    nvec = np.asarray(action_space.nvec)
    if nvec.ndim != 1 or len(np.unique(nvec)) != 1:
        raise ValueError(
            "MQLC needs every agent to have the same number of actions, MultiDiscrete([n] * N); "
            f"got nvec={nvec.tolist()}"
        )
    if not isinstance(observation_space, spaces.Box):
        raise TypeError(f"MQLC needs a Box(N, V, F) observation space, got {observation_space}")
    n_agents, n_actions = int(nvec.shape[0]), int(nvec[0])
    if len(observation_space.shape) != 3 or observation_space.shape[0] != n_agents:
        raise ValueError(
            f"MQLC needs a Box(N, V, F) observation with N = {n_agents} (the number of agents in the action "
            f"space), got shape {observation_space.shape}"
        )
    size = n_joint_actions(n_agents, n_actions)
    if max_joint_actions is not None and size > max_joint_actions:
        raise ValueError(
            f"the global Q head would have {n_actions}^{n_agents} = {size} outputs, above the bound "
            f"max_joint_actions={max_joint_actions} (e.g. at most 6 agents with 5 actions); "
            "use fewer agents or raise max_joint_actions"
        )
    return n_agents, n_actions
