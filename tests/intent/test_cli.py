"""``sb3-mqlc predictor collect | train | evaluate`` end to end on a tiny scenario."""

from __future__ import annotations

import json

import pytest

from sb3_mqlc.cli import main
from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.weights import load_predictor
from tests.helpers import TINY_JSON


def test_collect_train_evaluate(tmp_path, capsys):
    train, test = tmp_path / "train.npz", tmp_path / "test.npz"
    main(
        [
            "predictor",
            "collect",
            "--scenario",
            "sparse",
            "--episodes",
            "3",
            "--seed",
            "0",
            "--config",
            TINY_JSON,
            "--out",
            str(train),
            "--no-progress",
        ]
    )
    main(
        [
            "predictor",
            "collect",
            "--scenario",
            "sparse",
            "--episodes",
            "1",
            "--seed",
            "100",
            "--config",
            TINY_JSON,
            "--out",
            str(test),
            "--no-progress",
        ]
    )
    data = TrajectoryDataset.load(train)
    assert data.meta["seeds"] == [0, 2] and data.meta["config"]["vehicles_count"] == 3
    weights = tmp_path / "w.pt"
    main(
        [
            "predictor",
            "train",
            "--kind",
            "gcn_gru",
            "--data",
            str(train),
            "--out",
            str(weights),
            "--epochs",
            "2",
            "--hidden",
            "8",
            "--val-fraction",
            "0.34",
            "--no-progress",
        ]
    )
    predictor = load_predictor(weights)
    assert predictor.hidden == 8 and predictor.meta["train"]["epochs_run"] <= 2
    table, metrics = tmp_path / "t.md", tmp_path / "m.json"
    main(
        [
            "predictor",
            "evaluate",
            "--data",
            str(test),
            "--weights",
            f"gcn_gru={weights}",
            "--markdown",
            str(table),
            "--json",
            str(metrics),
        ]
    )
    out = capsys.readouterr().out
    assert "| sparse | gcn_gru |" in out and "constant_velocity" in out and "polynomial" in out
    assert table.read_text().startswith("| scenario | predictor |")
    results = json.loads(metrics.read_text())
    assert set(results[0]["results"]) == {"gcn_gru", "constant_velocity", "polynomial"}
    assert all(r["ade"] == r["fde"] >= 0 for r in results[0]["results"].values())


def test_errors(tmp_path, capsys):
    data = tmp_path / "d.npz"
    data.write_bytes(b"")
    for argv, message in [
        (["predictor", "train", "--data", str(tmp_path / "none.npz"), "--out", "w.pt"], "no such file"),
        (["predictor", "evaluate", "--data", str(data), "--weights", "no_equals_sign"], "expected NAME=PATH"),
        (["predictor", "collect", "--scenario", "crowded", "--out", "x.npz"], "invalid choice: 'crowded'"),
        (["predictor", "collect", "--episodes", "0", "--out", "x.npz"], "--episodes: must be >= 1, got 0"),
    ]:
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2 and message in capsys.readouterr().err
