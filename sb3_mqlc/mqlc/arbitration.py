"""Algorithm 1 of the paper (execution): the priority-gated choice of the joint action.

:func:`arbitrate` is the one place of the arbitration rule; ``MQLCPolicy._predict`` and the
algorithm's exploration during collection both call it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import torch as th
from torch import nn

from sb3_mqlc.common.joint_actions import joint_action_table

ARBITRATION_MODES = ("priority", "individual", "global")
"""``priority``: MQLC (Algorithm 1); ``individual``: each agent acts on Q_theta (QCOMBO);
``global``: argmax of Q_omega over all joint actions (no priority)."""


def check_arbitration(arbitration: str) -> str:
    """Return ``arbitration`` if it is one of :data:`ARBITRATION_MODES`, else raise ``ValueError``.

    The one check of the mode: :func:`arbitrate` and ``MQLCPolicy.arbitration`` (and through it
    ``MQLC(arbitration=...)`` and ``MQLC.set_arbitration``) call it.
    """
    if arbitration not in ARBITRATION_MODES:
        raise ValueError(f"arbitration must be one of {ARBITRATION_MODES}, got {arbitration!r}")
    return arbitration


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
    global_q: th.Tensor | Callable[[th.Tensor], th.Tensor] | None,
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
    check_arbitration(arbitration)
    batch, n_agents, n_actions = individual_q.shape
    device = individual_q.device
    high = urgency_values > urgency_threshold
    boltzmann = temperature is not None and temperature > 0
    temperature = float(temperature) if temperature is not None else 1.0  # used only when boltzmann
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
