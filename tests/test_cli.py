"""The sb3-mqlc command line: train, save, evaluate."""

from __future__ import annotations

import pytest

from sb3_mqlc.cli import main

TINY_JSON = '{"controlled_vehicles": 2, "vehicles_count": 3, "duration": 4}'


def test_train_then_evaluate(tmp_path, capsys):
    main(["train", "--algo", "dqn", "--scenario", "sparse", "--config", TINY_JSON, "--joint-steps", "30",
          "--out", str(tmp_path), "--seed", "1"])
    assert (tmp_path / "model.zip").is_file()
    main(["evaluate", "--algo", "dqn", "--model", str(tmp_path / "model.zip"), "--scenario", "sparse",
          "--config", TINY_JSON, "--episodes", "2"])
    out = capsys.readouterr().out
    assert "Length" in out and "Speed" in out and "Reward" in out and "2 episodes" in out


def test_hyperparams_file_is_used(tmp_path):
    (tmp_path / "hp.yml").write_text("learning_rate: 0.001\nbatch_size: 8\n")
    main(["train", "--algo", "dqn", "--scenario", "sparse", "--config", TINY_JSON, "--joint-steps", "10",
          "--out", str(tmp_path), "--hyperparams", str(tmp_path / "hp.yml")])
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
