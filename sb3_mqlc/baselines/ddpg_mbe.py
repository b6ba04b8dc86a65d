"""DDPG-MBE: DDPG with model-based value expansion (Feinberg et al. 2018; the paper's [zhao2023model]).

:class:`ArgmaxDDPG` plus a learned dynamics model ``f(o, a) -> (o', r, done)`` per agent (an MLP
on the flattened ``(V, F)`` observation and the one-hot of the executed action ``argmax(a)``),
trained on the replay buffer with MSE (next observation, reward) and BCE (termination) at every
gradient step. The critic's target expands the value ``H`` steps through the model from the real
next observation::

    y = r + gamma * (1 - d) * [ sum_{k=1..H} gamma^(k-1) r_k (prod_{j<k} (1 - d_j))
                                + gamma^H (prod_j (1 - d_j)) Q'(o_H, mu'(o_H)) ]

(``H = 0`` is plain DDPG). This is the MVE *target* only; imagined states are not added to the
critic's training batch. Everything else is SB3's DDPG through the argmax adapter.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.common.vec_env import VecEnv
from torch import nn
from torch.nn import functional as F

from sb3_mqlc.baselines.ddpg import ArgmaxDDPG, make_ddpg


class DynamicsModel(nn.Module):
    """``(flat obs, one-hot action) -> (next flat obs, reward, termination logit)``, residual on obs."""

    def __init__(self, obs_dim: int, n_actions: int, hidden: tuple[int, ...] = (256, 256)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        size = obs_dim + n_actions
        for h in hidden:
            layers += [nn.Linear(size, h), nn.ReLU()]
            size = h
        self.body = nn.Sequential(*layers)
        self.delta = nn.Linear(size, obs_dim)
        self.reward = nn.Linear(size, 1)
        self.done = nn.Linear(size, 1)
        self.n_actions = n_actions

    def forward(self, obs: th.Tensor, action_vectors: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        one_hot = F.one_hot(action_vectors.argmax(dim=-1), self.n_actions).float()
        h = self.body(th.cat([obs, one_hot], dim=-1))
        return (obs + self.delta(h)).clamp(-1.0, 1.0), self.reward(h), self.done(h)


class DDPGMBE(ArgmaxDDPG):
    """DDPG with model-based value expansion of the critic target.

    :param mve_horizon: H, imagined steps in the target (0: plain DDPG)
    :param model_learning_rate: Adam learning rate of the dynamics model
    :param model_hidden: hidden sizes of the dynamics model
    """

    def __init__(
        self,
        *args: Any,
        mve_horizon: int = 2,
        model_learning_rate: float = 1e-3,
        model_hidden: tuple[int, ...] = (256, 256),
        **kwargs: Any,
    ) -> None:
        if mve_horizon < 0:
            raise ValueError(f"mve_horizon must be >= 0, got {mve_horizon}")
        self.mve_horizon = int(mve_horizon)
        self.model_learning_rate = float(model_learning_rate)
        self.model_hidden = tuple(model_hidden)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        obs_dim, n_actions = spaces.flatdim(self.observation_space), spaces.flatdim(self.action_space)
        self.dynamics = DynamicsModel(obs_dim, n_actions, self.model_hidden).to(self.device)
        self.dynamics_optimizer = th.optim.Adam(self.dynamics.parameters(), lr=self.model_learning_rate)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "dynamics", "dynamics_optimizer"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, others = super()._get_torch_save_params()
        return [*state_dicts, "dynamics", "dynamics_optimizer"], others

    def expanded_target(self, next_obs: th.Tensor) -> th.Tensor:
        """The bracket of the module docstring: H imagined steps from ``next_obs``, then Q'."""
        obs = next_obs.flatten(1)
        shape = next_obs.shape
        value = th.zeros((obs.shape[0], 1), device=obs.device)
        alive = th.ones_like(value)
        discount = 1.0
        for _ in range(self.mve_horizon):
            action = self.actor_target(obs.view(shape))
            obs, reward, done_logit = self.dynamics(obs, action)
            value = value + discount * alive * reward
            alive = alive * (1.0 - th.sigmoid(done_logit))
            discount *= self.gamma
        q_next = th.cat(self.critic_target(obs.view(shape), self.actor_target(obs.view(shape))), dim=1)
        return value + discount * alive * th.min(q_next, dim=1, keepdim=True)[0]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses, model_losses = [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]

            # 1. the dynamics model, on real transitions
            pred_obs, pred_reward, pred_done = self.dynamics(data.observations.flatten(1), data.actions)
            model_loss = (
                F.mse_loss(pred_obs, data.next_observations.flatten(1))
                + F.mse_loss(pred_reward, data.rewards)
                + F.binary_cross_entropy_with_logits(pred_done, data.dones)
            )
            self.dynamics_optimizer.zero_grad()
            model_loss.backward()
            self.dynamics_optimizer.step()
            model_losses.append(model_loss.item())

            # 2. the critic, with the value-expanded target
            with th.no_grad():
                target = data.rewards + (1 - data.dones) * self.gamma * self.expanded_target(data.next_observations)
            current = self.critic(data.observations, data.actions)
            critic_loss = sum(F.mse_loss(q, target) for q in current)
            assert isinstance(critic_loss, th.Tensor)  # for the type checker, as SB3's TD3
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            critic_losses.append(critic_loss.item())

            # 3. the actor and the targets (DDPG: every step)
            if self._n_updates % self.policy_delay == 0:
                actor_loss = -self.critic.q1_forward(data.observations, self.actor(data.observations)).mean()
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                actor_losses.append(actor_loss.item())
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
                polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
                polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/critic_loss", np.mean(critic_losses))
        self.logger.record("train/model_loss", np.mean(model_losses))
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))


def make_ddpg_mbe(joint_venv: VecEnv, seed: int = 0, verbose: int = 0, **overrides: Any) -> DDPGMBE:
    """:class:`DDPGMBE` over ``ArgmaxActionVecEnv(AgentVecEnv(joint_venv))`` with DDPG's settings, H = 2."""
    model = make_ddpg(joint_venv, seed=seed, verbose=verbose, model_class=DDPGMBE, **overrides)
    assert isinstance(model, DDPGMBE)
    return model
