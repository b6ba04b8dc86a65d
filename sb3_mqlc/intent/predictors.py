"""Trajectory predictors sharing one interface.

Every predictor maps histories ``(..., T_P, V, 2)`` of (x, y) positions [m] (frames one policy
step apart, oldest first, the last frame *now*) to positions ``(..., V, 2)`` [m] ``T_F``
(``horizon`` policy steps, 1 s at the env's 1 Hz) ahead, in the same frame as the input; an
optional presence mask ``(..., V)`` marks the real vehicles, and the output of an absent vehicle
is 0. The env feeds positions in the predictor frame of :mod:`sb3_mqlc.intent.features` (x
relative to the ego's current x, the road's y), which is also the frame the learned predictors
were trained in.

- :class:`ConstantVelocityPredictor`: ``p_t + horizon * (p_t - p_{t-1})``.
- :class:`PolynomialPredictor`: a least-squares polynomial in time per coordinate (degree 2 by
  default: constant acceleration through the three frames), evaluated ``horizon`` steps ahead.
- :class:`GCNGRUPredictor`: the paper's Table 1 — per frame a 2-layer dense GCN (256) over the
  vehicles and an FC 256, a GRU (256) over the frames, an FC to V x 2.
- :class:`LSTMPredictor`: Table 9's alternative — an LSTM (256) over the flattened frames, an FC
  to V x 2.

The two networks output a correction to the constant-velocity extrapolation (``residual=True``),
so an untrained network starts as the constant-velocity baseline; see ``docs/intention.md``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from sb3_mqlc.common.obs_layout import LANE_WIDTH, MAX_SPEED, X_RANGE

X_SCALE = X_RANGE[1]
"""Input scale of x [m] in the networks (the observation's x range, 200 m)."""
Y_SCALE = 6 * LANE_WIDTH
"""Input scale of y [m] in the networks (the 6-lane observation's y range, 24 m)."""


def _as_batch(history, mask) -> tuple[np.ndarray, np.ndarray, bool]:
    hist = np.asarray(history, dtype=np.float64)
    if hist.ndim < 3 or hist.shape[-1] != 2:
        raise ValueError(f"history must have shape (..., T_P, V, 2), got {hist.shape}")
    if mask is None:
        m = np.ones(hist.shape[:-3] + hist.shape[-2:-1], dtype=bool)
    else:
        m = np.asarray(mask, dtype=bool)
        if m.shape != hist.shape[:-3] + hist.shape[-2:-1]:
            raise ValueError(f"mask must have shape {hist.shape[:-3] + hist.shape[-2:-1]}, got {m.shape}")
    single = hist.ndim == 3
    return hist.reshape((-1,) + hist.shape[-3:]), m.reshape(-1, hist.shape[-2]), single


class TrajectoryPredictor:
    """The interface: ``predict(history (..., T_P, V, 2), mask (..., V) | None) -> (..., V, 2)``.

    :param horizon: T_F in policy steps
    """

    name: ClassVar[str] = "base"
    min_history: ClassVar[int] = 1

    def __init__(self, horizon: int = 1) -> None:
        if int(horizon) < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
        self.horizon = int(horizon)

    def predict(self, history, mask=None) -> np.ndarray:
        """Predicted positions [m] of every vehicle ``horizon`` steps ahead; absent ones are 0."""
        hist, m, single = _as_batch(history, mask)
        if hist.shape[1] < self.min_history:
            raise ValueError(f"{self.name} needs at least {self.min_history} history frames, got {hist.shape[1]}")
        out = self._predict(hist, m) * m[..., None]
        return out[0] if single else out.reshape(np.shape(history)[:-3] + out.shape[-2:])

    def _predict(self, hist: np.ndarray, mask: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class ConstantVelocityPredictor(TrajectoryPredictor):
    """``p_t + horizon * (p_t - p_{t-1})`` (the last frame alone with a 1-frame history)."""

    name = "constant_velocity"

    def _predict(self, hist, mask):
        if hist.shape[1] == 1:
            return hist[:, -1].copy()
        return hist[:, -1] + self.horizon * (hist[:, -1] - hist[:, -2])


class PolynomialPredictor(TrajectoryPredictor):
    """Least-squares polynomial of degree ``min(degree, T_P - 1)`` per coordinate, extrapolated.

    :param degree: polynomial degree (2: constant acceleration)
    :param horizon: T_F in policy steps
    """

    name = "polynomial"

    def __init__(self, degree: int = 2, horizon: int = 1) -> None:
        super().__init__(horizon)
        if int(degree) < 0:
            raise ValueError(f"degree must be an integer >= 0, got {degree!r}")
        self.degree = int(degree)

    def weights(self, frames: int) -> np.ndarray:
        """``(frames,)`` linear weights w with prediction = sum_k w_k p_k."""
        deg = min(self.degree, frames - 1)
        times = np.arange(frames, dtype=np.float64) - (frames - 1)
        vander = np.vander(times, deg + 1)
        target = np.vander(np.array([float(self.horizon)]), deg + 1)
        return (target @ np.linalg.pinv(vander))[0]

    def _predict(self, hist, mask):
        return np.einsum("t,btvc->bvc", self.weights(hist.shape[1]), hist)


def dense_gcn_adjacency(pos: torch.Tensor, mask: torch.Tensor, radius: float) -> torch.Tensor:
    """Normalised adjacency ``D^-1/2 (A + I) D^-1/2`` of ``(..., V, 2)`` scaled positions.

    Edges join present vehicles closer than ``radius`` (in scaled units); every node has a self-loop.
    """
    dist = torch.cdist(pos, pos)
    both = mask[..., :, None] * mask[..., None, :]
    adj = (dist < radius).to(pos.dtype) * both
    eye = torch.eye(pos.shape[-2], dtype=pos.dtype, device=pos.device)
    adj = torch.maximum(adj, eye.expand_as(adj))
    inv_sqrt = adj.sum(-1).rsqrt()
    return inv_sqrt[..., :, None] * adj * inv_sqrt[..., None, :]


class NeuralPredictor(nn.Module, TrajectoryPredictor):
    """Common part of the learned predictors: scaling, the residual on constant velocity, I/O.

    :param vehicles: V, the number of vehicles per history (the output is V x 2)
    :param history_length: T_P, the frames per history
    :param hidden: the hidden width (256 in the paper)
    :param horizon: T_F in policy steps
    :param residual: predict a correction to the constant-velocity extrapolation
    :param dt: the policy period [s] the predictor is meant for (metadata, checked by the env)
    :param inputs: node features per frame: ``"position_velocity"`` (scaled x, y, the displacement
        since the previous frame scaled by 40 m and 4 m, and presence) or ``"position"`` (scaled x,
        y and presence: Table 1's V x 2 plus the presence flag)
    """

    scale: torch.Tensor  # buffers: metres per unit of the scaled positions and steps
    step_scale: torch.Tensor

    min_history = 1
    INPUTS: ClassVar[dict[str, int]] = {"position": 3, "position_velocity": 5}

    def __init__(
        self,
        vehicles: int = 5,
        history_length: int = 3,
        hidden: int = 256,
        horizon: int = 1,
        residual: bool = True,
        dt: float = 1.0,
        inputs: str = "position_velocity",
    ) -> None:
        nn.Module.__init__(self)
        TrajectoryPredictor.__init__(self, horizon)
        for name, value in (("vehicles", vehicles), ("history_length", history_length), ("hidden", hidden)):
            if isinstance(value, bool) or int(value) < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        self.vehicles, self.history_length, self.hidden = int(vehicles), int(history_length), int(hidden)
        self.residual, self.dt = bool(residual), float(dt)
        if inputs not in self.INPUTS:
            raise ValueError(f"inputs must be one of {sorted(self.INPUTS)}, got {inputs!r}")
        self.inputs, self.in_features = inputs, self.INPUTS[inputs]
        self.register_buffer("scale", torch.tensor([X_SCALE, Y_SCALE], dtype=torch.float32))
        self.register_buffer("step_scale", torch.tensor([MAX_SPEED, LANE_WIDTH], dtype=torch.float32))

    def config(self) -> dict[str, Any]:
        """Constructor arguments (saved with the weights)."""
        return {
            "vehicles": self.vehicles,
            "history_length": self.history_length,
            "hidden": self.hidden,
            "horizon": self.horizon,
            "residual": self.residual,
            "dt": self.dt,
            "inputs": self.inputs,
        }

    def forward(self, history: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """``(B, T_P, V, 2)`` positions [m], mask ``(B, V)`` -> ``(B, V, 2)`` positions [m]."""
        b, t, v, _ = history.shape
        if (t, v) != (self.history_length, self.vehicles):
            raise ValueError(
                f"{self.name} was built for T_P={self.history_length}, V={self.vehicles}; "
                f"got a history of shape {tuple(history.shape)}"
            )
        m = history.new_ones(b, v) if mask is None else mask.to(history.dtype)
        parts = [history / self.scale]
        if self.inputs == "position_velocity":
            step = torch.zeros_like(history)
            if t > 1:
                step[:, 1:] = history[:, 1:] - history[:, :-1]
                step[:, 0] = step[:, 1]
            parts.append(step / self.step_scale)
        x = torch.cat(parts + [m[:, None, :, None].expand(b, t, v, 1)], dim=-1)
        x = x * m[:, None, :, None]
        delta = self.network(x, m).reshape(b, v, 2)
        if self.residual:
            base = history[:, -1]
            if t > 1:
                base = base + self.horizon * (history[:, -1] - history[:, -2])
        else:
            base = history[:, -1]
        return (base + delta) * m[..., None]

    def network(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """``(B, T_P, V, in_features)`` node features -> ``(B, V * 2)`` correction [m]."""
        raise NotImplementedError

    inference_threads: int | None = 1
    """torch CPU threads while :meth:`predict` runs (restored afterwards; ``None``: leave as is). The
    env predicts a batch of N agents per step: extra threads only add synchronisation, which on a
    busy CPU made one prediction 50x slower (139 ms against 2.5 ms on the shared 2-core machine)."""

    def _predict(self, hist, mask):
        param = next(self.parameters())
        threads = torch.get_num_threads()
        switch = self.inference_threads is not None and threads != self.inference_threads
        if switch:
            torch.set_num_threads(self.inference_threads)
        try:
            with torch.inference_mode():  # as no_grad, the same values, less bookkeeping per op
                out = self(
                    torch.as_tensor(hist, dtype=param.dtype, device=param.device),
                    torch.as_tensor(mask, device=param.device),
                )
        finally:
            if switch:
                torch.set_num_threads(threads)
        return out.cpu().numpy().astype(np.float64)


class GCNGRUPredictor(NeuralPredictor):
    """Table 1: per frame GCN(in -> 256) -> GCN(256 -> 256) -> readout -> FC 256; GRU 256; FC -> V x 2.

    Node features per ``inputs``; edges join present vehicles whose scaled positions are closer
    than ``radius`` (0.3 as in the authors' code).

    :param readout: ``"flatten"`` (concatenate the V node embeddings before the FC, which keeps
        which vehicle is which) or ``"mean"`` (masked mean-pool, the authors' code)
    :param radius: edge radius in scaled units
    :param skip: concatenate each node's input features to its GCN embedding before the readout,
        so the neighbourhood averaging of the GCN does not blur a vehicle's own motion
    """

    name = "gcn_gru"

    def __init__(
        self,
        vehicles: int = 5,
        history_length: int = 3,
        hidden: int = 256,
        horizon: int = 1,
        residual: bool = True,
        dt: float = 1.0,
        inputs: str = "position_velocity",
        readout: str = "flatten",
        radius: float = 0.3,
        skip: bool = True,
    ) -> None:
        super().__init__(vehicles, history_length, hidden, horizon, residual, dt, inputs)
        if readout not in ("flatten", "mean"):
            raise ValueError(f"readout must be 'flatten' or 'mean', got {readout!r}")
        self.readout, self.radius, self.skip = readout, float(radius), bool(skip)
        h = self.hidden
        self.gcn1, self.gcn2 = nn.Linear(self.in_features, h), nn.Linear(h, h)
        node = h + (self.in_features if self.skip else 0)
        self.fc1 = nn.Linear(node * (self.vehicles if readout == "flatten" else 1), h)
        self.gru = nn.GRU(h, h, batch_first=True)
        self.fc2 = nn.Linear(h, self.vehicles * 2)
        nn.init.zeros_(self.fc2.weight)
        nn.init.zeros_(self.fc2.bias)

    def config(self) -> dict[str, Any]:
        return {**super().config(), "readout": self.readout, "radius": self.radius, "skip": self.skip}

    def network(self, x, mask):
        b, t, v, _ = x.shape
        m = mask[:, None, :].expand(b, t, v)
        adj = dense_gcn_adjacency(x[..., :2], m, self.radius)
        h = torch.relu(adj @ self.gcn1(x))
        h = torch.relu(adj @ self.gcn2(h)) * m[..., None]
        if self.skip:
            h = torch.cat([h, x], dim=-1)
        if self.readout == "flatten":
            h = h.reshape(b, t, -1)
        else:
            h = h.sum(-2) / m.sum(-1, keepdim=True).clamp(min=1.0)
        h = torch.relu(self.fc1(h))
        out, _ = self.gru(h)
        return self.fc2(torch.relu(out[:, -1]))


class LSTMPredictor(NeuralPredictor):
    """Table 9's alternative: LSTM (256) over the flattened frames (V x node features), FC -> V x 2."""

    name = "lstm"

    def __init__(
        self,
        vehicles: int = 5,
        history_length: int = 3,
        hidden: int = 256,
        horizon: int = 1,
        residual: bool = True,
        dt: float = 1.0,
        inputs: str = "position_velocity",
    ) -> None:
        super().__init__(vehicles, history_length, hidden, horizon, residual, dt, inputs)
        self.lstm = nn.LSTM(self.vehicles * self.in_features, self.hidden, batch_first=True)
        self.fc = nn.Linear(self.hidden, self.vehicles * 2)
        nn.init.zeros_(self.fc.weight)
        nn.init.zeros_(self.fc.bias)

    def network(self, x, mask):
        b, t, v, f = x.shape
        out, _ = self.lstm(x.reshape(b, t, v * f))
        return self.fc(out[:, -1])


NEURAL_PREDICTORS: dict[str, type[NeuralPredictor]] = {"gcn_gru": GCNGRUPredictor, "lstm": LSTMPredictor}
BASELINE_PREDICTORS: dict[str, type[TrajectoryPredictor]] = {
    "constant_velocity": ConstantVelocityPredictor,
    "polynomial": PolynomialPredictor,
}


def make_predictor(kind: str, **kwargs: Any) -> TrajectoryPredictor:
    """A fresh (untrained, for the networks) predictor of ``kind``; ``ValueError`` for unknown kinds."""
    classes = {**NEURAL_PREDICTORS, **BASELINE_PREDICTORS}
    if kind not in classes:
        raise ValueError(f"unknown predictor {kind!r}; choose one of {sorted(classes)}")
    return classes[kind](**kwargs)
