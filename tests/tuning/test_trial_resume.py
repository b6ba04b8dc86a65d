"""A tune trial killed with SIGKILL is resumed from its checkpoint by the same command, exactly."""

from __future__ import annotations

import json
import shutil
import sys

import optuna
import pytest
from optuna.trial import TrialState

from sb3_mqlc.cli import main
from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR
from tests.helpers import RANDOM_SEARCH_ARGS
from tests.test_resume import kill_after_first_checkpoint

from .conftest import TINY_JSON


def tune_args(out, fixed) -> list[str]:
    return [
        "tune",
        "--algo",
        "qcombo",
        "--scenario",
        "sparse",
        "--config",
        TINY_JSON,
        "--timesteps",
        "240",
        "--n-evaluations",
        "2",
        "--eval-episodes",
        "1",
        *RANDOM_SEARCH_ARGS,
        "--no-plots",
        "--n-trials",
        "1",
        "--seed",
        "3",
        "--study-name",
        "s",
        "--hyperparams",
        str(fixed),
        "--checkpoint-every",
        "40",
        "--out",
        str(out),
    ]


def load(out) -> optuna.Study:
    backend = optuna.storages.journal.JournalFileBackend(str(out / "study.log"))
    return optuna.load_study(study_name="s", storage=optuna.storages.JournalStorage(backend))


def fixed_settings(tmp_path):
    fixed = tmp_path / "fixed.yml"
    fixed.write_text("learning_starts: 10\npolicy_kwargs: {features_extractor_kwargs: {net_arch: [16, 16]}}\n")
    return fixed


def straight_trial(tmp_path, fixed):
    main(tune_args(tmp_path / "straight", fixed))
    (straight,) = load(tmp_path / "straight").trials
    assert straight.state == TrialState.COMPLETE
    return straight


def killed_study(tmp_path, fixed):
    killed = tmp_path / "killed"
    kill_after_first_checkpoint(
        [sys.executable, "-m", "sb3_mqlc.cli", *tune_args(killed, fixed)], killed / CHECKPOINT_DIR / "trial0"
    )
    assert [t.state for t in load(killed).trials] == [TrialState.RUNNING]
    return killed


def assert_ends_as_uninterrupted(killed, straight):
    first, resumed = load(killed).trials
    assert first.state == TrialState.FAIL
    assert resumed.state == TrialState.COMPLETE and resumed.user_attrs["resumes_trial"] == 0
    assert resumed.params == straight.params  # same parameters and seed: the same value
    assert resumed.intermediate_values == straight.intermediate_values
    assert resumed.value == straight.value


def test_killed_trial_is_requeued_and_ends_with_the_uninterrupted_value(tmp_path):
    fixed = fixed_settings(tmp_path)
    straight = straight_trial(tmp_path, fixed)
    killed = killed_study(tmp_path, fixed)
    main(tune_args(killed, fixed))  # the same command again
    assert_ends_as_uninterrupted(killed, straight)
    assert not (killed / CHECKPOINT_DIR / "trial0").exists()
    # the study's compute counts the trial that ran, not the killed one's span up to its requeue
    _, resumed = load(killed).trials
    report = json.loads((killed / "report.json").read_text())
    assert report["trials_duration_s"] == pytest.approx(resumed.duration.total_seconds(), abs=0.06)


def test_a_trial_killed_before_a_usable_checkpoint_starts_over(tmp_path):
    fixed = fixed_settings(tmp_path)
    straight = straight_trial(tmp_path, fixed)
    killed = killed_study(tmp_path, fixed)
    for path in (killed / CHECKPOINT_DIR / "trial0").iterdir():  # only the owner's record is left
        if path.name != "owner.json":
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    main(tune_args(killed, fixed))  # the same command again
    assert_ends_as_uninterrupted(killed, straight)


def test_requeue_running_restarts_a_trial_whose_folder_was_lost(tmp_path, capsys):
    fixed = fixed_settings(tmp_path)
    straight = straight_trial(tmp_path, fixed)
    killed = killed_study(tmp_path, fixed)
    shutil.rmtree(killed / CHECKPOINT_DIR)  # a study log carried to a fresh machine, without the trials' folders
    main([*tune_args(killed, fixed), "--n-trials", "0"])  # without the flag: the owner is unknown, nothing is taken
    assert [t.state for t in load(killed).trials] == [TrialState.RUNNING]
    main([*tune_args(killed, fixed), "--requeue-running"])
    assert "trial 0 was interrupted" in capsys.readouterr().out
    assert_ends_as_uninterrupted(killed, straight)
