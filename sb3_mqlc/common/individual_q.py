"""The individual-Q pieces MQLC, QCOMBO, VDN and QMIX share.

- :class:`ExtractorQNetwork` / :class:`MQLCQNetwork`: a Q network on its own features extractor
  (features -> ReLU -> FC to one value per action): the individual Q_theta(o_i, .) of every
  algorithm and MQLC's 5^N-output global head.
- :class:`IndividualQPolicy`: the joint-space check, the shared individual network (parameter
  sharing), online / target pairs and training mode.
- :func:`agent_action_scores`: each agent's action scores under greedy, epsilon-greedy or
  Boltzmann selection (the per-agent step of Algorithm 1, and VDN's / QMIX's action choice).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar, TypeVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from torch import nn

from sb3_mqlc.common.spaces import agent_space, check_joint_spaces

ModuleT = TypeVar("ModuleT", bound=nn.Module)


class ExtractorQNetwork(BasePolicy):
    """A Q network on its own features extractor: the construction and saved parameters that
    :class:`MQLCQNetwork` and :class:`JointActionQNetwork` share.

    :param observation_space: the network's observation space
    :param action_space: the network's action space
    :param features_extractor: its own extractor (never shared)
    :param features_dim: the extractor's output size
    :param net_arch: hidden layers after the features
    :param activation_fn: activation of the hidden layers
    :param normalize_images: unused (observations are not images)
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module],
        normalize_images: bool = False,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.net_arch = net_arch
        self.activation_fn = activation_fn
        self.features_dim = features_dim

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            features_dim=self.features_dim,
            activation_fn=self.activation_fn,
            features_extractor=self.features_extractor,
        )
        return data


class MQLCQNetwork(ExtractorQNetwork):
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
            observation_space,
            action_space,
            features_extractor,
            features_dim,
            list(net_arch or []),
            activation_fn,
            normalize_images,
        )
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
        hidden, last = self._hidden_and_output_layer(obs)
        rows, cols = mask.nonzero(as_tuple=True)
        values = (last.weight[cols] * hidden[rows]).sum(dim=-1) + last.bias[cols]
        out = th.full(mask.shape, -th.inf, dtype=values.dtype, device=values.device)
        out[rows, cols] = values
        return out

    def forward_at(self, obs: PyTorchObs, index: th.Tensor) -> th.Tensor:
        """``(B, 1)`` Q value of output ``index[b]`` for each sample: ``forward(obs).gather(1, index)``
        with only those rows of the output layer (the loss needs one joint action of 5^N per sample).

        :param obs: a batch of observations
        :param index: ``(B,)`` or ``(B, 1)`` output indices
        """
        hidden, last = self._hidden_and_output_layer(obs)
        index = index.reshape(-1)
        return ((last.weight[index] * hidden).sum(dim=-1) + last.bias[index]).unsqueeze(1)

    def _hidden_and_output_layer(self, obs: PyTorchObs) -> tuple[th.Tensor, nn.Linear]:
        """The input of the output layer, and that layer (to read some of its rows only)."""
        hidden = self.q_net[:-1](self.extract_features(obs, self.features_extractor))
        last = self.q_net[-1]
        assert isinstance(last, nn.Linear)
        return hidden, last


