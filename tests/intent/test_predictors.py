"""Predictor interface: shapes for every V and T_P, baselines' exactness, training lowers the loss."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.predictors import (
    ConstantVelocityPredictor,
    GCNGRUPredictor,
    LSTMPredictor,
    PolynomialPredictor,
    dense_gcn_adjacency,
    make_predictor,
)
from sb3_mqlc.intent.training import TrainConfig, dataset_mse, train_predictor

KINDS = ["gcn_gru", "lstm", "constant_velocity", "polynomial"]


def build(kind, v, t_p, hidden=8):
    if kind in ("gcn_gru", "lstm"):
        return make_predictor(kind, vehicles=v, history_length=t_p, hidden=hidden)
    return make_predictor(kind)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("v", [1, 2, 5, 7])
@pytest.mark.parametrize("t_p", [1, 2, 3, 4])
def test_shapes_single_and_batched(kind, v, t_p):
    p = build(kind, v, t_p)
    rng = np.random.default_rng(0)
    hist = rng.normal(scale=30.0, size=(t_p, v, 2))
    out = p.predict(hist)
    assert out.shape == (v, 2) and np.isfinite(out).all()
    batch = rng.normal(scale=30.0, size=(4, t_p, v, 2))
    mask = np.ones((4, v), dtype=bool)
    mask[1, -1] = False
    out = p.predict(batch, mask)
    assert out.shape == (4, v, 2)
    assert (out[1, -1] == 0).all()  # absent vehicles predict 0
    assert p.predict(batch.reshape(2, 2, t_p, v, 2), mask.reshape(2, 2, v)).shape == (2, 2, v, 2)


def test_neural_forward_is_batched_and_checks_its_shape():
    for cls in (GCNGRUPredictor, LSTMPredictor):
        p = cls(vehicles=5, history_length=3, hidden=16)
        out = p(torch.zeros(6, 3, 5, 2), torch.ones(6, 5, dtype=torch.bool))
        assert out.shape == (6, 5, 2)
        with pytest.raises(ValueError, match="T_P=3, V=5"):
            p(torch.zeros(6, 3, 4, 2))


def test_untrained_networks_start_as_constant_velocity():
    rng = np.random.default_rng(1)
    hist = rng.normal(scale=20.0, size=(8, 3, 5, 2))
    cv = ConstantVelocityPredictor().predict(hist)
    for kind in ("gcn_gru", "lstm"):
        np.testing.assert_allclose(build(kind, 5, 3).predict(hist), cv, atol=1e-4)


def test_gcn_gru_mean_readout_and_positions_mode():
    p = GCNGRUPredictor(vehicles=3, history_length=3, hidden=8, readout="mean", residual=False)
    assert p.predict(np.ones((3, 3, 2))).shape == (3, 2)
    with pytest.raises(ValueError, match="readout"):
        GCNGRUPredictor(readout="max")


def test_constant_velocity_and_polynomial_are_exact_on_their_models():
    t = np.arange(3.0) - 2.0
    line = np.stack([10 + 20 * t, 4 + 0.5 * t], axis=-1)[:, None, :]
    np.testing.assert_allclose(ConstantVelocityPredictor().predict(line), [[30.0, 4.5]])
    parabola = np.stack([10 + 20 * t + 1.5 * t**2, 4 - 0.25 * t**2], axis=-1)[:, None, :]
    np.testing.assert_allclose(PolynomialPredictor(degree=2).predict(parabola), [[31.5, 3.75]], atol=1e-9)
    np.testing.assert_allclose(PolynomialPredictor(degree=1).predict(line), [[30.0, 4.5]], atol=1e-9)
    np.testing.assert_allclose(ConstantVelocityPredictor(horizon=2).predict(line), [[50.0, 5.0]])


def test_adjacency_links_only_close_present_vehicles():
    pos = torch.tensor([[0.0, 0.0], [0.1, 0.0], [1.0, 0.0]])
    adj = dense_gcn_adjacency(pos, torch.tensor([1.0, 1.0, 1.0]), radius=0.3)
    assert adj[0, 1] > 0 and adj[0, 2] == 0 and torch.all(torch.diagonal(adj) > 0)
    adj = dense_gcn_adjacency(pos, torch.tensor([1.0, 0.0, 1.0]), radius=0.3)
    assert adj[0, 1] == 0 and adj[1, 1] == 1.0


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown predictor"):
        make_predictor("kalman")
    with pytest.raises(ValueError, match="horizon"):
        ConstantVelocityPredictor(horizon=0)
    with pytest.raises(ValueError, match="vehicles"):
        GCNGRUPredictor(vehicles=0)
    with pytest.raises(ValueError, match="shape"):
        ConstantVelocityPredictor().predict(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="mask"):
        ConstantVelocityPredictor().predict(np.zeros((3, 5, 2)), np.ones(4, dtype=bool))


def tiny_dataset(samples=96, v=3, t_p=3, seed=0):
    """Vehicles braking or accelerating at a rate set by the gap to a leader: CV cannot know it."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-60, 60, size=(samples, v))
    speed = rng.uniform(-5, 5, size=(samples, v))
    acc = np.clip(0.05 * (x0 - x0.mean(-1, keepdims=True)), -3, 3)
    times = np.arange(t_p + 1.0) - (t_p - 1)
    x = x0[:, None] + speed[:, None] * times[None, :, None] + 0.5 * acc[:, None] * times[None, :, None] ** 2
    y = np.broadcast_to(rng.integers(-2, 3, size=(samples, 1, v)) * 4.0, x.shape)
    pos = np.stack([x, y], axis=-1).astype(np.float32)
    episode = np.arange(samples) // 8
    zeros = np.zeros(samples, dtype=np.int64)
    return TrajectoryDataset(pos[:, :t_p], np.ones((samples, v), dtype=bool), pos[:, t_p], episode, zeros, zeros)


