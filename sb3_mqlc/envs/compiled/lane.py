"""``highway_env.road.lane.StraightLane`` along +x, compiled: the lane queries the rules make.

A lane of the supported roads starts at ``(start_x, start_y)`` and heads along +x, so
``local_coordinates(position)`` is ``(x - start_x, y - start_y)`` exactly (the rotation by a
heading of 0 multiplies by 1 and adds products with 0).
"""

from __future__ import annotations

from sb3_mqlc.envs.compiled.layout import Scene
from sb3_mqlc.envs.compiled.utils import jit


@jit
def on_lane(scene: Scene, lane: int, x: float, y: float, margin: float) -> bool:
    """``lane.on_lane(position, margin=margin)``."""
    lanes = scene.lanes
    longitudinal = x - lanes[lane].start_x
    lateral = y - lanes[lane].start_y
    return (
        abs(lateral) <= lanes[lane].width / 2 + margin
        and -lanes[lane].VEHICLE_LENGTH <= longitudinal < lanes[lane].length + lanes[lane].VEHICLE_LENGTH
    )


@jit
def is_reachable_from(scene: Scene, lane: int, x: float, y: float) -> bool:
    """``lane.is_reachable_from(position)``."""
    lanes = scene.lanes
    if lanes[lane].forbidden != 0:
        return False
    longitudinal = x - lanes[lane].start_x
    lateral = y - lanes[lane].start_y
    return abs(lateral) <= 2 * lanes[lane].width and 0 <= longitudinal < lanes[lane].length + lanes[lane].VEHICLE_LENGTH
