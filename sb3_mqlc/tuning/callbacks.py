"""The SB3 callback that evaluates a trial during training, reports to Optuna and prunes."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import optuna
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mqlc.experiments.metrics import evaluate, summarize


def parameters_are_finite(model) -> bool:
    """``False`` if any parameter of ``model.policy`` is NaN or infinite (training diverged)."""
    policy = getattr(model, "policy", None)
    if policy is None:
        return True
    return all(bool(th.isfinite(p).all()) for p in policy.parameters())


class TrialEvalCallback(BaseCallback):
    """Evaluate every ``eval_every`` timesteps, report the mean Reward to the trial, prune on request.

    rl-zoo3's ``TrialEvalCallback``, measured with the project's metrics
    (:func:`sb3_mqlc.experiments.metrics.evaluate`: one joint episode per seed, Reward = the
    episode return summed over agents) so that MQLC (joint actions) and DQN (one agent per VecEnv
    slot) are scored alike. Evaluation ``k`` is reported as step ``k`` (1, 2, ...).

    Training stops (``_on_step`` returns ``False``) when the pruner says so (:attr:`is_pruned`) or
    when the evaluation or the parameters are not finite (:attr:`is_diverged`); the objective then
    raises :class:`optuna.TrialPruned`.

    :param eval_env: a single (not vectorised) MultiAgentHighway env
    :param trial: the Optuna trial to report to
    :param seeds: the evaluation episodes' seeds (validation seeds, disjoint from training and test)
    :param eval_every: SB3 timesteps (``model.num_timesteps``) between evaluations
    :param deterministic: greedy actions during evaluation
    """

    def __init__(
        self,
        eval_env: gym.Env,
        trial: optuna.Trial,
        seeds: Sequence[int],
        eval_every: int,
        deterministic: bool = True,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if eval_every < 1:
            raise ValueError(f"eval_every must be >= 1 timestep, got {eval_every}")
        self.eval_env = eval_env
        self.trial = trial
        self.seeds = list(seeds)
        self.eval_every = int(eval_every)
        self.deterministic = deterministic
        self.eval_idx = 0
        self.is_pruned = False
        self.is_diverged = False
        self.last_mean_reward = -math.inf
        self.last_summary: dict[str, float] = {}
        self._next_eval = self.eval_every
        self.reports: list[tuple[int, float]] = []

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps of this callback (:meth:`restore` puts it back)."""
        return {
            "eval_idx": self.eval_idx,
            "next_eval": self._next_eval,
            "last_mean_reward": self.last_mean_reward,
            "last_summary": dict(self.last_summary),
            "reports": list(self.reports),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from a checkpoint's :meth:`state`, reporting its evaluations to this trial again
        (a resumed trial is a new Optuna trial; the pruner compares it at the same steps)."""
        self.eval_idx, self._next_eval = int(state["eval_idx"]), int(state["next_eval"])
        self.last_mean_reward, self.last_summary = float(state["last_mean_reward"]), dict(state["last_summary"])
        self.reports = [(int(step), float(value)) for step, value in state["reports"]]
        for step, value in self.reports:
            self.trial.report(value, step)

    def evaluate_now(self) -> bool:
        """Evaluate, report, and return ``False`` if training should stop."""
        self.eval_idx += 1
        self._next_eval += self.eval_every
        if not parameters_are_finite(self.model):
            self.is_diverged = True
            return False
        summary = summarize(evaluate(self.model, self.eval_env, self.seeds))
        self.last_summary = summary
        self.last_mean_reward = summary["reward_mean"]
        if not math.isfinite(self.last_mean_reward):
            self.is_diverged = True
            return False
        self.logger.record("trial/mean_reward", self.last_mean_reward)
        self.logger.record("trial/mean_length", summary["length_mean"])
        self.logger.record("trial/crash_rate", summary["crash_rate"])
        if self.verbose:
            print(
                f"trial {self.trial.number} eval {self.eval_idx} at {self.num_timesteps} timesteps: "
                f"Reward {self.last_mean_reward:.2f}, Length {summary['length_mean']:.1f}"
            )
        self.trial.report(self.last_mean_reward, self.eval_idx)
        self.reports.append((self.eval_idx, self.last_mean_reward))
        if self.trial.should_prune():
            self.is_pruned = True
            return False
        return True

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_eval:
            return self.evaluate_now()
        return True
