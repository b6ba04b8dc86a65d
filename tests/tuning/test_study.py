"""Local studies: a 2-trial study, resuming it, failing and diverging trials, best params -> train."""

from __future__ import annotations

import json
import math

import optuna
import pytest
import torch as th
import yaml
from optuna.trial import TrialState

from sb3_mqlc.cli import main
from sb3_mqlc.tuning.study import ClaimLock, TuneObjective, create_study, optimize
from tests.helpers import TINY, TINY_JSON, TINY_TUNE_ARGS

FIXED = "learning_starts: 8\n"


def _tune(tmp_path, *extra: str) -> None:
    (tmp_path / "fixed.yml").write_text(FIXED)
    main(
        [
            "tune",
            "--algo",
            "dqn",
            *TINY_TUNE_ARGS,
            "--out",
            str(tmp_path / "out"),
            "--study-name",
            "s",
            "--hyperparams",
            str(tmp_path / "fixed.yml"),
            *extra,
        ]
    )


def test_local_study_resumes_and_best_params_train(tmp_path, capsys):
    _tune(tmp_path, "--n-trials", "2", "--seed", "3")
    out = tmp_path / "out"
    storage = str(out / "study.log")
    study = optuna.load_study(
        study_name="s", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    )
    first = [(t.number, t.state, t.params) for t in study.trials]
    assert [n for n, _, _ in first] == [0, 1]
    assert all(state == TrialState.COMPLETE for _, state, _ in first)
    for name in ("best_hyperparams.yml", "trials.csv", "report.json"):
        assert (out / name).is_file(), name
    assert "ran 2 trials" in capsys.readouterr().out

    # resuming (same storage, same name, load_if_exists) adds trials and keeps the old ones
    _tune(tmp_path, "--n-trials", "1", "--seed", "3")
    study = optuna.load_study(
        study_name="s", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    )
    assert len(study.trials) == 3
    assert [(t.number, t.state, t.params) for t in study.trials[:2]] == first
    assert "the study holds 3" in capsys.readouterr().out
    _tune(tmp_path, "--n-trials", "0")  # results only
    assert "ran 0 trials" in capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())  # describes the study, not only this command
    assert report["ran_here"] == 0 and report["n_trials"] == 3
    durations = sum(t.duration.total_seconds() for t in study.trials)
    assert durations > 0 and report["trials_duration_s"] == pytest.approx(durations, abs=0.06)

    # the best parameters round-trip into `sb3-mqlc train --hyperparams`
    best = yaml.safe_load((out / "best_hyperparams.yml").read_text())["dqn"]  # keyed by the row: compare takes it too
    assert best == study.best_trial.user_attrs["hyperparams"] and best["learning_starts"] == 8
    from sb3_mqlc.cli.experiments import _hyperparams_file

    assert _hyperparams_file(str(out / "best_hyperparams.yml")) == {"dqn": best}  # compare --hyperparams reads it
    main(
        [
            "train",
            "--algo",
            "dqn",
            "--scenario",
            "sparse",
            "--config",
            TINY_JSON,
            "--timesteps",
            "10",
            "--out",
            str(tmp_path / "trained"),
            "--hyperparams",
            str(out / "best_hyperparams.yml"),
        ]
    )
    from stable_baselines3 import DQN

    model = DQN.load(tmp_path / "trained" / "model.zip")
    assert model.batch_size == best["batch_size"] and model.learning_rate == best["learning_rate"]
    assert math.isclose(model.gamma, best["gamma"]) and model.target_update_interval == best["target_update_interval"]
    assert model.policy_kwargs["net_arch"] == best["policy_kwargs"]["net_arch"]


def test_plots_are_saved(tmp_path):
    args = [a for a in TINY_TUNE_ARGS if a != "--no-plots"]
    main(
        [
            "tune",
            "--algo",
            "dqn",
            *args,
            "--n-trials",
            "2",
            "--out",
            str(tmp_path),
            "--sampler",
            "random",
            "--pruner",
            "none",
            "--hyperparams",
            _fixed(tmp_path),
        ]
    )
    assert (tmp_path / "optimization_history.png").stat().st_size > 1000
    assert (tmp_path / "param_importances.png").stat().st_size > 1000


