"""The objective of a trial: train one configuration, evaluate it on validation seeds, prune."""

from __future__ import annotations

import copy
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import optuna

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.envs import ENV_ID, make_joint_vec_env, register_envs
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.protocol import check_training_seed, eval_seeds
from sb3_mqlc.tuning.callbacks import TrialEvalCallback, parameters_are_finite
from sb3_mqlc.tuning.samplers import HYPERPARAMS_SAMPLER

VALIDATION_SEED_OFFSET = 2_000_000
"""Tuning evaluates on seeds from here on: disjoint from training seeds (below 1 000 000) and from
the test episodes of :func:`sb3_mqlc.experiments.protocol.eval_seeds` (1 000 000 on), so the
reported test metrics are not tuned on."""


# --- objective -------------------------------------------------------------------------------------
def _merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    """``top`` over ``base``, merging nested dicts (``policy_kwargs``) one level deep."""
    out = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **value}
        else:
            out[key] = copy.deepcopy(value)
    return out


_DIVERGENCE = re.compile(r"\bnan\b|\binf\b|\binfinity\b|finite", re.IGNORECASE)


def _looks_like_divergence(error: BaseException) -> bool:
    return bool(_DIVERGENCE.search(str(error)))


@dataclass
class TuneObjective:
    """The objective of a study: train one sampled configuration, return its last mean Reward.

    :param algo: a name of :data:`~sb3_mqlc.experiments.algos.ALGOS` with a sampler
    :param scenario: the env scenario (``sparse``, ``normal``, ``dense``)
    :param timesteps: the training budget of a trial, in joint env steps
    :param config: env config overrides
    :param n_envs: training envs (DummyVecEnv)
    :param n_evaluations: evaluations per trial (the pruner's steps)
    :param n_eval_episodes: episodes per evaluation, on validation seeds
    :param seed: trial ``k`` trains with seed ``seed + k``
    :param hyperparams: fixed keyword arguments; sampled values take precedence (rl-zoo3's rule)
    :param sampler: the search space (default :data:`HYPERPARAMS_SAMPLER` ``[algo]``)
    """

    algo: str
    scenario: str = "normal"
    timesteps: int = 2000
    config: dict[str, Any] | None = None
    n_envs: int = 1
    n_evaluations: int = 4
    n_eval_episodes: int = 5
    seed: int = 0
    hyperparams: dict[str, Any] = field(default_factory=dict)
    sampler: Callable[..., dict[str, Any]] | None = None
    verbose: int = 0

    def __post_init__(self) -> None:
        if self.sampler is None:
            if self.algo not in HYPERPARAMS_SAMPLER:
                raise ValueError(f"no search space for {self.algo!r}; tunable: {sorted(HYPERPARAMS_SAMPLER)}")
            self.sampler = HYPERPARAMS_SAMPLER[self.algo]
        if self.timesteps < self.n_evaluations or self.n_evaluations < 1:
            raise ValueError(f"need timesteps >= n_evaluations >= 1, got {self.timesteps} and {self.n_evaluations}")

    def __call__(self, trial: optuna.Trial) -> float:
        register_envs()
        spec = get_algo(self.algo)
        assert self.sampler is not None  # set in __post_init__
        sampled = self.sampler(trial, N_ACTIONS, self.n_envs, {"using_her_replay_buffer": False, "her_kwargs": {}})
        hyperparams = _merge(self.hyperparams, sampled)
        trial.set_user_attr("hyperparams", hyperparams)
        seed = check_training_seed(self.seed + trial.number)
        make_config = getattr(spec, "make_env_config", None)
        config = make_config(self.config) if make_config is not None else self.config
        venv = make_joint_vec_env(self.scenario, n_envs=self.n_envs, seed=seed, config=config)
        eval_env = gym.make(ENV_ID, scenario=self.scenario, config=copy.deepcopy(config))
        model = None
        try:
            n_agents = int(venv.action_space.nvec.size)
            total = spec.timesteps(self.timesteps, n_agents)
            callback = TrialEvalCallback(
                eval_env,
                trial,
                eval_seeds(self.n_eval_episodes, offset=VALIDATION_SEED_OFFSET),
                eval_every=max(total // self.n_evaluations, 1),
                verbose=self.verbose,
            )
            try:
                model = spec.build(venv, seed, copy.deepcopy(hyperparams))
                model.learn(total_timesteps=total, callback=callback)
            except (AssertionError, ValueError, RuntimeError) as error:  # rl-zoo3: NaN -> pruned
                if _looks_like_divergence(error) or not parameters_are_finite(model):
                    trial.set_user_attr("pruned_reason", f"diverged: {type(error).__name__}: {error}")
                    raise optuna.TrialPruned(f"diverged: {error}") from error
                raise
            if not (callback.is_pruned or callback.is_diverged) and callback.eval_idx < self.n_evaluations:
                callback.evaluate_now()  # the budget ended between two evaluations
            if callback.is_diverged:
                trial.set_user_attr("pruned_reason", "diverged: NaN parameters or Reward")
                raise optuna.TrialPruned("diverged: NaN parameters or Reward")
            if callback.is_pruned:
                trial.set_user_attr("pruned_reason", f"pruned at evaluation {callback.eval_idx}")
                raise optuna.TrialPruned(f"pruned at evaluation {callback.eval_idx}")
            for key in ("length_mean", "speed_mean", "crash_rate"):
                if key in callback.last_summary:
                    trial.set_user_attr(key, callback.last_summary[key])
            return float(callback.last_mean_reward)
        finally:
            venv.close()
            eval_env.close()
            del model
