"""Double DQN (van Hasselt et al. 2016): SB3's DQN with the online-argmax target.

The only change to :class:`stable_baselines3.DQN` is the TD target: the next action is chosen by
the *online* network and evaluated by the *target* network,
``y = r + gamma * Q_target(s', argmax_a Q_online(s', a))``, which removes DQN's max-operator
overestimation. Everything else (policies, buffers, callbacks, save/load) is SB3's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_mqlc.baselines.dqn import BGAP_DQN_KWARGS
from sb3_mqlc.common.validation import check_off_policy_kwargs
from sb3_mqlc.envs.wrappers import AgentVecEnv


def double_q_target(q_online_next: th.Tensor, q_target_next: th.Tensor) -> th.Tensor:
    """``Q_target(s', argmax_a Q_online(s', a))`` as a ``(batch, 1)`` tensor."""
    best = q_online_next.argmax(dim=1, keepdim=True)
    return th.gather(q_target_next, dim=1, index=best)


class DoubleDQN(DQN):
    """SB3 ``DQN`` whose TD target uses the online network's argmax (Double DQN)."""

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)

        losses = []
        for _ in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = getattr(replay_data, "discounts", None)
            discounts = discounts if discounts is not None else self.gamma

            with th.no_grad():
                next_q = double_q_target(
                    self.q_net(replay_data.next_observations), self.q_net_target(replay_data.next_observations)
                )
                target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q

            current_q_values = th.gather(self.q_net(replay_data.observations), dim=1, index=replay_data.actions.long())
            loss = F.smooth_l1_loss(current_q_values, target_q_values)
            losses.append(loss.item())

            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))


def make_double_dqn(joint_venv: VecEnv, seed: int = 0, verbose: int = 0, **overrides: Any) -> DoubleDQN:
    """:class:`DoubleDQN` with B-GAP's DQN settings, one network shared by every agent (AgentVecEnv)."""
    kwargs = {**BGAP_DQN_KWARGS, **overrides}
    check_off_policy_kwargs({**kwargs, "seed": seed, "verbose": verbose})  # ValueError / TypeError naming the field
    return DoubleDQN("MlpPolicy", AgentVecEnv(joint_venv), seed=seed, verbose=verbose, **kwargs)
