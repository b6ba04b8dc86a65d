"""Algorithms the experiments and the CLI can train, keyed by name.

Every entry builds a model on a VecEnv of *joint* envs and trains it for a budget counted in joint
env steps, so all algorithms see the same amount of simulation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from sb3_mqlc.baselines.dqn import make_dqn


@dataclass(frozen=True)
class AlgoSpec:
    """How to build, train and load one algorithm.

    :param build: ``(joint_venv, seed, hyperparams) -> model``
    :param agent_steps_per_joint_step: ``True`` if the model counts one timestep per agent
        (parameter sharing through AgentVecEnv), ``False`` if one per joint env step
    :param model_class: the SB3 class whose ``load`` restores a saved model
    """

    build: Callable[[VecEnv, int, dict[str, Any]], BaseAlgorithm]
    agent_steps_per_joint_step: bool
    model_class: type[BaseAlgorithm]

    def timesteps(self, joint_steps: int, n_agents: int) -> int:
        """SB3 ``total_timesteps`` for a budget of ``joint_steps`` joint env steps."""
        return joint_steps * n_agents if self.agent_steps_per_joint_step else joint_steps


def _dqn_spec() -> AlgoSpec:
    from stable_baselines3 import DQN

    return AlgoSpec(lambda venv, seed, hp: make_dqn(venv, seed=seed, **hp), True, DQN)


ALGOS: dict[str, Callable[[], AlgoSpec]] = {"dqn": _dqn_spec}
"""Lazy factories of every trainable algorithm, keyed by the name the CLI uses."""


def get_algo(name: str) -> AlgoSpec:
    """The :class:`AlgoSpec` of ``name``; ``ValueError`` listing the known names otherwise."""
    if name not in ALGOS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {sorted(ALGOS)}")
    return ALGOS[name]()
