"""A PettingZoo ``ParallelEnv`` view of ``MultiAgentHighway-v0``, for MARL libraries.

Agents ``av_0 ... av_{N-1}`` (agent i is controlled vehicle i of the joint env). Each agent observes
its ``(V, F)`` block of the joint observation and acts in ``Discrete(5)``; its reward is r_i
(``info["agent_rewards"][i]``); ``state()`` is the joint ``(N, V, F)`` observation (for
centralised critics and mixers). A crash of any vehicle ends the episode for every agent (all
``terminations`` true), the time limit truncates every agent; then ``agents`` is empty until the
next ``reset``. Each agent's ``infos`` carries its ``action_mask`` (``int8``, the dtype
``Discrete.sample(mask=...)`` takes), ``crashed`` and ``speed``.

The view uses only the joint env's public API (``reset``, ``step``, the spaces and the info keys
``agent_rewards``, ``action_mask``, ``crashed``, ``speeds``), so it works with any simulation mode
and with any env that has that API. PettingZoo is an optional dependency
(``pip install "sb3-mqlc[pettingzoo]"``); importing this module without it raises ``ImportError``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

try:
    from pettingzoo import ParallelEnv
except ImportError as error:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        'the PettingZoo view needs pettingzoo: pip install "sb3-mqlc[pettingzoo]" (or pettingzoo>=1.24)'
    ) from error

AGENT_PREFIX = "av"
"""Agent names are ``f"{AGENT_PREFIX}_{i}"`` (TorchRL groups them into one group ``"av"``)."""


def agent_name(index: int) -> str:
    """The PettingZoo name of controlled vehicle ``index``."""
    return f"{AGENT_PREFIX}_{index}"


class MultiAgentHighwayParallelEnv(ParallelEnv):
    """PettingZoo ``ParallelEnv`` over a joint ``MultiAgentHighway-v0`` env.

    :param scenario: ``"sparse"``, ``"normal"`` or ``"dense"`` (ignored when ``env`` is given)
    :param config: env config overrides (ignored when ``env`` is given)
    :param render_mode: ``None``, ``"rgb_array"`` or ``"human"`` (ignored when ``env`` is given)
    :param env: an existing joint env to wrap (``MultiDiscrete([5] * N)`` actions, ``Box(N, V, F)``
        observations, the info keys above); default: ``gym.make("MultiAgentHighway-v0", ...)``
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "multi_agent_highway_v0", "is_parallelizable": True}

    def __init__(
        self,
        scenario: str = "normal",
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        env: gym.Env | None = None,
    ) -> None:
        if env is None:
            from sb3_mqlc.envs import ENV_ID, register_envs

            register_envs()
            env = gym.make(ENV_ID, scenario=scenario, config=config, render_mode=render_mode)
        joint_obs, joint_act = env.observation_space, env.action_space
        if not isinstance(joint_act, spaces.MultiDiscrete) or np.asarray(joint_act.nvec).ndim != 1:
            raise TypeError(f"the joint env needs a MultiDiscrete([n] * N) action space, got {joint_act}")
        n_agents = len(joint_act.nvec)
        if not isinstance(joint_obs, spaces.Box) or joint_obs.shape[0] != n_agents or len(joint_obs.shape) < 2:
            raise TypeError(f"the joint env needs a Box(N={n_agents}, V, F) observation space, got {joint_obs}")
        self.env = env
        self.render_mode = env.render_mode
        self.possible_agents = [agent_name(i) for i in range(n_agents)]
        self.agents: list[str] = []
        self.state_space = joint_obs
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        low, high = np.asarray(joint_obs.low), np.asarray(joint_obs.high)
        self._observation_spaces = {
            agent: spaces.Box(low[i], high[i], dtype=joint_obs.dtype) for agent, i in self._index.items()
        }
        self._action_spaces = {agent: spaces.Discrete(int(joint_act.nvec[i])) for agent, i in self._index.items()}
        self._state: np.ndarray | None = None

    # PettingZoo's API test requires the same space object on every call: built once, looked up
    def observation_space(self, agent: str) -> spaces.Box:
        """``Box(V, F)``: one agent's block of the joint observation."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(5)``: LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER."""
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Reset the joint env (``seed`` makes the episode reproducible given the same actions)."""
        joint_obs, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        self._state = np.asarray(joint_obs)
        return self._split_obs(self._state), self._split_info(info)

    def _agent_action(self, agent: str, action: Any) -> int:
        """``action`` as an integer of ``agent``'s ``Discrete(n)``; a float, a bool, a string or a value
        out of range is a ``ValueError`` naming the agent (``int()`` would truncate ``2.7`` to 2, and
        raise ``OverflowError`` for ``inf``), the joint env's rule for its own actions."""
        n = int(self._action_spaces[agent].n)
        value = np.asarray(action)
        if value.shape != () or not np.issubdtype(value.dtype, np.integer) or not 0 <= int(value) < n:
            raise ValueError(f"the action of {agent} must be an integer in [0, {n}), got {action!r}")
        return int(value)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One joint step with every live agent's action; all agents end together."""
        if not self.agents:
            raise ValueError("step() called with no live agents: the episode is over, call reset()")
        missing = sorted(set(self.agents) - set(actions))
        unknown = sorted(set(actions) - set(self.agents))
        if missing or unknown:
            raise ValueError(
                f"actions must have exactly one entry per live agent {self.agents}; "
                f"missing {missing}, unknown {unknown}"
            )
        joint_action = np.array([self._agent_action(agent, actions[agent]) for agent in self.possible_agents])
        joint_obs, _, terminated, truncated, info = self.env.step(joint_action)
        self._state = np.asarray(joint_obs)
        agent_rewards = np.asarray(info["agent_rewards"], dtype=np.float64).reshape(len(self.possible_agents))
        observations = self._split_obs(self._state)
        rewards = {agent: float(agent_rewards[i]) for agent, i in self._index.items()}
        terminations = dict.fromkeys(self.possible_agents, bool(terminated))
        truncations = dict.fromkeys(self.possible_agents, bool(truncated) and not terminated)
        infos = self._split_info(info)
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The joint ``(N, V, F)`` observation of the last ``reset`` / ``step``."""
        if self._state is None:
            raise ValueError("state() called before reset()")
        return self._state.copy()

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def _split_obs(self, joint_obs: np.ndarray) -> dict[str, np.ndarray]:
        return {agent: joint_obs[i].copy() for agent, i in self._index.items()}

    def _split_info(self, info: dict[str, Any]) -> dict[str, dict[str, Any]]:
        mask = np.asarray(info["action_mask"], dtype=np.int8)
        crashed = np.asarray(info.get("crashed", np.zeros(len(self.possible_agents), dtype=bool)))
        speeds = np.asarray(info.get("speeds", np.full(len(self.possible_agents), np.nan)))
        return {
            agent: {"action_mask": mask[i].copy(), "crashed": bool(crashed[i]), "speed": float(speeds[i])}
            for agent, i in self._index.items()
        }


def parallel_env(
    scenario: str = "normal", config: dict[str, Any] | None = None, render_mode: str | None = None
) -> MultiAgentHighwayParallelEnv:
    """PettingZoo's constructor convention: ``parallel_env(...)`` returns the ``ParallelEnv``."""
    return MultiAgentHighwayParallelEnv(scenario=scenario, config=config, render_mode=render_mode)
