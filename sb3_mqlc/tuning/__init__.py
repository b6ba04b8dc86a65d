"""Optuna hyperparameter search for MQLC and its baselines, in rl-zoo3's conventions.

- :mod:`~sb3_mqlc.tuning.samplers`: search spaces (``HYPERPARAMS_SAMPLER``);
- :mod:`~sb3_mqlc.tuning.callbacks`: ``TrialEvalCallback`` (reports to the trial, prunes);
- :mod:`~sb3_mqlc.tuning.storage`: storages, the claim lock, sampler, pruner, study;
- :mod:`~sb3_mqlc.tuning.objective`: ``TuneObjective`` (one trial);
- :mod:`~sb3_mqlc.tuning.reports`: best hyperparameters, trials CSV, plots, report;
- :mod:`~sb3_mqlc.tuning.study`: the workers (``optimize``), and every name above;
- ``sb3-mqlc tune`` is parsed in :mod:`sb3_mqlc.cli.tuning`;
- :mod:`~sb3_mqlc.tuning.zoo`: plugging MQLC into rl-zoo3.
"""

from sb3_mqlc.tuning.callbacks import TrialEvalCallback
from sb3_mqlc.tuning.samplers import (
    HYPERPARAMS_CONVERTER,
    HYPERPARAMS_SAMPLER,
    sample_dqn_params,
    sample_mqlc_params,
)
from sb3_mqlc.tuning.study import (
    TuneObjective,
    create_pruner,
    create_sampler,
    create_study,
    optimize,
    resolve_storage,
)

__all__ = [
    "HYPERPARAMS_CONVERTER",
    "HYPERPARAMS_SAMPLER",
    "TrialEvalCallback",
    "TuneObjective",
    "create_pruner",
    "create_sampler",
    "create_study",
    "optimize",
    "resolve_storage",
    "sample_dqn_params",
    "sample_mqlc_params",
]
