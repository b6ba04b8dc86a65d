"""highway-env's ``Vehicle.create_random`` placement, without its scan over every placed vehicle.

``create_random`` puts a new vehicle ``offset`` ahead of the farthest vehicle on the road, which
it finds by computing ``lane.local_coordinates`` of every vehicle placed so far: O(n^2) per reset,
the largest part of a compiled env's reset. :func:`random_placement` draws the same random numbers
from the road's generator in the same order and does the same arithmetic, but takes the farthest
position from the caller, who keeps it as vehicles are added. On a straight lane along +x the
longitudinal coordinate is ``x - start_x`` (a monotone function of ``x``), so the farthest vehicle's
coordinate is ``max(x) - start_x`` exactly. The compiled env places with it; ``reference`` keeps
highway-env's own ``create_random`` (``tests/envs/test_compiled.py`` compares every reset).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from highway_env.vehicle.kinematics import Vehicle


def random_placement(
    road: Any, speed: float | None, lane_id: int | None, spacing: float, farthest_x: float | None
) -> tuple[np.ndarray, float, float]:
    """``(position, heading, speed)`` of ``Vehicle.create_random(road, speed, lane_id=lane_id, spacing=spacing)``.

    :param farthest_x: the largest ``position[0]`` of the vehicles on ``road`` (``None``: no vehicle yet)
    """
    graph = road.network.graph
    _from = road.np_random.choice(list(graph.keys()))
    _to = road.np_random.choice(list(graph[_from].keys()))
    _id = lane_id if lane_id is not None else road.np_random.choice(len(graph[_from][_to]))
    lane = road.network.get_lane((_from, _to, _id))
    if speed is None:
        if lane.speed_limit is not None:
            speed = road.np_random.uniform(0.7 * lane.speed_limit, 0.8 * lane.speed_limit)
        else:
            speed = road.np_random.uniform(Vehicle.DEFAULT_INITIAL_SPEEDS[0], Vehicle.DEFAULT_INITIAL_SPEEDS[1])
    default_spacing = 12 + 1.0 * speed
    offset = spacing * default_spacing * np.exp(-5 / 40 * len(graph[_from][_to]))
    x0 = farthest_x - float(lane.start[0]) if farthest_x is not None else 3 * offset
    x0 += offset * road.np_random.uniform(0.9, 1.1)
    return lane.position(x0, 0), lane.heading_at(x0), speed