class IndividualQPolicy(BasePolicy):
    """What every policy with a shared individual network needs (MQLC's, VDN's, QMIX's): the
    joint-space check, the individual network's construction, online / target pairs, training
    mode and the saved constructor parameters. Subclasses build ``individual_q`` /
    ``individual_q_target`` (:meth:`make_individual_q`, :meth:`online_and_target`) and the
    networks in :attr:`trained_networks`, and implement ``_predict``.

    :param observation_space: joint ``Box(N, V, F)``
    :param action_space: ``MultiDiscrete([5] * N)``
    :param joint_action_bound: largest allowed ``5^N`` (``None``: no bound)
    :param net_arch: hidden layers of the Q heads after the features
    :param activation_fn: activation of those hidden layers
    :param features_extractor_class: extractor of the individual network
    :param features_extractor_kwargs: its kwargs
    :param normalize_images: unused (observations are not images)
    :param optimizer_class: the optimiser class
    :param optimizer_kwargs: its kwargs, excluding the learning rate
    """

    trained_networks: ClassVar[tuple[str, ...]] = ("individual_q",)
    """The online networks that ``set_training_mode`` switches (targets stay in eval mode)."""
    individual_q: MQLCQNetwork
    individual_q_target: MQLCQNetwork

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.MultiDiscrete,
        joint_action_bound: int | None,
        net_arch: list[int] | None,
        activation_fn: type[nn.Module],
        features_extractor_class: type[BaseFeaturesExtractor],
        features_extractor_kwargs: dict[str, Any] | None,
        normalize_images: bool,
        optimizer_class: type[th.optim.Optimizer],
        optimizer_kwargs: dict[str, Any] | None,
    ) -> None:
        self.n_agents, self.n_actions = check_joint_spaces(observation_space, action_space, joint_action_bound)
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
        self.agent_observation_space = agent_space(observation_space)
        self.exploration_rate = 0.0  # epsilon, set by the algorithm (used only when deterministic=False)

    @staticmethod
    def online_and_target(make: Callable[[], ModuleT]) -> tuple[ModuleT, ModuleT]:
        """Two fresh networks from ``make``, the second a copy of the first in eval mode (the target)."""
        online, target = make(), make()
        target.load_state_dict(online.state_dict())
        target.train(False)
        return online, target

    def _make_q(
        self,
        obs_space: spaces.Space,
        act_space: spaces.Discrete,
        extractor_class: type[BaseFeaturesExtractor],
        extractor_kwargs: dict[str, Any],
    ) -> MQLCQNetwork:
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

    def individual_q_values(self, obs: th.Tensor, target: bool = False) -> th.Tensor:
        """``(B, N, A)`` Q_theta (or its target) of every agent's observation in ``(B, N, V, F)``."""
        net = self.individual_q_target if target else self.individual_q
        batch = obs.shape[0]
        return net(obs.reshape(batch * self.n_agents, *obs.shape[2:])).reshape(batch, self.n_agents, -1)

    def forward(self, obs: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def set_training_mode(self, mode: bool) -> None:
        nets = tuple(getattr(self, name) for name in self.trained_networks)
        # SB3 calls this before every predict: nn.Module.train() walks and re-sets every submodule
        # (~1.7 ms per call for MQLC's networks), so only do it where some module is in the other
        # mode. Even the walk of `modules()` costs ~0.5 ms on a busy core, so the flat list of the
        # networks' modules is kept, and rebuilt when a network is replaced (e.g. a new global Q).
        key = tuple(map(id, nets))
        if getattr(self, "_mode_cache_key", None) != key:
            self._mode_cache_key = key
            self._mode_cache_modules = tuple(m for net in nets for m in net.modules())
        if self.training != mode or any(m.training != mode for m in self._mode_cache_modules):
            for net in nets:
                net.train(mode)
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
        )
        return data


def agent_action_scores(
    individual_q: th.Tensor, exploration_rate: float, temperature: float | None
) -> tuple[th.Tensor, th.Tensor, bool]:
    """Each agent's action scores and who explores: ``(scores, explore, boltzmann)``.

    Greedy: the Q values. With ``temperature`` > 0: ``Q / T + Gumbel`` noise (the top-k of the
    scores is a sample without replacement from ``softmax(Q / T)``). Otherwise, with probability
    ``exploration_rate`` per agent (SB3's epsilon), uniform random scores.

    :param individual_q: ``(B, N, A)`` Q_theta of each agent's observation
    :param exploration_rate: epsilon (0: greedy)
    :param temperature: Boltzmann temperature (``None``: epsilon-greedy / greedy)
    """
    batch, n_agents, _ = individual_q.shape
    device = individual_q.device
    boltzmann = temperature is not None and temperature > 0
    explore = th.zeros(batch, n_agents, dtype=th.bool, device=device)
    if boltzmann:
        assert temperature is not None
        scores = individual_q / temperature + gumbel_noise(individual_q.shape, device)
    else:
        scores = individual_q
        if exploration_rate > 0:
            explore = th.rand(batch, n_agents, device=device) < exploration_rate
            scores = th.where(explore.unsqueeze(-1), th.rand(scores.shape, device=device), scores)
    return scores, explore, boltzmann


def gumbel_noise(shape: th.Size, device: th.device) -> th.Tensor:
    """Standard Gumbel samples ``-log(-log(U))`` of ``shape`` (U clamped away from 0 and 1)."""
    uniform = th.rand(shape, device=device).clamp(1e-10, 1.0 - 1e-7)
    return -th.log(-th.log(uniform))
