"""Constant reference policies: every agent always takes the same meta-action.

They need no training and set the bar a learned policy must clear: on this package's default
traffic "all FASTER" and "all IDLE" score above every learned row at small budgets
(docs/results/archive-table5.md). :class:`ConstantAgent` has the same small model interface as
:class:`~sb3_mqlc.baselines.random_agent.RandomAgent`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_mqlc.baselines.random_agent import ScriptedAgent

META_ACTIONS = ("LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER")
"""highway-env's ``DiscreteMetaAction`` names, by index."""


class ConstantAgent(ScriptedAgent):
    """The joint action ``(a, a, ..., a)`` whatever the observation.

    :param n_agents: N, the number of controlled vehicles
    :param action: the meta-action index ``a`` in ``[0, n_actions)`` (0 LANE_LEFT, 1 IDLE,
        2 LANE_RIGHT, 3 FASTER, 4 SLOWER)
    :param n_actions: actions per agent (5)
    """

    def __init__(self, n_agents: int, action: int, n_actions: int = 5) -> None:
        if n_agents < 1:
            raise ValueError(f"n_agents must be >= 1, got {n_agents}")
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)) or not 0 <= action < n_actions:
            raise ValueError(f"action must be an integer in [0, {n_actions}), got {action!r}")
        self.n_agents, self.action, self.n_actions = int(n_agents), int(action), int(n_actions)
        self.num_timesteps = 0

    @classmethod
    def from_env(cls, env: Any, action: int) -> ConstantAgent:
        """A ConstantAgent for a joint env or VecEnv (``MultiDiscrete([A] * N)`` actions)."""
        nvec = np.asarray(env.action_space.nvec)
        return cls(int(nvec.size), action, int(nvec[0]))

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """``(N,)`` copies of the action for one joint observation, ``(B, N)`` for a batch."""
        return np.full(self._joint_shape(observation), self.action, dtype=np.int64), None

    def _settings(self) -> dict[str, Any]:
        return {"n_agents": self.n_agents, "action": self.action, "n_actions": self.n_actions}
