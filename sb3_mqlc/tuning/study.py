"""Optuna studies for sb3_mqlc: storage, sampler, pruner, objective, workers and results.

One study lives in one Optuna storage. The default is a local journal file (no server); a
``postgresql://`` (or any SQLAlchemy) URL is passed through to Optuna's RDB storage, and every
process, on any machine, that runs ``sb3-mqlc tune`` with the same ``--storage`` and
``--study-name`` works on the same study. There is no scheduler: each worker asks the storage
for a new trial, trains, and tells the result.

A worker stops after ``n_trials`` trials of its own, or once the study holds ``max_total_trials``
trials (complete, pruned or running; failed ones are retried). The check and the creation of the
next trial happen under a lock held in the storage's own medium (a PostgreSQL advisory lock, or
an ``flock`` beside a journal / SQLite file), so several workers never overshoot the total.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import gc
import json
import logging
import math
import os
import re
import threading
import time
import traceback
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import optuna
import yaml
from optuna.pruners import BasePruner, MedianPruner, NopPruner, SuccessiveHalvingPruner
from optuna.samplers import BaseSampler, RandomSampler, TPESampler
from optuna.trial import FrozenTrial, TrialState

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.envs import ENV_ID, make_joint_vec_env, register_envs
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.protocol import check_training_seed, eval_seeds
from sb3_mqlc.tuning.callbacks import TrialEvalCallback, parameters_are_finite
from sb3_mqlc.tuning.samplers import HYPERPARAMS_SAMPLER

logger = logging.getLogger(__name__)

VALIDATION_SEED_OFFSET = 2_000_000
"""Tuning evaluates on seeds from here on: disjoint from training seeds (below 1 000 000) and from
the test episodes of :func:`sb3_mqlc.experiments.protocol.eval_seeds` (1 000 000 on), so the
reported test metrics are not tuned on."""

COUNTED_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
"""Trials that count towards ``max_total_trials`` (rl-zoo3 counts the same; failed ones are retried)."""


# --- storage ---------------------------------------------------------------------------------------
def is_url(storage: str) -> bool:
    return "://" in storage


def safe_storage_name(storage: str) -> str:
    """``storage`` with any password hidden (for logs and reports)."""
    if not is_url(storage):
        return storage
    try:
        from sqlalchemy.engine import make_url

        return make_url(storage).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - a name for a log line only
        return storage.split("@")[-1]


def resolve_storage(storage: str) -> optuna.storages.BaseStorage | str:
    """An Optuna storage from ``--storage``.

    - a path ending in ``.log`` (or any path without a scheme): Optuna's journal file
      (``JournalStorage(JournalFileBackend(path))``), rl-zoo3's convention; its folder is created;
    - a path ending in ``.db`` / ``.sqlite`` / ``.sqlite3``: SQLite at that path;
    - a URL (``sqlite:///...``, ``postgresql://user:pw@host:port/db``, ``mysql://...``): passed
      through to Optuna's RDB storage.
    """
    if is_url(storage):
        return storage
    path = Path(storage)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix in (".db", ".sqlite", ".sqlite3"):
        return f"sqlite:///{path}"
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str(path)))


class ClaimLock:
    """Serialises "count the study's trials, then create one" across threads, processes and machines.

    PostgreSQL: a transaction-scoped advisory lock keyed by the study name. Journal and SQLite
    files: ``flock`` on ``<file>.claim.lock``. Other databases: threads of this process only.
    """

    def __init__(self, storage: str, study_name: str) -> None:
        self._thread_lock = threading.Lock()
        self._key = zlib.crc32(f"sb3_mqlc-tune:{study_name}".encode()) & 0x7FFFFFFF
        self._engine = None
        self._lock_path: Path | None = None
        if storage.startswith(("postgresql", "postgres://")):
            import sqlalchemy

            self._engine = sqlalchemy.create_engine(storage, poolclass=sqlalchemy.pool.NullPool)
        elif storage.startswith("sqlite:///"):
            self._lock_path = Path(storage[len("sqlite:///") :] + ".claim.lock")
        elif not is_url(storage):
            self._lock_path = Path(storage + ".claim.lock")

    @contextlib.contextmanager
    def hold(self) -> Iterator[None]:
        with self._thread_lock:
            if self._engine is not None:
                import sqlalchemy

                with self._engine.begin() as conn:  # the lock goes with the commit
                    conn.execute(sqlalchemy.text("SELECT pg_advisory_xact_lock(:k)"), {"k": self._key})
                    yield
            elif self._lock_path is not None:
                try:
                    import fcntl
                except ImportError:  # not POSIX: threads only
                    yield
                    return
                with open(self._lock_path, "a") as fh:
                    fcntl.flock(fh, fcntl.LOCK_EX)
                    try:
                        yield
                    finally:
                        fcntl.flock(fh, fcntl.LOCK_UN)
            else:
                yield

    def close(self) -> None:
        if self._engine is not None:
            self._engine.dispose()


# --- sampler, pruner, study ------------------------------------------------------------------------
def create_sampler(name: str, seed: int | None = None, n_startup_trials: int = 5) -> BaseSampler:
    """``"tpe"`` (multivariate TPE, rl-zoo3's default) or ``"random"``."""
    if name == "tpe":
        return TPESampler(n_startup_trials=n_startup_trials, seed=seed, multivariate=True)
    if name == "random":
        return RandomSampler(seed=seed)
    raise ValueError(f"unknown sampler {name!r}; choose tpe or random")


def create_pruner(name: str, n_evaluations: int = 4, n_startup_trials: int = 5) -> BasePruner:
    """``"median"`` (warm-up: a third of the evaluations), ``"halving"`` or ``"none"`` (rl-zoo3's)."""
    if name == "median":
        return MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_evaluations // 3)
    if name == "halving":
        return SuccessiveHalvingPruner(min_resource=1, reduction_factor=4, min_early_stopping_rate=0)
    if name == "none":
        return NopPruner()
    raise ValueError(f"unknown pruner {name!r}; choose median, halving or none")


def create_study(
    storage: str,
    study_name: str,
    sampler: BaseSampler | None = None,
    pruner: BasePruner | None = None,
) -> optuna.Study:
    """Create the study, or load it if it exists (``load_if_exists=True``), maximising Reward.

    Workers that start together on a fresh database would race to create Optuna's tables; the
    storage is therefore opened under a database-wide :class:`ClaimLock`.
    """
    schema_lock = ClaimLock(storage, "__optuna_schema__")
    try:
        with schema_lock.hold():
            return optuna.create_study(
                storage=resolve_storage(storage),
                study_name=study_name,
                sampler=sampler,
                pruner=pruner,
                direction="maximize",
                load_if_exists=True,
            )
    finally:
        schema_lock.close()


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


# --- workers ---------------------------------------------------------------------------------------
def run_one_trial(study: optuna.Study, trial: optuna.Trial, objective: Callable[[optuna.Trial], float]) -> FrozenTrial:
    """Run ``objective`` on an asked trial and tell the study. A trial that raises is recorded as
    failed (its error in the user attribute ``error``), a diverged or pruned one as pruned; either
    way the caller goes on with the next trial."""
    start = time.time()
    try:
        value = objective(trial)
    except optuna.TrialPruned as pruned:
        logger.info("trial %d pruned: %s", trial.number, pruned)
        frozen = study.tell(trial, state=TrialState.PRUNED)
    except KeyboardInterrupt:
        study.tell(trial, state=TrialState.FAIL)
        raise
    except Exception as error:  # noqa: BLE001 - a failing trial must not stop the study
        trial.set_user_attr("error", f"{type(error).__name__}: {error}")
        logger.warning("trial %d failed: %s\n%s", trial.number, error, traceback.format_exc())
        frozen = study.tell(trial, state=TrialState.FAIL)
    else:
        if value is None or not math.isfinite(value):
            trial.set_user_attr("error", f"objective returned {value!r}")
            frozen = study.tell(trial, state=TrialState.FAIL)
        else:
            frozen = study.tell(trial, value)
    finally:
        gc.collect()
    logger.info("trial %d %s in %.1f s, value %s", trial.number, frozen.state.name, time.time() - start, frozen.value)
    return frozen


def optimize(
    study: optuna.Study,
    objective: Callable[[optuna.Trial], float],
    n_trials: int,
    max_total_trials: int | None = None,
    n_jobs: int = 1,
    claim_lock: ClaimLock | None = None,
) -> list[FrozenTrial]:
    """Run up to ``n_trials`` trials in ``n_jobs`` threads, stopping early once the study holds
    ``max_total_trials`` counted trials (:data:`COUNTED_STATES`) from any worker.

    :return: the trials this call ran
    """
    if n_trials < 1 or n_jobs < 1:
        raise ValueError(f"n_trials and n_jobs must be >= 1, got {n_trials} and {n_jobs}")
    state = {"started": 0, "stop": False}
    state_lock = threading.Lock()
    done: list[FrozenTrial] = []

    def claim() -> optuna.Trial | None:
        with state_lock:
            if state["stop"] or state["started"] >= n_trials:
                return None
            state["started"] += 1
        with claim_lock.hold() if claim_lock is not None else contextlib.nullcontext():
            if max_total_trials is not None:
                counted = len(study.get_trials(deepcopy=False, states=COUNTED_STATES))
                if counted >= max_total_trials:
                    with state_lock:
                        state["stop"] = True
                    return None
            return study.ask()

    def worker() -> None:
        while (trial := claim()) is not None:
            frozen = run_one_trial(study, trial, objective)
            with state_lock:
                done.append(frozen)

    if n_jobs == 1:
        worker()
    else:
        threads = [threading.Thread(target=worker, name=f"tune-{i}", daemon=True) for i in range(n_jobs)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    return done


# --- results ---------------------------------------------------------------------------------------
def best_hyperparams(study: optuna.Study) -> dict[str, Any]:
    """The keyword arguments of the best complete trial (``ValueError`` if none completed)."""
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        raise ValueError(f"study {study.study_name!r} has no complete trial yet")
    best = study.best_trial
    return copy.deepcopy(best.user_attrs["hyperparams"])


def write_best_hyperparams(study: optuna.Study, path: str | os.PathLike, algo: str) -> Path:
    """Write the best trial's keyword arguments as YAML for ``sb3-mqlc train --hyperparams``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    best = study.best_trial
    header = (
        f"# best of Optuna study {study.study_name!r}: trial {best.number}, mean Reward {best.value:.3f}\n"
        f"# sb3-mqlc train --algo {algo} --hyperparams {path.name} ...\n"
    )
    path.write_text(header + yaml.safe_dump(best_hyperparams(study), sort_keys=True))
    return path


def write_trials_csv(study: optuna.Study, path: str | os.PathLike) -> Path:
    """One row per trial: number, state, value, duration, params, error (stdlib csv, no pandas)."""
    path = Path(path)
    trials = study.get_trials(deepcopy=False)
    names = sorted({name for t in trials for name in t.params})
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["number", "state", "value", "duration_s", *names, "note"])
        for t in trials:
            duration = t.duration.total_seconds() if t.duration is not None else ""
            note = t.user_attrs.get("error") or t.user_attrs.get("pruned_reason") or ""
            writer.writerow(
                [
                    t.number,
                    t.state.name,
                    "" if t.value is None else t.value,
                    duration,
                    *[t.params.get(n, "") for n in names],
                    note,
                ]
            )
    return path


def save_plots(study: optuna.Study, out: str | os.PathLike) -> dict[str, str]:
    """Optuna's optimisation history and parameter importances as PNGs (matplotlib, Agg).

    :return: ``{name: path or the reason it was not drawn}``
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, str] = {}
    plots: dict[str, Callable[[optuna.Study], Any]] = {
        "optimization_history": ovm.plot_optimization_history,
        "param_importances": ovm.plot_param_importances,
    }
    for name, plot in plots.items():
        try:
            with optuna_experimental_quiet():
                ax = plot(study)
            if name == "optimization_history" and hasattr(ax, "set_ylabel"):
                ax.set_ylabel("mean Reward (validation episodes)")
            fig = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
            fig.set_size_inches(8, 5)
            fig.tight_layout()
            fig.savefig(out / f"{name}.png", dpi=100)
            plt.close(fig)
            results[name] = str(out / f"{name}.png")
        except Exception as error:  # noqa: BLE001 - e.g. too few complete trials for importances
            results[name] = f"not drawn: {type(error).__name__}: {error}"
            plt.close("all")
    return results


@contextlib.contextmanager
def optuna_experimental_quiet() -> Iterator[None]:
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        yield


def study_summary(study: optuna.Study) -> dict[str, Any]:
    """Counts by state, and the best trial's number, value and hyperparameters."""
    trials = study.get_trials(deepcopy=False)
    counts = {state.name.lower(): sum(t.state == state for t in trials) for state in TrialState}
    summary: dict[str, Any] = {"study_name": study.study_name, "n_trials": len(trials), **counts}
    if counts["complete"]:
        best = study.best_trial
        summary.update(
            best_trial=best.number, best_value=best.value, best_hyperparams=best.user_attrs.get("hyperparams", {})
        )
    return summary


def write_report(summary: dict[str, Any], path: str | os.PathLike) -> Path:
    path = Path(path)
    path.write_text(json.dumps(summary, indent=2, sort_keys=True, default=str) + "\n")
    return path
