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

    def index(self, name: str) -> int:
        return self.features.index(name)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Normalisation range [m or m/s] of every normalised feature."""
        out = {"x": X_RANGE, "y": y_range(self.lanes_count), "vx": V_RANGE, "vy": V_RANGE}
        if self.intention:
            out["pred_x"], out["pred_y"] = out["x"], out["y"]
        return out

    @classmethod
    def from_shape(cls, shape: tuple[int, ...], lanes_count: int = 6) -> ObservationLayout:
        """Infer the layout from an observation shape ``(..., V, F)`` with F in {5, 7}."""
        v, f = int(shape[-2]), int(shape[-1])
        if f not in (len(BASE_FEATURES), len(BASE_FEATURES) + len(INTENTION_FEATURES)):
            raise ValueError(
                f"observation has {f} features per vehicle; the MultiAgentHighway layout has 5 "
                f"{BASE_FEATURES} or 7 (with {INTENTION_FEATURES})"
            )
        return cls(vehicles_count=v, lanes_count=lanes_count, intention=f == 7)


def normalize(value: np.ndarray, low: float, high: float) -> np.ndarray:
    """Map ``value`` from [low, high] to [-1, 1] (highway-env's ``lmap``), without clipping."""
    return -1.0 + (value - low) * 2.0 / (high - low)


def denormalize(value, low: float, high: float):
    """Inverse of :func:`normalize`; works on NumPy arrays and torch tensors alike."""
    return low + (value + 1.0) * (high - low) / 2.0


def relative_positions(obs):
    """Normalised (x, y) of every row relative to the ego, the ego at (0, 0).

    :param obs: ``(..., V, F)`` observations (NumPy or torch)
    :return: ``(..., V, 2)``; absent rows stay 0
    """
    pos = obs[..., 1:3] * 1.0
    pos[..., 0, :] = 0.0
    return pos


def absolute_speeds(obs):
    """Longitudinal speed [m/s] of every row: the ego's own plus its relative ``vx`` for the others.

    :param obs: ``(..., V, F)`` normalised observations (NumPy or torch)
    :return: ``(..., V)``; absent rows are 0
    """
    vx = denormalize(obs[..., 3], *V_RANGE) - denormalize(0.0, *V_RANGE)  # relative map is linear
    ego = vx[..., :1]
    speeds = vx * 1.0
    speeds[..., 1:] = vx[..., 1:] + ego
    return speeds * obs[..., 0]


def relative_positions_metres(obs, lanes_count: int = 6):
    """(x, y) of every row relative to the ego in metres, the ego at (0, 0).

    The relative ranges are symmetric about 0, so the map from [-1, 1] is a plain scaling.

    :param obs: ``(..., V, F)`` normalised observations (NumPy or torch)
    :param lanes_count: lanes of the road, which sets the ``y`` range
    :return: ``(..., V, 2)``; absent rows stay 0
    """
    pos = relative_positions(obs)
    pos[..., 0] = pos[..., 0] * (X_RANGE[1] - X_RANGE[0]) / 2.0
    y_low, y_high = y_range(lanes_count)
    pos[..., 1] = pos[..., 1] * (y_high - y_low) / 2.0
    return pos
