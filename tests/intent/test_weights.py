"""Predictor weights: round trip, shipped defaults, clear errors for missing and corrupt files."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from sb3_mqlc.intent.predictors import ConstantVelocityPredictor, GCNGRUPredictor, LSTMPredictor
from sb3_mqlc.intent.weights import (
    DEFAULT_WEIGHTS,
    load_predictor,
    read_weights,
    resolve_predictor,
    save_predictor,
    validate_intention,
)


def perturbed(predictor):
    with torch.no_grad():
        for p in predictor.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return predictor


@pytest.mark.parametrize(
    "predictor",
    [
        GCNGRUPredictor(vehicles=4, history_length=2, hidden=8, readout="mean", radius=0.5),
        LSTMPredictor(vehicles=3, history_length=3, hidden=8),
    ],
)
def test_round_trip(tmp_path, predictor):
    torch.manual_seed(0)
    perturbed(predictor)
    path = save_predictor(predictor, tmp_path / "w.pt", meta={"note": "test"})
    loaded = load_predictor(path)
    assert type(loaded) is type(predictor) and loaded.config() == predictor.config()
    assert loaded.meta == {"note": "test"}
    for (k, a), (_, b) in zip(predictor.state_dict().items(), loaded.state_dict().items()):
        assert torch.equal(a, b), k
    hist = np.random.default_rng(0).normal(scale=20, size=(5, predictor.history_length, predictor.vehicles, 2))
    np.testing.assert_allclose(loaded.predict(hist), predictor.predict(hist), rtol=1e-6, atol=1e-6)
    # the file is a plain dict: loadable with weights_only=True
    assert torch.load(path, weights_only=True)["kind"] == predictor.name


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_predictor(tmp_path / "nope.pt")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        resolve_predictor(str(tmp_path / "nope.pt"))


def test_corrupt_file(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"this is not a torch file")
    with pytest.raises(ValueError, match="not a readable sb3_mqlc predictor weights file"):
        load_predictor(bad)
    good = save_predictor(LSTMPredictor(vehicles=2, history_length=2, hidden=4), tmp_path / "good.pt")
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    with pytest.raises(ValueError, match="not a readable"):
        load_predictor(truncated)


def test_wrong_content(tmp_path):
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(ValueError, match="format"):
        read_weights(other)
    payload = torch.load(
        save_predictor(LSTMPredictor(vehicles=2, history_length=2, hidden=4), tmp_path / "x.pt"), weights_only=True
    )
    payload["state_dict"]["fc.weight"] = torch.zeros(1, 1)
    torch.save(payload, tmp_path / "mismatch.pt")
    with pytest.raises(ValueError, match="do not fit"):
        load_predictor(tmp_path / "mismatch.pt")
    payload["kind"] = "transformer"
    torch.save(payload, tmp_path / "kind.pt")
    with pytest.raises(ValueError, match="kind"):
        load_predictor(tmp_path / "kind.pt")


def test_validate_and_resolve_intention(tmp_path):
    for value in (None, "gcn_gru", "lstm", "constant_velocity", "polynomial"):
        validate_intention(value)
    with pytest.raises(ValueError, match="intention must be"):
        validate_intention("kalman")
    with pytest.raises(ValueError, match="intention must be"):
        validate_intention(3)
    with pytest.raises(FileNotFoundError):
        validate_intention(str(tmp_path / "missing.pt"))
    assert isinstance(resolve_predictor("constant_velocity"), ConstantVelocityPredictor)
    path = save_predictor(GCNGRUPredictor(vehicles=5, history_length=3, hidden=4), tmp_path / "g.pt")
    assert isinstance(resolve_predictor(str(path), vehicles=5, history_length=3, dt=1.0), GCNGRUPredictor)
    with pytest.raises(ValueError, match="vehicles=5.*vehicles=4"):
        resolve_predictor(str(path), vehicles=4)
    with pytest.raises(ValueError, match="dt"):
        resolve_predictor(str(path), dt=0.5)


@pytest.mark.parametrize("kind", sorted(DEFAULT_WEIGHTS))
def test_shipped_weights_load_with_weights_only(kind):
    path = DEFAULT_WEIGHTS[kind]
    assert path.is_file(), f"default weights {path} are not shipped"
    assert path.stat().st_size < 5_000_000
    predictor = load_predictor(path)
    assert predictor.name == kind and (predictor.vehicles, predictor.history_length, predictor.dt) == (5, 3, 1.0)
    assert "train" in predictor.meta
