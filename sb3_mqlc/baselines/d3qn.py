"""D3QN: dueling Double DQN, B-GAP's dueling architecture, on the joint state (centralised).

The paper's D3QN row "sets its input as state to ensure the fairness of the comparison": one
centralised agent sees the whole state (all N agents' observations, flattened) and chooses one of
``5**N`` joint actions (index ``sum_i a_i * 5**i``, :class:`JointActionVecEnv`). The network is
B-GAP's dueling net: a shared base MLP [256, 128], then a value head [128] -> 1 and an advantage
head [128] -> A, combined as ``Q = V + A - mean(A)``. Training is :class:`DoubleDQN`'s with the
B-GAP settings. One joint env step is one SB3 timestep here (no agent slots).

``D3QN("DuelingMlpPolicy", AgentVecEnv(...))`` also works (per agent, parameter sharing): the
policy does not care which view it gets.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn

from sb3_mqlc.baselines.double_dqn import DoubleDQN
from sb3_mqlc.baselines.dqn import BGAP_DQN_KWARGS
from sb3_mqlc.common.joint_actions import joint_tuple, n_joint_actions
from sb3_mqlc.common.spaces import check_joint_spaces, flat_space
from sb3_mqlc.common.validation import check_off_policy_kwargs

BGAP_DUELING_ARCH: dict[str, list[int]] = {"base": [256, 128], "value": [128], "advantage": [128]}
"""B-GAP's dueling network: shared base, then the value and the advantage streams."""


class DuelingQNetwork(QNetwork):
    """Dueling Q network: ``Q(s, a) = V(s) + A(s, a) - mean_a A(s, a)``.

    :param dueling_arch: ``{"base": [...], "value": [...], "advantage": [...]}`` hidden sizes
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        dueling_arch: dict[str, list[int]] | None = None,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor,
            features_dim,
            net_arch=[],
            activation_fn=activation_fn,
            normalize_images=normalize_images,
        )
        arch = {**BGAP_DUELING_ARCH, **(dueling_arch or {})}
        self.dueling_arch = arch
        n_actions = int(action_space.n)
        base = arch["base"]
        self.q_net = nn.Sequential(*create_mlp(features_dim, base[-1], base[:-1], activation_fn), activation_fn())
        self.value_head = nn.Sequential(*create_mlp(base[-1], 1, arch["value"], activation_fn))
        self.advantage_head = nn.Sequential(*create_mlp(base[-1], n_actions, arch["advantage"], activation_fn))

    def forward(self, obs: PyTorchObs) -> th.Tensor:
        hidden = self.q_net(self.extract_features(obs, self.features_extractor))
        value, advantage = self.value_head(hidden), self.advantage_head(hidden)
        return value + advantage - advantage.mean(dim=1, keepdim=True)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "dueling_arch": self.dueling_arch}


class DuelingDQNPolicy(DQNPolicy):
    """SB3 ``DQNPolicy`` with :class:`DuelingQNetwork` (online and target).

    :param dueling_arch: hidden sizes of the base, value and advantage streams (B-GAP's by default)
    """

    def __init__(self, *args: Any, dueling_arch: dict[str, list[int]] | None = None, **kwargs: Any) -> None:
        self.dueling_arch = {**BGAP_DUELING_ARCH, **(dueling_arch or {})}
        super().__init__(*args, **kwargs)

    def make_q_net(self) -> DuelingQNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return DuelingQNetwork(**net_args, dueling_arch=self.dueling_arch).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "dueling_arch": self.dueling_arch}


class JointActionVecEnv(VecEnvWrapper):
    """A VecEnv of joint envs as one centralised agent per env: flat state, ``Discrete(5**N)``.

    The VecEnv twin of :class:`~sb3_mqlc.envs.wrappers.JointActionWrapper` (which wraps a single
    gym env): observations ``(N, V, F)`` -> ``(N * V * F,)``, action ``sum_i a_i * A**i`` ->
    ``(a_0, ..., a_{N-1})``; the reward is the global reward R = sum_i r_i.
    """

    def __init__(self, venv: VecEnv) -> None:
        self.n_agents, self.n_actions = check_joint_spaces(
            venv.observation_space, venv.action_space, None, "JointActionVecEnv"
        )
        super().__init__(
            venv,
            observation_space=flat_space(venv.observation_space),  # type: ignore[arg-type]  # checked above
            action_space=spaces.Discrete(n_joint_actions(self.n_agents, self.n_actions)),
        )

    def decode(self, index: np.ndarray) -> np.ndarray:
        """Joint indices ``(...)`` -> per-agent actions ``(..., N)`` (:func:`joint_tuple`)."""
        return joint_tuple(index, self.n_agents, self.n_actions)

    def reset(self) -> np.ndarray:
        return np.asarray(self.venv.reset()).reshape(self.num_envs, -1)

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.decode(np.asarray(actions).reshape(self.num_envs)))

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            if "terminal_observation" in info:
                info["terminal_observation"] = np.asarray(info["terminal_observation"]).ravel()
        return np.asarray(obs).reshape(self.num_envs, -1), rewards, dones, infos


class D3QN(DoubleDQN):
    """Dueling Double DQN (``"DuelingMlpPolicy"``) on the joint state.

    :meth:`predict_joint_action` takes the env's ``(N, V, F)`` observation and returns the ``(N,)``
    joint action, which is what :func:`sb3_mqlc.experiments.metrics.evaluate` calls.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **DoubleDQN.policy_aliases,
        "DuelingMlpPolicy": DuelingDQNPolicy,
    }
    n_agents: int  # N of the joint env, set by make_d3qn (saved with the model)

    def predict_joint_action(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """``(N,)`` actions for one joint observation ``(N, V, F)`` (``(B, N)`` for a batch)."""
        n_agents, n_actions = _joint_model_shape(self)
        obs = np.asarray(observation)
        batch = obs.shape[: obs.ndim - 3]
        flat = obs.reshape(-1, int(np.prod(obs.shape[-3:])))
        index, _ = self.predict(flat, deterministic=deterministic)
        return joint_tuple(index, n_agents, n_actions).reshape(*batch, n_agents)


def _joint_model_shape(model: D3QN) -> tuple[int, int]:
    """(N, A) of a centralised model with ``Discrete(A**N)`` actions, from ``model.n_agents``."""
    n_agents = int(getattr(model, "n_agents", 0))
    if n_agents < 1:
        raise ValueError("this D3QN was not built on the joint state (n_agents unknown); use predict()")
    assert isinstance(model.action_space, spaces.Discrete)
    n_actions = round(int(model.action_space.n) ** (1.0 / n_agents))
    return n_agents, n_actions


def make_d3qn(joint_venv: VecEnv, seed: int = 0, verbose: int = 0, **overrides: Any) -> D3QN:
    """:class:`D3QN` with B-GAP's settings on the joint state of ``joint_venv`` (Discrete(5**N))."""
    kwargs = {**BGAP_DQN_KWARGS, **overrides}
    check_off_policy_kwargs({**kwargs, "seed": seed, "verbose": verbose})  # ValueError / TypeError naming the field
    policy_kwargs = dict(kwargs.pop("policy_kwargs", {}))
    policy_kwargs.pop("net_arch", None)  # the dueling architecture replaces the plain MLP
    venv = JointActionVecEnv(joint_venv)
    model = D3QN("DuelingMlpPolicy", venv, seed=seed, verbose=verbose, policy_kwargs=policy_kwargs, **kwargs)
    model.n_agents = venv.n_agents  # saved with the model (a plain attribute), read by predict_joint_action
    return model
