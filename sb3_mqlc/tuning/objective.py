"""The objective of a trial: train one configuration, evaluate it on validation seeds, prune."""

from __future__ import annotations

import copy
import json
import os
import re
import shutil
import socket
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import optuna
from optuna.trial import TrialState

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.envs import ENV_ID, register_envs
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.protocol import eval_seeds
from sb3_mqlc.experiments.session import open_session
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
    :param checkpoint_every: joint env steps between a trial's checkpoints (``None``: none)
    :param checkpoint_dir: folder of the trials' checkpoints (``<dir>/trial<k>``); a trial
        re-enqueued by :func:`requeue_interrupted_trials` resumes from its original's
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
    checkpoint_every: int | None = None
    checkpoint_dir: str | None = None

    def __post_init__(self) -> None:
        if self.sampler is None:
            if self.algo not in HYPERPARAMS_SAMPLER:
                raise ValueError(f"no search space for {self.algo!r}; tunable: {sorted(HYPERPARAMS_SAMPLER)}")
            self.sampler = HYPERPARAMS_SAMPLER[self.algo]
        if self.timesteps < self.n_evaluations or self.n_evaluations < 1:
            raise ValueError(f"need timesteps >= n_evaluations >= 1, got {self.timesteps} and {self.n_evaluations}")

    def __call__(self, trial: optuna.Trial) -> float:
        number = int(trial.user_attrs.get(RESUMES_KEY, trial.number))  # a resumed trial keeps its seed
        folder = trial_checkpoint_dir(self.checkpoint_dir, number) if self.checkpoint_every else None
        try:
            value = self._train_and_evaluate(trial, number, folder)
        except Exception:  # pruned, diverged or failed: the trial is over, its checkpoints too
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)
            raise
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
        return value

    def _train_and_evaluate(self, trial: optuna.Trial, number: int, folder: Path | None) -> float:
        register_envs()
        spec = get_algo(self.algo)
        assert self.sampler is not None  # set in __post_init__
        sampled = self.sampler(trial, N_ACTIONS, self.n_envs, {"using_her_replay_buffer": False, "her_kwargs": {}})
        hyperparams = _merge(self.hyperparams, sampled)
        trial.set_user_attr("hyperparams", hyperparams)
        seed = self.seed + number
        config = spec.make_env_config(self.config)
        eval_env = gym.make(ENV_ID, scenario=self.scenario, config=copy.deepcopy(config))
        session = None
        try:
            settings = {"hyperparams": hyperparams, "seed": seed, "total": self.timesteps}
            try:
                session = open_session(
                    self.algo,
                    self.scenario,
                    seed,
                    n_envs=self.n_envs,
                    config=config,
                    hyperparams=copy.deepcopy(hyperparams),
                    checkpoints=folder,
                    settings=settings,
                )
                total = session.timesteps(self.timesteps)
                callback = TrialEvalCallback(
                    eval_env,
                    trial,
                    eval_seeds(self.n_eval_episodes, offset=VALIDATION_SEED_OFFSET),
                    eval_every=max(total // self.n_evaluations, 1),
                    verbose=self.verbose,
                )
                if session.resumed is not None:
                    callback.restore(session.resumed.extra["callback"])
                if folder is not None:
                    _write_owner(folder, trial.number)
                session.learn(
                    self.timesteps,
                    self.checkpoint_every,
                    callback=callback,
                    extra=lambda: {"callback": callback.state()},
                )
            except (AssertionError, ValueError, RuntimeError) as error:  # rl-zoo3: NaN -> pruned
                model = session.model if session is not None else None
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
            if session is not None:
                session.close()
            eval_env.close()
            del session


# --- resuming interrupted trials -------------------------------------------------------------------
RESUMES_KEY = "resumes_trial"
"""User attribute of a trial re-enqueued after an interruption: the number of the trial it continues."""

OWNER_FILE = "owner.json"


def trial_checkpoint_dir(root: str | os.PathLike | None, number: int) -> Path:
    """The checkpoint folder of trial ``number`` (the original trial's number for a resumed one)."""
    if root is None:
        raise ValueError("checkpoint_every needs a checkpoint_dir")
    return Path(root) / f"trial{number}"


def _write_owner(folder: Path, trial_number: int) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    owner = {"host": socket.gethostname(), "pid": os.getpid(), "trial": trial_number}
    (folder / OWNER_FILE).write_text(json.dumps(owner))


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def requeue_interrupted_trials(
    study: optuna.Study, checkpoint_dir: str | os.PathLike | None, all_running: bool = False
) -> list[int]:
    """Give the study's interrupted trials back to the queue, to be resumed from their checkpoints.

    A trial counts as interrupted when it is still ``RUNNING`` in the study and the process that
    ran it (recorded in ``owner.json`` of its checkpoint folder, on this host) is gone (killed,
    preempted). With ``all_running`` every ``RUNNING`` trial counts, owner or not: for a study that
    no other process works on, whose trials' folders were lost with the machine that ran them (a
    study log copied to a fresh machine). Each is marked failed and a trial with the same
    parameters is enqueued with ``resumes_trial`` set; :class:`TuneObjective` then continues it
    with the original seed, from its checkpoint where one is left (re-reporting its evaluations),
    else from the start.

    :param checkpoint_dir: the trials' checkpoint folders (``None``: no checkpoints; only
        ``all_running`` requeues then)
    :return: the numbers of the trials given back
    """
    requeued = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        number = int(trial.user_attrs.get(RESUMES_KEY, trial.number))  # the original's: its seed and folder
        if not (all_running or _owner_gone(checkpoint_dir, number)):
            continue
        study.tell(trial.number, state=TrialState.FAIL)
        study.enqueue_trial(trial.params, user_attrs={RESUMES_KEY: number})
        requeued.append(trial.number)
    return requeued


def _owner_gone(checkpoint_dir: str | os.PathLike | None, number: int) -> bool:
    """Whether trial ``number``'s ``owner.json`` names a process of this host that is gone (a trial
    killed before its first checkpoint counts too: it starts over)."""
    if checkpoint_dir is None:
        return False
    owner_file = trial_checkpoint_dir(checkpoint_dir, number) / OWNER_FILE
    if not owner_file.exists():  # no owner known: maybe another host's live worker of a shared study
        return False
    owner = json.loads(owner_file.read_text())
    return owner["host"] == socket.gethostname() and not _process_alive(int(owner["pid"]))
