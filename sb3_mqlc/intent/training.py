"""MSE training of the learned predictors with a validation split and early stopping."""

from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass
from typing import Any

import torch

from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.predictors import NEURAL_PREDICTORS, ConstantVelocityPredictor, NeuralPredictor, make_predictor


@dataclass
class TrainConfig:
    """Optimisation settings.

    :param epochs: at most this many passes over the training samples
    :param batch_size: samples per Adam step
    :param lr: Adam learning rate
    :param weight_decay: Adam weight decay
    :param val_fraction: share of the *episodes* held out for validation (no episode on both sides)
    :param patience: stop after this many epochs without a lower validation MSE; the best epoch's
        parameters are kept
    :param seed: torch and split seed
    :param device: torch device
    :param progress: show a progress bar over epochs
    :param threads: torch CPU threads (``None``: leave torch's setting)
    """

    epochs: int = 100
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 0.0
    val_fraction: float = 0.15
    patience: int = 10
    seed: int = 0
    device: str = "cpu"
    progress: bool = True
    threads: int | None = None

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "patience"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {getattr(self, name)!r}")
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError(f"val_fraction must lie in (0, 1), got {self.val_fraction!r}")
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr!r}")


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean squared error [m^2] per coordinate over present vehicles."""
    m = mask.to(pred.dtype)[..., None]
    return (((pred - target) ** 2) * m).sum() / (2.0 * m.sum()).clamp(min=1.0)


def _tensors(data: TrajectoryDataset, device: str) -> tuple[torch.Tensor, ...]:
    return (
        torch.as_tensor(data.history, dtype=torch.float32, device=device),
        torch.as_tensor(data.mask, dtype=torch.bool, device=device),
        torch.as_tensor(data.target, dtype=torch.float32, device=device),
    )


def dataset_mse(predictor: NeuralPredictor, data: TrajectoryDataset, batch_size: int = 4096) -> float:
    """Masked MSE [m^2] of ``predictor`` over ``data`` (no gradients)."""
    device = next(predictor.parameters()).device
    hist, mask, target = _tensors(data, str(device))
    total, count = 0.0, 0.0
    was_training = predictor.training
    predictor.eval()
    with torch.no_grad():
        for i in range(0, len(hist), batch_size):
            sl = slice(i, i + batch_size)
            n = float(mask[sl].sum()) * 2.0
            total += float(masked_mse(predictor(hist[sl], mask[sl]), target[sl], mask[sl])) * n
            count += n
    predictor.train(was_training)
    return total / max(count, 1.0)


def train_predictor(
    kind: str,
    data: TrajectoryDataset,
    config: TrainConfig | None = None,
    val_data: TrajectoryDataset | None = None,
    **predictor_kwargs: Any,
) -> tuple[NeuralPredictor, dict[str, Any]]:
    """Train a fresh ``kind`` predictor ("gcn_gru" or "lstm") on ``data`` with MSE.

    :param val_data: validation samples; by default ``config.val_fraction`` of ``data``'s episodes
    :param predictor_kwargs: constructor arguments (V and T_P are read from the data)
    :return: the predictor with its best-validation parameters (eval mode) and a report dict
    """
    config = config or TrainConfig()
    if kind not in NEURAL_PREDICTORS:
        raise ValueError(f"only learned predictors train; got {kind!r}, choose one of {sorted(NEURAL_PREDICTORS)}")
    if config.threads is not None:
        torch.set_num_threads(int(config.threads))
    torch.manual_seed(config.seed)
    if val_data is None:
        train_data, val_data = data.split_episodes(config.val_fraction, seed=config.seed)
    else:
        train_data = data
    if len(train_data) == 0 or len(val_data) == 0:
        raise ValueError(f"need training and validation samples, got {len(train_data)} and {len(val_data)}")
    _, t_p, v, _ = train_data.history.shape
    predictor = make_predictor(kind, vehicles=v, history_length=t_p, **predictor_kwargs)
    if not isinstance(predictor, NeuralPredictor):
        raise ValueError(f"{kind!r} is not a learned predictor; kinds with weights: gcn_gru, lstm")
    predictor = predictor.to(config.device)
    optimizer = torch.optim.Adam(predictor.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    hist, mask, target = _tensors(train_data, config.device)
    generator = torch.Generator().manual_seed(config.seed)
    cv = ConstantVelocityPredictor(predictor.horizon)
    cv_pred = cv.predict(val_data.history, val_data.mask)
    cv_val = float(
        (((cv_pred - val_data.target) ** 2) * val_data.mask[..., None]).sum() / max(2.0 * val_data.mask.sum(), 1.0)
    )
    history: dict[str, list[float]] = {"train_mse": [], "val_mse": []}
    best_val, best_epoch, best_state, stale = float("inf"), -1, None, 0
    epochs = range(config.epochs)
    bar = None
    if config.progress:
        from tqdm.auto import tqdm

        bar = tqdm(epochs, desc=f"train {kind}", unit="epoch")
        epochs = bar
    start = time.perf_counter()
    for epoch in epochs:
        predictor.train()
        order = torch.randperm(len(hist), generator=generator).to(config.device)
        total, count = 0.0, 0
        for i in range(0, len(order), config.batch_size):
            idx = order[i : i + config.batch_size]
            loss = masked_mse(predictor(hist[idx], mask[idx]), target[idx], mask[idx])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(idx)
            count += len(idx)
        val = dataset_mse(predictor, val_data)
        history["train_mse"].append(total / count)
        history["val_mse"].append(val)
        if val < best_val:
            best_val, best_epoch, stale = val, epoch, 0
            best_state = copy.deepcopy(predictor.state_dict())
        else:
            stale += 1
        if bar is not None:
            bar.set_postfix(train=f"{total / count:.4f}", val=f"{val:.4f}", best=f"{best_val:.4f}", cv=f"{cv_val:.4f}")
        if stale >= config.patience:
            break
    if bar is not None:
        bar.close()
    if best_state is not None:
        predictor.load_state_dict(best_state)
    report = {
        "kind": kind,
        "config": asdict(config),
        "predictor": predictor.config(),
        "train_samples": len(train_data),
        "val_samples": len(val_data),
        "train_episodes": int(len(train_data.episodes)),
        "val_episodes": int(len(val_data.episodes)),
        "epochs_run": len(history["val_mse"]),
        "best_epoch": best_epoch,
        "best_val_mse": best_val,
        "constant_velocity_val_mse": cv_val,
        "seconds": time.perf_counter() - start,
        "history": {k: [float(x) for x in vals] for k, vals in history.items()},
    }
    return predictor.eval(), report
