"""QMIX policies: VDN's policy with the monotonic mixing network of Rashid et al. (2018).

``Q_tot = elu(q W_1(s) + b_1(s)) W_2(s) + V(s)`` with ``q = (Q_1, ..., Q_N)``; the weights
``W_1, W_2`` are the absolute values of hypernetworks of the state (so ``dQ_tot / dQ_i >= 0``: the
argmax of every Q_i is the argmax of Q_tot), the biases ``b_1`` a linear hypernetwork and ``V`` a
2-layer one. The state is the flattened joint observation. As PyMARL's ``QMixer``
(``hypernet_layers = 2``).
"""

from __future__ import annotations

import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_mqlc.vdn.policies import MlpPolicy as VDNMlpPolicy
from sb3_mqlc.vdn.policies import VDNPolicy


class QMixer(nn.Module):
    """QMIX's monotonic mixing network over N agent values, conditioned on the state.

    :param n_agents: N
    :param state_dim: size of the flattened state
    :param embed_dim: width of the mixing layer (PyMARL: 32)
    :param hypernet_embed: hidden width of the weight hypernetworks (PyMARL: 64)
    """

    def __init__(self, n_agents: int, state_dim: int, embed_dim: int = 32, hypernet_embed: int = 64) -> None:
        super().__init__()
        for name, value in (("embed_dim", embed_dim), ("hypernet_embed", hypernet_embed)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"QMixer {name} must be a positive integer, got {value!r}")
        self.n_agents, self.state_dim, self.embed_dim = n_agents, state_dim, embed_dim
        self.hyper_w_1 = nn.Sequential(
            nn.Linear(state_dim, hypernet_embed), nn.ReLU(), nn.Linear(hypernet_embed, embed_dim * n_agents)
        )
        self.hyper_w_final = nn.Sequential(
            nn.Linear(state_dim, hypernet_embed), nn.ReLU(), nn.Linear(hypernet_embed, embed_dim)
        )
        self.hyper_b_1 = nn.Linear(state_dim, embed_dim)
        self.V = nn.Sequential(nn.Linear(state_dim, embed_dim), nn.ReLU(), nn.Linear(embed_dim, 1))

    def forward(self, agent_qs: th.Tensor, state: th.Tensor) -> th.Tensor:
        """``(B, 1)`` Q_tot of ``(B, N)`` agent values and the ``(B, state_dim)`` state."""
        batch = agent_qs.shape[0]
        w_1 = self.hyper_w_1(state).abs().view(batch, self.n_agents, self.embed_dim)
        b_1 = self.hyper_b_1(state).view(batch, 1, self.embed_dim)
        hidden = F.elu(th.bmm(agent_qs.view(batch, 1, self.n_agents), w_1) + b_1)  # (B, 1, embed)
        w_final = self.hyper_w_final(state).abs().view(batch, self.embed_dim, 1)
        return (th.bmm(hidden, w_final) + self.V(state).view(batch, 1, 1)).view(batch, 1)


class QMIXPolicy(VDNPolicy):
    """:class:`~sb3_mqlc.vdn.policies.VDNPolicy` with :class:`QMixer` (``mixer_kwargs``:
    ``embed_dim``, ``hypernet_embed``). Alias ``"MultiAgentHighway"`` (MQLC's extractor)."""

    mixer_class_default = QMixer


MultiAgentHighwayPolicy = QMIXPolicy
"""MQLC's individual network (h_sur + h_env + h_ori) with QMIX's mixer (alias ``"MultiAgentHighway"``)."""


class MlpPolicy(VDNMlpPolicy):
    """The individual network over the flattened observation only (h_ori; alias ``"MlpPolicy"``)."""

    mixer_class_default = QMixer
