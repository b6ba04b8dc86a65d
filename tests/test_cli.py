"""The sb3-mqlc command line: train, save, evaluate."""

from __future__ import annotations

import re

import pytest

from sb3_mqlc.cli import main
from tests.helpers import TINY_JSON


def test_train_then_evaluate(tmp_path, capsys):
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
            "30",
            "--out",
            str(tmp_path),
            "--seed",
            "1",
        ]
    )
    assert (tmp_path / "model.zip").is_file()
    main(
        [
            "evaluate",
            "--algo",
            "dqn",
            "--model",
            str(tmp_path / "model.zip"),
            "--scenario",
            "sparse",
            "--config",
            TINY_JSON,
            "--eval-episodes",
            "2",
        ]
    )
    out = capsys.readouterr().out
    assert "Length" in out and "Speed" in out and "Reward" in out and "2 episodes" in out


def test_hyperparams_file_is_used(tmp_path):
    (tmp_path / "hp.yml").write_text("learning_rate: 0.001\nbatch_size: 8\n")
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
            str(tmp_path),
            "--hyperparams",
            str(tmp_path / "hp.yml"),
        ]
    )
    from stable_baselines3 import DQN

    model = DQN.load(tmp_path / "model.zip")
    assert model.batch_size == 8 and model.learning_rate == 0.001


ERROR = re.compile(r"^sb3-mqlc( \w+)*: error: ", re.MULTILINE)
"""argparse's error line (``sb3-mqlc: error:`` or, for a subcommand's argument, ``sb3-mqlc train: error:``)."""


def assert_clean_error(capsys, argv: list[str], message: str) -> None:
    """``main(argv)`` exits with status 2 and ``message`` on an ``sb3-mqlc ...: error:`` line, no traceback."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    assert ERROR.search(err) and message in err and "Traceback" not in err, err


def test_bad_input_is_rejected(tmp_path, capsys):
    assert_clean_error(capsys, ["train", "--algo", "nope", "--out", str(tmp_path)], "invalid choice: 'nope'")
    assert_clean_error(capsys, ["evaluate", "--algo", "dqn", "--scenario", "sparse"], "--model is required")
    assert_clean_error(capsys, ["train", "--out", str(tmp_path), "--seed", "-1"], "training seed must lie in [0, 999]")


def test_mqlc_train_and_evaluate_use_its_intention_env(tmp_path, capsys):
    main(
        [
            "train",
            "--algo",
            "mqlc",
            "--scenario",
            "sparse",
            "--config",
            TINY_JSON,
            "--timesteps",
            "20",
            "--out",
            str(tmp_path),
        ]
    )
    from sb3_mqlc import MQLC

    model = MQLC.load(tmp_path / "model.zip")
    assert model.observation_space.shape == (2, 5, 7)  # mqlc's row runs with intention="gcn_gru"
    main(
        [
            "evaluate",
            "--algo",
            "mqlc",
            "--model",
            str(tmp_path / "model.zip"),
            "--scenario",
            "sparse",
            "--config",
            TINY_JSON,
            "--eval-episodes",
            "1",
        ]
    )
    assert "1 episodes" in capsys.readouterr().out


def test_random_needs_no_training(tmp_path, capsys):
    assert_clean_error(capsys, ["train", "--algo", "random", "--out", str(tmp_path)], "'random' has nothing to train")
    main(["evaluate", "--algo", "random", "--scenario", "sparse", "--config", TINY_JSON, "--eval-episodes", "2"])
    assert "2 episodes" in capsys.readouterr().out


def test_train_refuses_to_overwrite_a_model_without_force(tmp_path, capsys):
    args = [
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
        str(tmp_path),
    ]
    main(args)
    before = (tmp_path / "model.zip").stat().st_mtime_ns
    assert_clean_error(capsys, args, "model.zip exists; pass --force to overwrite it")
    assert (tmp_path / "model.zip").stat().st_mtime_ns == before
    main([*args, "--force"])
    assert (tmp_path / "model.zip").stat().st_mtime_ns != before
