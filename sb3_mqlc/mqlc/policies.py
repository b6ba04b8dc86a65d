"""MQLC policies: the individual and global Q networks and the priority-gated arbiter.

- Individual Q_theta(o_i, .) -> 5 values, one network shared by all agents (parameter sharing).
- Global Q_omega(s, .) -> 5^N values over the joint observation ``s = (o_1, ..., o_N)``; joint
  index ``sum_i a_i 5^i`` (:mod:`sb3_mqlc.common.joint_actions`).
- Each has a target copy with its own features extractor; no layer is shared between the two.
- :func:`~sb3_mqlc.mqlc.arbitration.arbitrate` (Algorithm 1, execution) lives in ``arbitration.py``.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_mqlc.common.joint_actions import MAX_JOINT_ACTIONS, joint_action_table, n_joint_actions
from sb3_mqlc.common.spaces import agent_space, check_joint_spaces
from sb3_mqlc.common.torch_layers import HOriExtractor, MQLCExtractor
from sb3_mqlc.common.urgency import UrgencyConfig, urgency
from sb3_mqlc.mqlc.arbitration import ArbitrationResult, arbitrate, check_arbitration


class MQLCQNetwork(BasePolicy):
    """A Q network: features extractor, then ReLU -> (hidden layers) -> FC to one value per action.

    :param observation_space: ``Box(V, F)`` (individual) or ``Box(N, V, F)`` (global)
    :param action_space: ``Discrete(5)`` (individual) or ``Discrete(5^N)`` (global)
    :param features_extractor: its own extractor (never shared)
    :param features_dim: the extractor's output size (520 for the paper's network)
    :param net_arch: hidden layers between the features and the output (Table 2: none)
    :param activation_fn: activation of the hidden layers
    """

    action_space: spaces.Discrete
    q_net: nn.Sequential

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = False,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.net_arch = list(net_arch or [])
        self.activation_fn = activation_fn
        self.features_dim = features_dim
        self.q_net = nn.Sequential(
            nn.ReLU(), *create_mlp(features_dim, int(action_space.n), self.net_arch, activation_fn)
        )

    def forward(self, obs: PyTorchObs) -> th.Tensor:
        return self.q_net(self.extract_features(obs, self.features_extractor))

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self(observation).argmax(dim=1).reshape(-1)

    def forward_subset(self, obs: PyTorchObs, mask: th.Tensor) -> th.Tensor:
        """Q values only where ``mask`` ``(B, n_outputs)`` is true (``-inf`` elsewhere).

        Reads only the needed rows of the output layer: for the global head of ``dense``
        (5^5 = 3125 outputs) the arbiter needs at most 32, and the full layer (6.5 MB of weights)
        costs more in memory traffic than the rest of the network.
        """
        hidden = self.q_net[:-1](self.extract_features(obs, self.features_extractor))
        last = self.q_net[-1]
        assert isinstance(last, nn.Linear)
        rows, cols = mask.nonzero(as_tuple=True)
        values = (last.weight[cols] * hidden[rows]).sum(dim=-1) + last.bias[cols]
        out = th.full(mask.shape, -th.inf, dtype=values.dtype, device=values.device)
        out[rows, cols] = values
        return out

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            features_dim=self.features_dim,
            activation_fn=self.activation_fn,
            features_extractor=self.features_extractor,
        )
        return data


class MQLCPolicy(BasePolicy):
    """Individual and global Q networks (+ targets), two optimisers and the arbiter.

    :param observation_space: joint ``Box(N, V, F)``
    :param action_space: ``MultiDiscrete([5] * N)``
    :param lr_schedule: learning-rate schedule of the individual optimiser (the global one's
        rate is set by :class:`~sb3_mqlc.mqlc.MQLC` from ``global_learning_rate``)
    :param net_arch: hidden layers of the Q heads after the features (Table 2: none)
    :param activation_fn: activation of those hidden layers
    :param features_extractor_class: extractor of both networks (``MQLCExtractor``: h_sur, h_env,
        h_ori; ``HOriExtractor``: h_ori only)
    :param features_extractor_kwargs: its kwargs
    :param global_features_extractor_class: a different extractor for the global network (default:
        the same class)
    :param global_features_extractor_kwargs: its kwargs (default: ``features_extractor_kwargs``)
    :param normalize_images: unused (observations are not images)
    :param optimizer_class: optimiser of both networks
    :param optimizer_kwargs: its kwargs, excluding the learning rate
    :param arbitration: ``"priority" | "individual" | "global"`` (see :func:`arbitrate`)
    :param top_n: proposals of a low-priority agent (Table 3 context: 2)
    :param urgency_threshold: epsilon of Eq. 13
    :param urgency_kwargs: :class:`~sb3_mqlc.common.urgency.UrgencyConfig` fields (incl. alpha)
    :param max_joint_actions: bound on the global head's size
    """

    joint_table: th.Tensor  # (A^N, N) buffer: row j holds the agent actions of joint index j

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.MultiDiscrete,
        lr_schedule: Schedule,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        features_extractor_class: type[BaseFeaturesExtractor] = MQLCExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        global_features_extractor_class: type[BaseFeaturesExtractor] | None = None,
        global_features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = False,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        arbitration: str = "priority",
        top_n: int = 2,
        urgency_threshold: float = 1.0,
        urgency_kwargs: dict[str, Any] | None = None,
        max_joint_actions: int = MAX_JOINT_ACTIONS,
    ) -> None:
        self.n_agents, self.n_actions = check_joint_spaces(observation_space, action_space, max_joint_actions)
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class,
            features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            normalize_images=normalize_images,
        )
        self.net_arch = net_arch
        self.activation_fn = activation_fn
        self.global_features_extractor_class = global_features_extractor_class or features_extractor_class
        self.global_features_extractor_kwargs = (
            dict(global_features_extractor_kwargs)
            if global_features_extractor_kwargs is not None
            else dict(self.features_extractor_kwargs)
        )
        self.arbitration = arbitration
        self.top_n = top_n
        self.urgency_threshold = float(urgency_threshold)
        self.urgency_kwargs = urgency_kwargs or {}
        self.max_joint_actions = int(max_joint_actions)
        # exploration state, set by the algorithm (used only when deterministic=False)
        self.exploration_rate = 0.0
        self.temperature: float | None = None
        self.last_arbitration: ArbitrationResult | None = None
        self.last_urgency: th.Tensor | None = None

        self.agent_observation_space = agent_space(observation_space)
        self.joint_action_space = spaces.Discrete(n_joint_actions(self.n_agents, self.n_actions))
        self.register_buffer("joint_table", joint_action_table(self.n_agents, self.n_actions), persistent=False)
        self._build(lr_schedule)

    # --- arbitration settings (owned here; MQLC exposes them as aliases) ---------------------
    @property
    def arbitration(self) -> str:
        """``"priority" | "individual" | "global"`` (see :func:`arbitrate`); checked when set."""
        return self._arbitration

    @arbitration.setter
    def arbitration(self, value: str) -> None:
        self._arbitration = check_arbitration(value)

    @property
    def top_n(self) -> int:
        """Proposals of a low-priority agent, in ``[1, n_actions]``; checked when set."""
        return self._top_n

    @top_n.setter
    def top_n(self, value: int) -> None:
        if not 1 <= int(value) <= self.n_actions:
            raise ValueError(f"top_n must be in [1, {self.n_actions}], got {value!r}")
        self._top_n = int(value)

    @property
    def urgency_kwargs(self) -> dict[str, Any]:
        """The :class:`~sb3_mqlc.common.urgency.UrgencyConfig` fields given; setting them rebuilds
        :attr:`urgency_config` (and so validates them)."""
        return dict(self._urgency_kwargs)

    @urgency_kwargs.setter
    def urgency_kwargs(self, value: dict[str, Any]) -> None:
        self.urgency_config = UrgencyConfig(**value)
        self._urgency_kwargs = dict(value)

    # --- networks --------------------------------------------------------------------------------
    def _build(self, lr_schedule: Schedule) -> None:
        self.individual_q = self.make_individual_q()
        self.individual_q_target = self.make_individual_q()
        self.individual_q_target.load_state_dict(self.individual_q.state_dict())
        self.individual_q_target.set_training_mode(False)
        self.global_q = self.make_global_q()
        self.global_q_target = self.make_global_q()
        self.global_q_target.load_state_dict(self.global_q.state_dict())
        self.global_q_target.set_training_mode(False)
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.individual_q.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
        self.global_optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.global_q.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _make_q(self, obs_space, act_space, extractor_class, extractor_kwargs) -> MQLCQNetwork:
        extractor = extractor_class(obs_space, **extractor_kwargs)
        return MQLCQNetwork(
            obs_space,
            act_space,
            extractor,
            extractor.features_dim,
            self.net_arch,
            self.activation_fn,
            normalize_images=self.normalize_images,
        ).to(self.device)

    def make_individual_q(self) -> MQLCQNetwork:
        """A fresh individual network (its own extractor) over one agent's ``(V, F)`` observation."""
        return self._make_q(
            self.agent_observation_space,
            spaces.Discrete(self.n_actions),
            self.features_extractor_class,
            self.features_extractor_kwargs,
        )

    def make_global_q(self) -> MQLCQNetwork:
        """A fresh global network (its own extractor) over the joint ``(N, V, F)`` observation."""
        return self._make_q(
            self.observation_space,
            self.joint_action_space,
            self.global_features_extractor_class,
            self.global_features_extractor_kwargs,
        )

    def individual_q_values(self, obs: th.Tensor, target: bool = False) -> th.Tensor:
        """``(B, N, A)`` Q_theta (or its target) of every agent's observation in ``(B, N, V, F)``."""
        net = self.individual_q_target if target else self.individual_q
        batch = obs.shape[0]
        return net(obs.reshape(batch * self.n_agents, *obs.shape[2:])).reshape(batch, self.n_agents, -1)

    def urgency(self, obs: th.Tensor) -> th.Tensor:
        """``(B, N)`` urgency (Eq. 14) of every agent."""
        return urgency(obs, self.urgency_config)

    # --- acting ----------------------------------------------------------------------------------
    def forward(self, obs: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, obs: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        assert isinstance(obs, th.Tensor)
        obs = obs.float()
        urgency_values = self.urgency(obs)
        result = arbitrate(
            self.individual_q_values(obs),
            urgency_values,
            None if self.arbitration == "individual" else partial(self._global_q_values, obs),
            arbitration=self.arbitration,
            top_n=self.top_n,
            urgency_threshold=self.urgency_threshold,
            exploration_rate=0.0 if deterministic else self.exploration_rate,
            temperature=None if deterministic else self.temperature,
            joint_table=self.joint_table,
        )
        self.last_arbitration, self.last_urgency = result, urgency_values
        return result.actions

    def _global_q_values(self, obs: th.Tensor, allowed: th.Tensor) -> th.Tensor:
        """Q_omega where ``allowed``: only those output rows when they are few, else the full head."""
        if 4 * int(allowed.sum()) < allowed.numel():
            return self.global_q.forward_subset(obs, allowed)
        return self.global_q(obs)

    def set_training_mode(self, mode: bool) -> None:
        self.individual_q.set_training_mode(mode)
        self.global_q.set_training_mode(mode)
        self.training = mode

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
            lr_schedule=self._dummy_schedule,
            optimizer_class=self.optimizer_class,
            optimizer_kwargs=self.optimizer_kwargs,
            features_extractor_class=self.features_extractor_class,
            features_extractor_kwargs=self.features_extractor_kwargs,
            global_features_extractor_class=self.global_features_extractor_class,
            global_features_extractor_kwargs=self.global_features_extractor_kwargs,
            arbitration=self.arbitration,
            top_n=self.top_n,
            urgency_threshold=self.urgency_threshold,
            urgency_kwargs=self.urgency_kwargs,
            max_joint_actions=self.max_joint_actions,
        )
        return data


MultiAgentHighwayPolicy = MQLCPolicy
"""The paper's networks: h_sur + h_env + h_ori for both Q networks (alias ``"MultiAgentHighway"``)."""


class MlpPolicy(MQLCPolicy):
    """The ablation without h_sur and h_env: both networks read the flattened observation only
    (alias ``"MlpPolicy"``; QCOMBO's network). Same parameters as :class:`MQLCPolicy`."""

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.MultiDiscrete,
        lr_schedule: Schedule,
        features_extractor_class: type[BaseFeaturesExtractor] = HOriExtractor,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            features_extractor_class=features_extractor_class,
            **kwargs,
        )
