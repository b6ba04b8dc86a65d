"""Algorithm 1 of the paper (execution): the priority-gated choice of the joint action.

:func:`arbitrate` is the one place of the arbitration rule; ``MQLCPolicy._predict`` and the
algorithm's exploration during collection both call it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import torch as th
from torch import nn

from sb3_mqlc.common.individual_q import agent_action_scores, gumbel_noise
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
    scores, explore, boltzmann = agent_action_scores(individual_q, exploration_rate, temperature)

    if arbitration == "individual":
        actions = scores.argmax(dim=-1)
        candidates = nn.functional.one_hot(actions, n_actions).bool()
        return ArbitrationResult(actions, high, candidates)

    if joint_table is None:
        joint_table = joint_action_table(n_agents, n_actions, device)
    candidates = _proposals(scores, high, explore, arbitration, top_n, boltzmann)
    agent_index = th.arange(n_agents, device=device).unsqueeze(0)
    allowed = candidates[:, agent_index, joint_table].all(dim=-1)  # (B, A^N): in the product?
    q_joint = global_q(allowed) if callable(global_q) else global_q
    if q_joint is None:
        raise ValueError(f"arbitration={arbitration!r} needs the global Q values")
    if arbitration == "global" and boltzmann:
        assert temperature is not None
        q_joint = q_joint / temperature + gumbel_noise(q_joint.shape, device)
    best = q_joint.masked_fill(~allowed, -th.inf).argmax(dim=-1)
    return ArbitrationResult(joint_table[best], high, candidates)


def _proposals(
    scores: th.Tensor, high: th.Tensor, explore: th.Tensor, arbitration: str, top_n: int, boltzmann: bool
) -> th.Tensor:
    """``(B, N, A)`` bool: the actions each agent proposes to the global Q (``"priority"``/``"global"``)."""
    if arbitration == "priority":
        ranks = scores.argsort(dim=-1, descending=True).argsort(dim=-1)  # 0 = best
        k = th.where(high, 1, int(top_n)).unsqueeze(-1)
        return ranks < k
    if boltzmann:
        return th.ones_like(scores, dtype=th.bool)
    return th.where(
        explore.unsqueeze(-1),
        nn.functional.one_hot(scores.argmax(dim=-1), scores.shape[-1]).bool(),
        th.ones_like(scores, dtype=th.bool),
    )


DEFAULT_MAX_CANDIDATES = 1024
"""Default cap on the joint actions :func:`arbitrate_candidates` scores per env (2^10: ten
low-priority agents proposing their top 2)."""


def cap_proposals(
    candidates: th.Tensor, scores: th.Tensor, urgency_values: th.Tensor, max_candidates: int
) -> th.Tensor:
    """Shrink the proposals so that their Cartesian product has at most ``max_candidates`` joint actions.

    Rule (per env): agents are visited from the least to the most urgent; an agent keeps all its
    proposals while the running product stays within ``max_candidates``, otherwise it proposes only
    its best-scored one. Less urgent agents are the ones MQLC lets yield (Algorithm 1 gives them
    top-n proposals), so they keep their choices longest; the most urgent lose them first.

    :param candidates: ``(B, N, A)`` bool proposals
    :param scores: ``(B, N, A)`` the agents' action scores (the best is kept)
    :param urgency_values: ``(B, N)``
    :param max_candidates: the cap (>= 1)
    """
    counts = candidates.sum(dim=-1)  # (B, N)
    if bool((counts.double().log().sum(dim=-1) <= float(np.log(max_candidates)) + 1e-9).all()):
        return candidates
    out = candidates.clone()
    best = nn.functional.one_hot(scores.masked_fill(~candidates, -th.inf).argmax(dim=-1), scores.shape[-1]).bool()
    order = urgency_values.argsort(dim=-1, stable=True)  # least urgent first
    for b in range(candidates.shape[0]):
        product = 1
        for i in order[b].tolist():
            k = int(counts[b, i])
            if product * k <= max_candidates:
                product *= k
            else:
                out[b, i] = best[b, i]
    return out


def arbitrate_candidates(
    individual_q: th.Tensor,
    urgency_values: th.Tensor,
    score_joint_actions: Callable[[th.Tensor, th.Tensor], th.Tensor] | None,
    *,
    arbitration: str = "priority",
    top_n: int = 2,
    urgency_threshold: float = 1.0,
    exploration_rate: float = 0.0,
    temperature: float | None = None,
    max_candidates: int = DEFAULT_MAX_CANDIDATES,
) -> ArbitrationResult:
    """Algorithm 1 for a global Q that scores given joint actions (``Q_omega(s, a)``), at any N.

    The proposals are :func:`arbitrate`'s (same scores, same exploration); instead of masking a
    ``(B, A^N)`` table, the Cartesian product of the proposals is enumerated (at most
    ``max_candidates`` per env, :func:`cap_proposals`) and scored by ``score_joint_actions``; its
    best (Boltzmann-sampled for ``"global"`` with a temperature) is executed. With no cap reached the
    result equals :func:`arbitrate` given the same Q values.

    :param individual_q: ``(B, N, A)`` Q_theta of each agent's observation
    :param urgency_values: ``(B, N)`` urgency (Eq. 14)
    :param score_joint_actions: ``f(env_index (M,), joint_actions (M, N)) -> (M,)`` Q_omega of
        joint action ``joint_actions[m]`` in env ``env_index[m]``; ``None`` only for ``"individual"``
    :param max_candidates: cap on the joint actions scored per env
    """
    check_arbitration(arbitration)
    if max_candidates < 1:
        raise ValueError(f"max_candidates must be >= 1, got {max_candidates!r}")
    batch, n_agents, n_actions = individual_q.shape
    high = urgency_values > urgency_threshold
    scores, explore, boltzmann = agent_action_scores(individual_q, exploration_rate, temperature)
    if arbitration == "individual":
        actions = scores.argmax(dim=-1)
        return ArbitrationResult(actions, high, nn.functional.one_hot(actions, n_actions).bool())
    if score_joint_actions is None:
        raise ValueError(f"arbitration={arbitration!r} needs the global Q values")
    candidates = _proposals(scores, high, explore, arbitration, top_n, boltzmann)
    candidates = cap_proposals(candidates, scores, urgency_values, max_candidates)
    env_index, joint_actions = candidate_product(candidates)
    q_joint = score_joint_actions(env_index, joint_actions)
    if arbitration == "global" and boltzmann:
        assert temperature is not None
        q_joint = q_joint / temperature + gumbel_noise(q_joint.shape, q_joint.device)
    actions = th.empty(batch, n_agents, dtype=th.long, device=individual_q.device)
    for b in range(batch):
        rows = (env_index == b).nonzero(as_tuple=True)[0]
        actions[b] = joint_actions[rows[q_joint[rows].argmax()]]
    return ArbitrationResult(actions, high, candidates)


def candidate_product(candidates: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """The Cartesian product of the proposals of every env, stacked.

    :param candidates: ``(B, N, A)`` bool, at least one true per agent
    :return: ``env_index (M,)`` and ``joint_actions (M, N)``, env by env, agent 0's action varying
        slowest within an env
    """
    index, products = [], []
    for b in range(candidates.shape[0]):
        lists = [row.nonzero(as_tuple=True)[0] for row in candidates[b]]
        combos = th.cartesian_prod(*lists) if len(lists) > 1 else lists[0].unsqueeze(-1)
        products.append(combos.reshape(-1, len(lists)))
        index.append(th.full((products[-1].shape[0],), b, dtype=th.long, device=candidates.device))
    return th.cat(index), th.cat(products)
