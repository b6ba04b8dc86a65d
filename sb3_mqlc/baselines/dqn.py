"""SB3's own DQN on the multi-agent highway: one shared network driving every agent.

The joint env is turned into per-agent slots by :class:`~sb3_mqlc.envs.wrappers.AgentVecEnv`
(SB3's parameter-sharing recipe). SB3 counts agent-steps there, so a budget of T joint env steps
is ``T * N`` timesteps for ``learn``.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecEnv

from sb3_mqlc.common.validation import check_int, check_off_policy_kwargs
from sb3_mqlc.envs.wrappers import AgentVecEnv

BGAP_DQN_KWARGS: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [256, 256]},
    "gamma": 0.8,
    "batch_size": 32,
    "buffer_size": 15_000,
    "target_update_interval": 50,
    "learning_rate": 5e-4,
    "exploration_initial_eps": 1.0,
    "exploration_final_eps": 0.05,
    "exploration_fraction": 0.5,
    "learning_starts": 100,
}
"""B-GAP's DQN settings (MLP [256, 256], gamma 0.8, batch 32, buffer 15 000, target update 50,
Adam 5e-4, epsilon 1.0 -> 0.05). B-GAP decays epsilon exponentially (tau = 6000 steps); SB3's
schedule is linear, here over the first half of training."""


def make_dqn(joint_venv: VecEnv, seed: int = 0, verbose: int = 0, **overrides: Any) -> DQN:
    """SB3 ``DQN("MlpPolicy")`` with B-GAP's settings over an :class:`AgentVecEnv` of ``joint_venv``.

    :param joint_venv: VecEnv of joint MultiAgentHighway envs (``make_joint_vec_env``)
    :param overrides: any DQN keyword replacing the B-GAP default
    """
    kwargs = {**BGAP_DQN_KWARGS, **overrides}
    check_off_policy_kwargs({**kwargs, "seed": seed, "verbose": verbose})  # ValueError / TypeError naming the field
    return DQN("MlpPolicy", AgentVecEnv(joint_venv), seed=seed, verbose=verbose, **kwargs)


def learn_joint_steps(model: DQN, joint_steps: int, **learn_kwargs: Any) -> DQN:
    """``model.learn`` for ``joint_steps`` joint env steps (``joint_steps * N`` agent-steps)."""
    check_int("joint_steps", joint_steps, 1)
    env = model.get_env()
    if not isinstance(env, AgentVecEnv):
        raise TypeError(f"learn_joint_steps needs a model on an AgentVecEnv (make_dqn), got {type(env).__name__}")
    n_agents = env.n_agents
    return model.learn(total_timesteps=joint_steps * n_agents, **learn_kwargs)
