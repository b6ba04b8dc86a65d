"""Optuna studies for sb3_mqlc: the workers, and the public names of the study modules.

The storage and sampler / pruner / study creation are in :mod:`~sb3_mqlc.tuning.storage`, the
trial objective in :mod:`~sb3_mqlc.tuning.objective`, the results in
:mod:`~sb3_mqlc.tuning.reports`; this module runs the trials and re-exports their public names.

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
import gc
import logging
import math
import threading
import time
import traceback
from collections.abc import Callable

import optuna
from optuna.trial import FrozenTrial, TrialState

from sb3_mqlc.tuning.objective import VALIDATION_SEED_OFFSET, TuneObjective, requeue_interrupted_trials
from sb3_mqlc.tuning.reports import (
    best_hyperparams,
    optuna_experimental_quiet,
    save_plots,
    study_summary,
    write_best_hyperparams,
    write_report,
    write_trials_csv,
)
from sb3_mqlc.tuning.storage import (
    ClaimLock,
    create_pruner,
    create_sampler,
    create_study,
    is_url,
    resolve_storage,
    safe_storage_name,
)

logger = logging.getLogger(__name__)

COUNTED_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
"""Trials that count towards ``max_total_trials`` (rl-zoo3 counts the same; failed ones are retried)."""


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


__all__ = [
    "COUNTED_STATES",
    "ClaimLock",
    "TuneObjective",
    "VALIDATION_SEED_OFFSET",
    "best_hyperparams",
    "create_pruner",
    "create_sampler",
    "create_study",
    "is_url",
    "optimize",
    "optuna_experimental_quiet",
    "resolve_storage",
    "requeue_interrupted_trials",
    "run_one_trial",
    "safe_storage_name",
    "save_plots",
    "study_summary",
    "write_best_hyperparams",
    "write_report",
    "write_trials_csv",
]
