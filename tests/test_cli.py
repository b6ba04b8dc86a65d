"""The sb3-mqlc command line: train, save, evaluate."""

from __future__ import annotations

import pytest

from sb3_mqlc.cli import main

TINY_JSON = '{"controlled_vehicles": 2, "vehicles_count": 3, "duration": 4}'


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
            "--joint-steps",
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
            "--episodes",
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
            "--joint-steps",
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


def test_bad_input_is_rejected(tmp_path):
    with pytest.raises(SystemExit):
        main(["train", "--algo", "nope", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="--model"):
        main(["evaluate", "--algo", "dqn", "--scenario", "sparse"])
    with pytest.raises(ValueError, match="training seeds"):
        main(["train", "--out", str(tmp_path), "--seed", "-1", "--joint-steps", "1"])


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
            "--joint-steps",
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
            "--episodes",
            "1",
        ]
    )
    assert "1 episodes" in capsys.readouterr().out


def test_random_needs_no_training(tmp_path, capsys):
    with pytest.raises(ValueError, match="nothing to train"):
        main(["train", "--algo", "random", "--out", str(tmp_path)])
    main(["evaluate", "--algo", "random", "--scenario", "sparse", "--config", TINY_JSON, "--episodes", "2"])
    assert "2 episodes" in capsys.readouterr().out
