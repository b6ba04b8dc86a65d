"""MQLC policies: the individual and global Q networks and the priority-gated arbiter.

- Individual Q_theta(o_i, .) -> 5 values, one network shared by all agents (parameter sharing).
- Global Q_omega(s, .) -> 5^N values over the joint observation ``s = (o_1, ..., o_N)``; joint
  index ``sum_i a_i 5^i`` (:mod:`sb3_mqlc.common.joint_actions`).
- Each has a target copy with its own features extractor; no layer is shared between the two.
- :func:`arbitrate` is the paper's Algorithm 1 (execution), used by ``predict`` and by collection.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_mqlc.common.joint_actions import MAX_JOINT_ACTIONS, joint_action_table, n_joint_actions
from sb3_mqlc.common.torch_layers import HOriExtractor, MQLCExtractor
from sb3_mqlc.common.urgency import UrgencyConfig, urgency

ARBITRATION_MODES = ("priority", "individual", "global")
"""``priority``: MQLC (Algorithm 1); ``individual``: each agent acts on Q_theta (QCOMBO);
``global``: argmax of Q_omega over all joint actions (no priority)."""


def check_joint_spaces(
    observation_space: spaces.Space, action_space: spaces.Space, max_joint_actions: int = MAX_JOINT_ACTIONS
) -> tuple[int, int]:
    """Validate a multi-agent env's spaces for MQLC and return ``(n_agents, n_actions)``.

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
    if size > max_joint_actions:
        raise ValueError(
            f"the global Q head would have {n_actions}^{n_agents} = {size} outputs, above the bound "
            f"max_joint_actions={max_joint_actions} (e.g. at most 6 agents with 5 actions); "
            "use fewer agents or raise max_joint_actions"
        )
    return n_agents, n_actions


class ArbitrationResult(NamedTuple):
    """What :func:`arbitrate` decided, per env in the batch.

    :param actions: ``(B, N)`` executed joint action
    :param high_priority: ``(B, N)`` agents with urgency above the threshold
    :param candidates: ``(B, N, A)`` the actions each agent proposed to the global Q
    """

    actions: th.Tensor
    high_priority: th.Tensor
    candidates: th.Tensor


def arbitrate(
    individual_q: th.Tensor,
    urgency_values: th.Tensor,
    global_q: th.Tensor | Callable[[], th.Tensor] | None,
    *,
    arbitration: str = "priority",
    top_n: int = 2,
    urgency_threshold: float = 1.0,
    exploration_rate: float = 0.0,
    temperature: float | None = None,
    joint_table: th.Tensor | None = None,
) -> ArbitrationResult:
    """Algorithm 1: priority-gated choice of the joint action, vectorised over a batch of envs.

    Each agent ranks its actions by a score: ``Q_theta`` when greedy; with ``temperature`` set,
    ``Q_theta / T + Gumbel`` noise (so its top-k is a sample without replacement from
    ``softmax(Q_theta / T)``, Boltzmann exploration); otherwise, with probability
    ``exploration_rate`` (SB3's epsilon), uniform random scores. Then, per mode:

    - ``"priority"``: a high-priority agent (urgency > threshold) proposes its best action, a
      low-priority one its top ``top_n``; the global Q scores every joint action of the Cartesian
      product of the proposals and the best one is executed (greedy).
    - ``"individual"``: every agent executes its best-scored action; the global Q is not used.
    - ``"global"``: every agent proposes all actions (argmax of Q_omega over all joint actions);
      under exploration an exploring agent proposes only its sampled action (epsilon: a uniform
      one; Boltzmann: the joint action is sampled from ``softmax(Q_omega / T)`` instead).

    :param individual_q: ``(B, N, A)`` Q_theta of each agent's observation
    :param urgency_values: ``(B, N)`` urgency (Eq. 14)
    :param global_q: ``(B, A^N)`` Q_omega; or a callable ``f(allowed)`` computing it on demand,
        given the ``(B, A^N)`` mask of the joint actions in the product (it need only be right
        where ``allowed`` is true); or ``None`` (only for ``"individual"``)
    :param arbitration: ``"priority" | "individual" | "global"``
    :param top_n: proposals of a low-priority agent
    :param urgency_threshold: epsilon of Eq. 13
    :param exploration_rate: probability that an agent explores (epsilon-greedy); 0 when greedy
    :param temperature: Boltzmann temperature; ``None`` for epsilon-greedy / greedy
    :param joint_table: ``(A^N, N)`` from :func:`joint_action_table` (built if ``None``)
    """
    if arbitration not in ARBITRATION_MODES:
        raise ValueError(f"arbitration must be one of {ARBITRATION_MODES}, got {arbitration!r}")
    batch, n_agents, n_actions = individual_q.shape
    device = individual_q.device
    high = urgency_values > urgency_threshold
    boltzmann = temperature is not None and temperature > 0
    explore = th.zeros(batch, n_agents, dtype=th.bool, device=device)
    if boltzmann:
        scores = individual_q / temperature + _gumbel(individual_q.shape, device)
    else:
        scores = individual_q
        if exploration_rate > 0:
            explore = th.rand(batch, n_agents, device=device) < exploration_rate
            scores = th.where(explore.unsqueeze(-1), th.rand(scores.shape, device=device), scores)

    if arbitration == "individual":
        actions = scores.argmax(dim=-1)
        candidates = nn.functional.one_hot(actions, n_actions).bool()
        return ArbitrationResult(actions, high, candidates)

    if joint_table is None:
        joint_table = joint_action_table(n_agents, n_actions, device)
    if arbitration == "priority":
        ranks = scores.argsort(dim=-1, descending=True).argsort(dim=-1)  # 0 = best
        k = th.where(high, 1, int(top_n)).unsqueeze(-1)
        candidates = ranks < k
    elif boltzmann:
        candidates = th.ones_like(scores, dtype=th.bool)
    else:
        candidates = th.where(
            explore.unsqueeze(-1),
            nn.functional.one_hot(scores.argmax(dim=-1), n_actions).bool(),
            th.ones_like(scores, dtype=th.bool),
        )

    agent_index = th.arange(n_agents, device=device).unsqueeze(0)
    allowed = candidates[:, agent_index, joint_table].all(dim=-1)  # (B, A^N): in the product?
    q_joint = global_q(allowed) if callable(global_q) else global_q
    if q_joint is None:
        raise ValueError(f"arbitration={arbitration!r} needs the global Q values")
    if arbitration == "global" and boltzmann:
        q_joint = q_joint / temperature + _gumbel(q_joint.shape, device)
    best = q_joint.masked_fill(~allowed, -th.inf).argmax(dim=-1)
    return ArbitrationResult(joint_table[best], high, candidates)