@pytest.mark.parametrize("kind", ["gcn_gru", "lstm"])
def test_training_lowers_the_loss_on_a_tiny_generated_set(kind):
    data = tiny_dataset()
    config = TrainConfig(epochs=15, batch_size=16, lr=3e-3, val_fraction=0.25, patience=15, progress=False)
    predictor, report = train_predictor(kind, data, config, hidden=32)
    history = report["history"]["train_mse"]
    assert history[-1] < 0.7 * history[0]
    assert report["best_val_mse"] < report["constant_velocity_val_mse"]
    assert report["best_val_mse"] == pytest.approx(min(report["history"]["val_mse"]))
    _, val = data.split_episodes(0.25, seed=0)
    assert dataset_mse(predictor, val) == pytest.approx(report["best_val_mse"], rel=1e-4)


def test_early_stopping_stops_and_config_is_checked():
    data = tiny_dataset(samples=32)
    config = TrainConfig(epochs=50, batch_size=16, lr=1e-9, val_fraction=0.25, patience=2, progress=False)
    _, report = train_predictor("lstm", data, config, hidden=8)
    assert report["epochs_run"] < 50
    with pytest.raises(ValueError, match="val_fraction"):
        TrainConfig(val_fraction=1.0)
    with pytest.raises(ValueError, match="only learned"):
        train_predictor("polynomial", data, config)


def test_predict_runs_on_one_thread_and_restores_the_setting():
    p = GCNGRUPredictor(vehicles=2, history_length=2, hidden=4)
    torch.set_num_threads(2)  # the autouse fixture restores the session's setting afterwards
    seen = []
    original = p.network

    def spy(x, mask):
        seen.append(torch.get_num_threads())
        return original(x, mask)

    p.network = spy
    p.predict(np.zeros((2, 2, 2)))
    assert seen == [1] and torch.get_num_threads() == 2
