"""The observation layout shared by the environment and the policies.

One place defines the feature order and the normalisation ranges, so that the env (which writes
observations) and the algorithm (which reads speeds and positions out of them for urgency and for
the graph edges) cannot drift apart. Any env that emits this layout works with MQLC.

An observation of one agent is a ``(V, F)`` float32 array, row 0 the agent itself and rows 1..V-1
its nearest neighbours sorted by longitudinal distance, absent rows all zeros. It follows
highway-env's ``KinematicObservation`` defaults exactly:

- ``presence`` is 1 for a real vehicle, 0 for padding;
- row 0 (the ego) holds absolute ``x, y, vx, vy``; the other rows hold values relative to the ego;
- every value is mapped linearly to [-1, 1] from its range below, then clipped to [-1, 1]:
  ``x`` in ±5·MAX_SPEED m, ``y`` in ±lanes·lane_width m, ``vx`` and ``vy`` in ±2·MAX_SPEED m/s;
- with intention on, ``pred_x, pred_y`` (the predicted position T_F ahead, relative to the ego's
  current position) use the ``x`` and ``y`` ranges.

Because the ego's absolute ``x`` saturates at 1 after 200 m, policies should place the ego at the
origin of the graph and read the others' relative positions (:func:`relative_positions`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

MAX_SPEED = 40.0
"""highway-env's ``Vehicle.MAX_SPEED`` [m/s], which sets the normalisation ranges."""

LANE_WIDTH = 4.0
"""highway-env's ``AbstractLane.DEFAULT_WIDTH`` [m]."""

BASE_FEATURES: tuple[str, ...] = ("presence", "x", "y", "vx", "vy")
INTENTION_FEATURES: tuple[str, ...] = ("pred_x", "pred_y")

X_RANGE = (-5.0 * MAX_SPEED, 5.0 * MAX_SPEED)
V_RANGE = (-2.0 * MAX_SPEED, 2.0 * MAX_SPEED)


def y_range(lanes_count: int) -> tuple[float, float]:
    """The normalisation range of ``y`` [m] on a road of ``lanes_count`` lanes."""
    return (-LANE_WIDTH * lanes_count, LANE_WIDTH * lanes_count)


@dataclass(frozen=True)
class ObservationLayout:
    """Feature order and ranges of a ``(V, F)`` per-agent observation.

    :param vehicles_count: V, the number of observed vehicles (ego included)
    :param lanes_count: lanes of the road, which sets the ``y`` range
    :param intention: whether ``pred_x, pred_y`` follow the base features
    """

    vehicles_count: int = 5
    lanes_count: int = 6
    intention: bool = False

    @property
    def features(self) -> tuple[str, ...]:
        return BASE_FEATURES + (INTENTION_FEATURES if self.intention else ())

    @property
    def features_count(self) -> int:
        return len(self.features)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Normalisation range [m or m/s] of every normalised feature."""
        out = {"x": X_RANGE, "y": y_range(self.lanes_count), "vx": V_RANGE, "vy": V_RANGE}
        if self.intention:
            out["pred_x"], out["pred_y"] = out["x"], out["y"]
        return out


def normalize(value: np.ndarray, low: float, high: float) -> np.ndarray:
    """Map ``value`` from [low, high] to [-1, 1] (highway-env's ``lmap``), without clipping."""
    return -1.0 + (value - low) * 2.0 / (high - low)


def denormalize(value: Any, low: float, high: float) -> Any:
    """Inverse of :func:`normalize`; works on NumPy arrays and torch tensors alike."""
    return low + (value + 1.0) * (high - low) / 2.0


def relative_positions(obs: Any) -> Any:
    """Normalised (x, y) of every row relative to the ego, the ego at (0, 0).

    :param obs: ``(..., V, F)`` observations (NumPy or torch)
    :return: ``(..., V, 2)``; absent rows stay 0
    """
    pos = obs[..., 1:3] * 1.0
    pos[..., 0, :] = 0.0
    return pos
