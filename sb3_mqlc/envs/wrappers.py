"""Adapters that let SB3's single-agent algorithms drive the multi-agent highway.

- :class:`AgentVecEnv`: SB3's parameter-sharing recipe. A VecEnv of ``n`` joint envs becomes a
  VecEnv of ``n * N`` agent slots, each ``Discrete(5)`` with observation ``(V, F)`` and its own
  reward r_i. All N slots of a joint env end together. It counts agent-steps: one joint env step
  is N agent-steps, so budget comparisons in joint env steps.
- :class:`JointActionWrapper`: one centralised agent, ``Discrete(5**N)`` over the flattened joint
  observation (B-GAP's "D3QN with the state as input"); the joint index is
  :func:`sb3_mqlc.common.joint_actions.joint_index`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import unwrap_vec_normalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from sb3_mqlc.common.joint_actions import joint_tuple, n_joint_actions
from sb3_mqlc.common.spaces import agent_space, check_joint_spaces, flat_space


class AgentVecEnv(VecEnv):
    """Each controlled vehicle of each joint env as its own VecEnv slot (parameter sharing).

    Slot ``k * N + i`` is agent ``i`` of joint env ``k``. Its reward is ``info["agent_rewards"][i]``;
    its done flag is the joint env's; on the end of an episode its info holds its own
    ``terminal_observation`` ``(V, F)`` and the joint env's ``TimeLimit.truncated``. A Monitor's
    ``episode`` entry (the joint return) is passed on in slot ``k * N`` only, so each episode is
    counted once in the training logs (``rollout/ep_rew_mean``).

    A slot itself is not Monitor-wrapped (``env_is_wrapped(Monitor)`` is ``False``): SB3's
    ``evaluate_policy`` and ``EvalCallback`` then end an episode of every slot on its done flag and
    score it with the slot's own return (the agent's sum of r_i), so they return after
    ``n_eval_episodes`` agent episodes. ``VecMonitor`` over an ``AgentVecEnv`` records the same
    per-slot episodes. Under a ``VecNormalize(norm_reward=True)`` joint env the r_i are scaled and
    clipped as R is.

    :param venv: a VecEnv of joint envs with ``Box(N, V, F)`` observations and
        ``MultiDiscrete([A] * N)`` actions
    """

    def __init__(self, venv: VecEnv) -> None:
        self.venv = venv
        self.n_agents, n_actions = check_joint_spaces(venv.observation_space, venv.action_space, None, "AgentVecEnv")
        self.n_joint_envs = venv.num_envs
        self.agent_shape: tuple[int, ...] = tuple(venv.observation_space.shape[1:])  # type: ignore[index]  # a Box
        super().__init__(
            venv.num_envs * self.n_agents,
            agent_space(venv.observation_space),  # type: ignore[arg-type]  # a Box, checked above
            spaces.Discrete(n_actions),
        )
        self._actions: np.ndarray | None = None

    def _split_obs(self, obs: Any) -> np.ndarray:
        return np.asarray(obs).reshape((self.num_envs, *self.agent_shape))

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self.reset_infos = [dict(info) for info in self.venv.reset_infos for _ in range(self.n_agents)]
        return self._split_obs(obs)

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions).reshape(self.n_joint_envs, self.n_agents)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, _, dones, infos = self.venv.step_wait()
        rewards = np.concatenate([np.asarray(info["agent_rewards"], dtype=np.float32) for info in infos])
        normalizer = unwrap_vec_normalize(self.venv)
        if normalizer is not None:  # r_i follow norm_reward exactly as R (same statistics, scale, clip)
            rewards = normalizer.normalize_reward(rewards)
        slot_infos = [self._slot_info(info, i) for info in infos for i in range(self.n_agents)]
        return self._split_obs(obs), rewards, np.repeat(dones, self.n_agents), slot_infos

    def _slot_info(self, info: dict[str, Any], agent: int) -> dict[str, Any]:
        slot = {key: value for key, value in info.items() if key not in ("terminal_observation", "episode")}
        slot["agent_index"] = agent
        slot["agent_reward"] = float(info["agent_rewards"][agent])
        if "terminal_observation" in info:
            slot["terminal_observation"] = info["terminal_observation"][agent]
        if "episode" in info and agent == 0:
            slot["episode"] = info["episode"]
        return slot

    # --- slot -> joint env bookkeeping ------------------------------------------------------
    def _joint_indices(self, indices: VecEnvIndices) -> list[int]:
        return [slot // self.n_agents for slot in self._get_indices(indices)]

    def close(self) -> None:
        self.venv.close()

    def seed(self, seed: int | None = None) -> list[int | None]:
        return list(self.venv.seed(seed))

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        self.venv.set_options(options)

    def get_images(self) -> list[np.ndarray | None]:
        return list(self.venv.get_images())

    def render(self, mode: str | None = None) -> np.ndarray | None:
        return self.venv.render(mode)

    def has_attr(self, attr_name: str) -> bool:
        return self.venv.has_attr(attr_name)

    def _per_slot(self, indices: VecEnvIndices, call: Any) -> list[Any]:
        """``call(joint_env_indices)`` once per joint env, its answers repeated for each slot asked."""
        joint = self._joint_indices(indices)
        envs = sorted(set(joint))
        by_env = dict(zip(envs, call(envs)))
        return [by_env[k] for k in joint]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._per_slot(indices, lambda envs: self.venv.get_attr(attr_name, envs))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self.venv.set_attr(attr_name, value, sorted(set(self._joint_indices(indices))))

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list:
        return self._per_slot(
            indices, lambda envs: self.venv.env_method(method_name, *method_args, indices=envs, **method_kwargs)
        )

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        if issubclass(wrapper_class, Monitor):  # a slot has no Monitor of its own (see the class docstring)
            return [False for _ in self._get_indices(indices)]
        return self._per_slot(indices, lambda envs: self.venv.env_is_wrapped(wrapper_class, envs))


class JointActionWrapper(gym.Wrapper):
    """A centralised single agent: ``Discrete(5**N)`` actions over the flattened joint observation.

    :param env: a joint env with ``Box(N, V, F)`` observations and ``MultiDiscrete([A] * N)`` actions
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.n_agents, self.n_actions = check_joint_spaces(
            env.observation_space, env.action_space, None, "JointActionWrapper"
        )
        self.observation_space = flat_space(env.observation_space)  # type: ignore[arg-type]  # checked above
        self.action_space = spaces.Discrete(n_joint_actions(self.n_agents, self.n_actions))

    def reset(self, **kwargs) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(**kwargs)
        return obs.ravel(), info

    def step(self, action: int) -> tuple[np.ndarray, Any, bool, bool, dict]:
        if not 0 <= int(action) < n_joint_actions(self.n_agents, self.n_actions):
            raise ValueError(
                f"joint action must lie in [0, {n_joint_actions(self.n_agents, self.n_actions)}), got {action!r}"
            )
        joint = joint_tuple(int(action), self.n_agents, self.n_actions)
        obs, reward, terminated, truncated, info = self.env.step(joint)
        return obs.ravel(), reward, terminated, truncated, info
