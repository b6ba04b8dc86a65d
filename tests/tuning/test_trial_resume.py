"""A tune trial killed with SIGKILL is resumed from its checkpoint by the same command, exactly."""

from __future__ import annotations

import sys

import optuna
from optuna.trial import TrialState

from sb3_mqlc.cli import main
from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR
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
        "--sampler",
        "random",
        "--pruner",
        "none",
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


def test_killed_trial_is_requeued_and_ends_with_the_uninterrupted_value(tmp_path):
    fixed = tmp_path / "fixed.yml"
    fixed.write_text("learning_starts: 10\npolicy_kwargs: {features_extractor_kwargs: {net_arch: [16, 16]}}\n")
    main(tune_args(tmp_path / "straight", fixed))
    (straight,) = load(tmp_path / "straight").trials
    assert straight.state == TrialState.COMPLETE
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "sb3_mqlc.cli", *tune_args(killed, fixed)]
    kill_after_first_checkpoint(cmd, killed / CHECKPOINT_DIR / "trial0")
    assert [t.state for t in load(killed).trials] == [TrialState.RUNNING]
    main(tune_args(killed, fixed))  # the same command again
    first, resumed = load(killed).trials
    assert first.state == TrialState.FAIL
    assert resumed.state == TrialState.COMPLETE and resumed.user_attrs["resumes_trial"] == 0
    assert resumed.params == straight.params
    assert resumed.intermediate_values == straight.intermediate_values
    assert resumed.value == straight.value
    assert not (killed / CHECKPOINT_DIR / "trial0").exists()
