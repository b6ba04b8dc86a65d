"""Kinematic observation of every controlled vehicle, computed with NumPy.

The same numbers as highway-env's pandas :class:`KinematicObservation` with its defaults (features
presence, x, y, vx, vy; ``absolute=False``; ``normalize=True``; ``clip=True``; ``order="sorted"``;
``see_behind=False``), for each controlled vehicle, stacked into one ``(N, V, F)`` array. The
layout is defined in :mod:`sb3_mqlc.common.obs_layout`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces
from highway_env.envs.common.observation import ObservationType

from sb3_mqlc.common.obs_layout import ObservationLayout, normalize

if TYPE_CHECKING:
    from highway_env.envs.common.abstract import AbstractEnv
    from highway_env.vehicle.kinematics import Vehicle


def vehicle_states(vehicles: list[Vehicle]) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``(M, 2)`` and velocities ``(M, 2)`` of ``vehicles`` as highway-env computes them."""
    positions = np.array([v.position for v in vehicles], dtype=np.float64).reshape(-1, 2)
    velocities = np.array([v.velocity for v in vehicles], dtype=np.float64).reshape(-1, 2)
    return positions, velocities


def neighbour_rows(
    ego_index: int,
    ego: Vehicle,
    positions: np.ndarray,
    perception_distance: float,
    count: int,
    see_behind: bool = False,
) -> np.ndarray:
    """Indices of the ``count`` vehicles ego observes, as ``Road.close_objects_to`` picks them.

    Vehicles closer than ``perception_distance`` (Euclidean), not the ego, and (unless
    ``see_behind``) not more than two lengths behind along the ego's lane; sorted by absolute
    longitudinal distance along that lane, ties in road order (a stable sort).
    """
    lane = ego.lane
    delta = positions - ego.position
    near = np.sqrt(delta[:, 0] ** 2 + delta[:, 1] ** 2) < perception_distance
    near[ego_index] = False
    longitudinal = (positions - lane.start) @ lane.direction - lane.local_coordinates(ego.position)[0]
    if not see_behind:
        near &= -2 * ego.LENGTH < longitudinal
    candidates = np.flatnonzero(near)
    order = np.argsort(np.abs(longitudinal[candidates]), kind="stable")
    return candidates[order][:count]


class MultiAgentKinematicsObservation(ObservationType):
    """``(N, V, F)`` float32 observation of every controlled vehicle, normalised and clipped.

    :param env: the multi-agent highway env
    :param layout: feature order and ranges
    :param see_behind: include vehicles more than two lengths behind
    """

    def __init__(self, env: AbstractEnv, layout: ObservationLayout, see_behind: bool = False) -> None:
        super().__init__(env)
        self.layout = layout
        self.see_behind = see_behind

    def space(self) -> spaces.Box:
        n = len(self.env.controlled_vehicles) or self.env.config["controlled_vehicles"]
        shape = (n, self.layout.vehicles_count, self.layout.features_count)
        return spaces.Box(low=-1.0, high=1.0, shape=shape, dtype=np.float32)

    def observe(self) -> np.ndarray:
        road = self.env.road
        if getattr(road, "fresh", False):  # the same numbers from the arrays of the compiled core
            return road.observe(self.layout, self.env.PERCEPTION_DISTANCE, self.see_behind)[0]
        vehicles = self.env.road.vehicles
        positions, velocities = vehicle_states(vehicles)
        index = {id(v): i for i, v in enumerate(vehicles)}
        rows = [
            self.observe_vehicle(index[id(ego)], ego, positions, velocities) for ego in self.env.controlled_vehicles
        ]
        return np.stack(rows).astype(np.float32)

    def observe_vehicle(
        self, ego_index: int, ego: Vehicle, positions: np.ndarray, velocities: np.ndarray
    ) -> np.ndarray:
        """``(V, 5)`` float64 base features of one ego, before the float32 cast."""
        v_count = self.layout.vehicles_count
        out = np.zeros((v_count, 5))
        others = neighbour_rows(ego_index, ego, positions, self.env.PERCEPTION_DISTANCE, v_count - 1, self.see_behind)
        out[0, 0] = 1.0
        out[0, 1:3], out[0, 3:5] = positions[ego_index], velocities[ego_index]
        k = len(others)
        out[1 : k + 1, 0] = 1.0
        out[1 : k + 1, 1:3] = positions[others] - positions[ego_index]
        out[1 : k + 1, 3:5] = velocities[others] - velocities[ego_index]
        ranges = self.layout.ranges()
        for col, name in enumerate(("x", "y", "vx", "vy"), start=1):
            out[: k + 1, col] = np.clip(normalize(out[: k + 1, col], *ranges[name]), -1, 1)
        return out