def _gumbel(shape: th.Size, device: th.device) -> th.Tensor:
    uniform = th.rand(shape, device=device).clamp(1e-10, 1.0 - 1e-7)
    return -th.log(-th.log(uniform))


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
        rows, cols = mask.nonzero(as_tuple=True)
        values = (last.weight[cols] * hidden[rows]).sum(dim=-1) + last.bias[cols]
        out = th.full(mask.shape, -th.inf, dtype=values.dtype, device=values.device)
        out[rows, cols] = values
        return out

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch, features_dim=self.features_dim, activation_fn=self.activation_fn,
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
        if arbitration not in ARBITRATION_MODES:
            raise ValueError(f"arbitration must be one of {ARBITRATION_MODES}, got {arbitration!r}")
        if not 1 <= int(top_n) <= self.n_actions:
            raise ValueError(f"top_n must be in [1, {self.n_actions}], got {top_n!r}")
        self.net_arch = net_arch
        self.activation_fn = activation_fn
        self.global_features_extractor_class = global_features_extractor_class or features_extractor_class
        self.global_features_extractor_kwargs = (
            dict(global_features_extractor_kwargs)
            if global_features_extractor_kwargs is not None
            else dict(self.features_extractor_kwargs)
        )
        self.arbitration = arbitration
        self.top_n = int(top_n)
        self.urgency_threshold = float(urgency_threshold)
        self.urgency_kwargs = dict(urgency_kwargs or {})
        self.urgency_config = UrgencyConfig(**self.urgency_kwargs)
        self.max_joint_actions = int(max_joint_actions)
        # exploration state, set by the algorithm (used only when deterministic=False)
        self.exploration_rate = 0.0
        self.temperature: float | None = None
        self.last_arbitration: ArbitrationResult | None = None
        self.last_urgency: th.Tensor | None = None

        low, high = np.asarray(observation_space.low), np.asarray(observation_space.high)
        self.agent_observation_space = spaces.Box(low[0], high[0], dtype=observation_space.dtype)
        self.joint_action_space = spaces.Discrete(n_joint_actions(self.n_agents, self.n_actions))
        self.register_buffer(
            "joint_table", joint_action_table(self.n_agents, self.n_actions), persistent=False
        )
        self._build(lr_schedule)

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
            obs_space, act_space, extractor, extractor.features_dim, self.net_arch, self.activation_fn,
            normalize_images=self.normalize_images,
        ).to(self.device)

    def make_individual_q(self) -> MQLCQNetwork:
        """A fresh individual network (its own extractor) over one agent's ``(V, F)`` observation."""
        return self._make_q(
            self.agent_observation_space, spaces.Discrete(self.n_actions),
            self.features_extractor_class, self.features_extractor_kwargs,
        )

    def make_global_q(self) -> MQLCQNetwork:
        """A fresh global network (its own extractor) over the joint ``(N, V, F)`` observation."""
        return self._make_q(
            self.observation_space, self.joint_action_space,
            self.global_features_extractor_class, self.global_features_extractor_kwargs,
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
            None if self.arbitration == "individual" else (lambda allowed: self._global_q_values(obs, allowed)),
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
        *args: Any,
        features_extractor_class: type[BaseFeaturesExtractor] = HOriExtractor,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            observation_space, action_space, lr_schedule, *args,
            features_extractor_class=features_extractor_class, **kwargs,
        )