def _fixed(tmp_path) -> str:
    (tmp_path / "fixed.yml").write_text(FIXED)
    return str(tmp_path / "fixed.yml")


def _objective(sampler) -> TuneObjective:
    return TuneObjective(
        algo="dqn",
        scenario="sparse",
        timesteps=12,
        config=dict(TINY),
        n_evaluations=2,
        n_eval_episodes=1,
        hyperparams={"learning_starts": 4},
        sampler=sampler,
    )


def test_failing_and_diverging_trials_are_recorded_and_the_study_goes_on(tmp_path):
    def sampler(trial, n_actions, n_envs, additional_args):
        lr = trial.suggest_float("learning_rate", 1e-4, 1e-3)
        if trial.number == 0:
            return {"no_such_dqn_argument": 1}  # DQN(...) raises TypeError: a failed trial
        if trial.number == 1:
            return {"learning_rate": float("nan")}  # NaN: a diverged trial, pruned
        return {"learning_rate": lr}

    storage = str(tmp_path / "study.log")
    study = create_study(storage, "failing")
    ran = optimize(study, _objective(sampler), n_trials=3, claim_lock=ClaimLock(storage, "failing"))
    assert [t.state for t in ran] == [TrialState.FAIL, TrialState.PRUNED, TrialState.COMPLETE]
    assert "TypeError" in study.trials[0].user_attrs["error"]
    assert "diverged" in study.trials[1].user_attrs["pruned_reason"]
    assert study.best_trial.number == 2


def test_max_total_trials_caps_the_study(tmp_path):
    def sampler(trial, n_actions, n_envs, additional_args):
        return {"learning_rate": trial.suggest_float("learning_rate", 1e-4, 1e-3)}

    storage = str(tmp_path / "capped.db")
    study = create_study(storage, "capped")
    lock = ClaimLock(storage, "capped")
    assert len(optimize(study, _objective(sampler), n_trials=5, max_total_trials=2, claim_lock=lock)) == 2
    assert len(optimize(study, _objective(sampler), n_trials=5, max_total_trials=2, claim_lock=lock)) == 0
    assert len(study.trials) == 2


def test_callback_prunes_on_nan_parameters(tiny_env):
    from sb3_mqlc.baselines.dqn import make_dqn
    from sb3_mqlc.envs import make_joint_vec_env
    from sb3_mqlc.tuning.callbacks import TrialEvalCallback

    venv = make_joint_vec_env("sparse", n_envs=1, seed=0, config=dict(TINY))
    model = make_dqn(venv, seed=0)
    with th.no_grad():
        next(model.policy.parameters()).fill_(float("nan"))
    trial = optuna.create_study().ask()
    callback = TrialEvalCallback(tiny_env, trial, seeds=[2_000_000], eval_every=1)
    callback.init_callback(model)
    assert callback.evaluate_now() is False and callback.is_diverged
    venv.close()


def test_bad_arguments_are_rejected(tmp_path):
    with pytest.raises(SystemExit):
        main(["tune", "--algo", "nope", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="n_evaluations"):
        TuneObjective(algo="dqn", timesteps=1, n_evaluations=2)
    from sb3_mqlc.tuning.study import create_pruner, create_sampler

    with pytest.raises(ValueError, match="unknown sampler"):
        create_sampler("grid")
    with pytest.raises(ValueError, match="unknown pruner"):
        create_pruner("hyperband")


def test_threads_share_the_cap_exactly(tmp_path):
    import time

    def objective(trial):
        time.sleep(0.05 * (trial.number % 3))
        return trial.suggest_float("x", 0, 1)

    storage = str(tmp_path / "threads.log")
    study = create_study(storage, "threads")
    lock = ClaimLock(storage, "threads")
    ran = optimize(study, objective, n_trials=10, max_total_trials=5, n_jobs=3, claim_lock=lock)
    assert len(ran) == 5 and sorted(t.number for t in study.trials) == list(range(5))
    assert all(t.state == TrialState.COMPLETE for t in study.trials)
