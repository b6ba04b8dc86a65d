"""DDPG (Lillicrap et al. 2015) on the discrete lane-change actions, through an argmax adapter.

SB3's DDPG outputs a continuous action; :class:`ArgmaxActionVecEnv` gives it a ``Box(-1, 1, (5,))``
action per agent slot and executes ``argmax`` of that 5-vector (ties -> the lowest index), which
is how the paper runs DDPG on the 5 meta-actions. Agents share one actor and one critic through
:class:`~sb3_mqlc.envs.wrappers.AgentVecEnv` (parameter sharing, as the DQN rows). Exploration is
Gaussian noise on the 5-vector.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3 import DDPG
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from sb3_mqlc.common.validation import check_off_policy_kwargs
from sb3_mqlc.envs.wrappers import AgentVecEnv

DDPG_KWARGS: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [256, 256]},
    "gamma": 0.8,
    "batch_size": 32,
    "buffer_size": 15_000,
    "learning_rate": 5e-4,
    "learning_starts": 100,
    "tau": 0.005,
    "train_freq": 4,
    "gradient_steps": 1,
}
"""DDPG with the DQN rows' B-GAP sizes (MLP [256, 256], gamma 0.8, batch 32, buffer 15 000, Adam 5e-4),
training every 4 agent steps like SB3's DQN; action noise N(0, 0.3) on the 5-vector."""

NOISE_SIGMA = 0.3


def vector_to_action(vectors: np.ndarray) -> np.ndarray:
    """Continuous ``(..., A)`` action vectors -> discrete actions ``(...)``: the argmax."""
    return np.asarray(vectors).argmax(axis=-1)


class ArgmaxActionVecEnv(VecEnvWrapper):
    """Turns a ``Discrete(A)`` VecEnv into a ``Box(-1, 1, (A,))`` one: the env runs ``argmax(vector)``.

    :param venv: a VecEnv with ``Discrete`` actions (e.g. :class:`AgentVecEnv`)
    """

    def __init__(self, venv: VecEnv) -> None:
        if not isinstance(venv.action_space, spaces.Discrete):
            raise TypeError(f"ArgmaxActionVecEnv needs Discrete actions, got {venv.action_space}")
        self.n_actions = int(venv.action_space.n)
        super().__init__(venv, action_space=spaces.Box(-1.0, 1.0, (self.n_actions,), dtype=np.float32))

    def reset(self) -> VecEnvObs:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(vector_to_action(np.asarray(actions).reshape(self.num_envs, -1)))

    def step_wait(self) -> VecEnvStepReturn:
        return self.venv.step_wait()


class ArgmaxDDPG(DDPG):
    """SB3 ``DDPG`` whose :meth:`predict_joint_action` returns the discrete ``(N,)`` joint action."""

    def predict_joint_action(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """``(N,)`` actions (argmax of each agent's 5-vector) for a joint observation ``(N, V, F)``."""
        vectors, _ = self.predict(np.asarray(observation), deterministic=deterministic)
        return vector_to_action(vectors)


def make_ddpg(
    joint_venv: VecEnv,
    seed: int = 0,
    verbose: int = 0,
    model_class: type[ArgmaxDDPG] | None = None,
    **overrides: Any,
) -> ArgmaxDDPG:
    """``model_class`` (default :class:`ArgmaxDDPG`) over ``ArgmaxActionVecEnv(AgentVecEnv(joint_venv))``
    with :data:`DDPG_KWARGS` and Gaussian action noise of sigma :data:`NOISE_SIGMA`."""
    kwargs = {**DDPG_KWARGS, **overrides}
    check_off_policy_kwargs({**kwargs, "seed": seed, "verbose": verbose})  # ValueError / TypeError naming the field
    venv = ArgmaxActionVecEnv(AgentVecEnv(joint_venv))
    n = venv.n_actions
    kwargs.setdefault("action_noise", NormalActionNoise(np.zeros(n), NOISE_SIGMA * np.ones(n)))
    return (model_class or ArgmaxDDPG)("MlpPolicy", venv, seed=seed, verbose=verbose, **kwargs)
