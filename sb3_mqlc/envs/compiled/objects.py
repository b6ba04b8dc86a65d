"""highway-env's vehicle objects <-> the arrays of the compiled core.

The env keeps highway-env's objects for what highway-env does in Python (placement at reset,
rendering, anything a user reads or edits); the compiled core simulates on arrays. :func:`pack_vehicles`
copies the objects into arrays (after placement), :func:`sync_vehicles` writes the arrays back
(after a policy step), :func:`refresh_arrays` rereads what a user may have edited in between.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import Road
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle, MDPVehicle

from sb3_mqlc.envs.behaviors import DRIVER_TYPES
from sb3_mqlc.envs.compiled.layout import (
    FLOAT_FIELDS,
    INT_FIELDS,
    KIND_IDM,
    KIND_MDP,
    KIND_OTHER,
    LANE_DTYPE,
    PARAM_FIELDS,
    allocate,
)

IDM_CLASSES = (IDMVehicle, *DRIVER_TYPES.values())
"""The IDM drivers the compiled core simulates (highway-env's, and our B-GAP ones: parameters only)."""


def supported_lane(lane: Any) -> bool:
    """A :class:`StraightLane` along +x with a constant width: the lanes the compiled core reproduces."""
    return (
        type(lane) is StraightLane
        and lane.direction.tolist() == [1.0, 0.0]
        and lane.direction_lateral.tolist() == [0.0, 1.0]
        and float(lane.heading) == 0.0
        and isinstance(lane.width, (int, float))
    )


def lane_table(road: Road) -> tuple[list[tuple[Any, Any]], np.ndarray]:
    """The lanes of ``road`` in ``get_closest_lane_index`` order and their records (``LANE_DTYPE``)."""
    graph = road.network.graph
    segments = [(a, b) for a, to in graph.items() for b in to]
    if len(segments) != 1:
        raise ValueError(f"the compiled simulation needs a road of one segment, got segments {segments}")
    a, b = segments[0]
    lane_list = [((a, b, i), lane) for i, lane in enumerate(graph[a][b])]
    for index, lane in lane_list:
        if not supported_lane(lane):
            raise ValueError(f"the compiled simulation needs straight lanes along +x, lane {index} is {lane!r}")
    lanes = np.zeros(len(lane_list), dtype=LANE_DTYPE)
    for i, (_, lane) in enumerate(lane_list):
        limit = np.nan if lane.speed_limit is None else float(lane.speed_limit)
        lanes[i] = (lane.start[0], lane.start[1], lane.length, lane.width, lane.forbidden, limit, lane.heading,
                    lane.VEHICLE_LENGTH)  # fmt: skip
    return lane_list, lanes


def vehicle_kind(v: Any) -> int:
    cls = type(v)
    if cls in IDM_CLASSES:
        return KIND_IDM
    if cls is MDPVehicle:
        return KIND_MDP
    return KIND_OTHER


def pack_vehicles(vehicles: list[Any], simulated: bool = True) -> np.ndarray:
    """The records (:data:`~sb3_mqlc.envs.compiled.layout.VEHICLE_DTYPE`) of ``vehicles``.

    :param simulated: the compiled core will simulate them: only ``MDPVehicle`` s and the IDM
        drivers, no planned routes (``ValueError`` otherwise). With ``False`` any vehicle packs (its
        state only: for the env terms of the ``reference`` simulation).
    """
    records = allocate(len(vehicles))
    for n, v in enumerate(vehicles):
        kind = vehicle_kind(v)
        if simulated and kind == KIND_OTHER:
            names = [c.__name__ for c in (MDPVehicle, *IDM_CLASSES)]
            raise ValueError(
                f"the compiled simulation supports the vehicle classes {names}, got vehicle {n} of class "
                f"{type(v).__name__}; use simulation='reference'"
            )
        if simulated and getattr(v, "route", None):
            raise ValueError(f"the compiled simulation supports no planned routes, vehicle {n} has {v.route!r}")
        impact = v.impact
        action = getattr(v, "action", None) or {}
        target_lane = v.target_lane_index if isinstance(v, ControlledVehicle) else v.lane_index
        params = [float(getattr(v, name, 0.0)) for name in PARAM_FIELDS]
        if kind != KIND_IDM:  # DELTA 1 keeps the free-road power of non-drivers finite; never used
            params[PARAM_FIELDS.index("DELTA")] = 1.0
        records[n] = (
            v.position[0],
            v.position[1],
            v.heading,
            v.speed,
            getattr(v, "target_speed", 0.0),
            getattr(v, "timer", 0.0) if kind == KIND_IDM else 0.0,
            action.get("steering", 0.0),
            action.get("acceleration", 0.0),
            0.0 if impact is None else impact[0],
            0.0 if impact is None else impact[1],
            math.cos(v.heading),
            math.sin(v.heading),
            v.lane_index[2],
            target_lane[2],
            v.crashed,
            impact is not None,
            kind,
            0,
            int(v.speed_index) if kind == KIND_MDP else 0,
            *params,
        )
    return records


_FIELDS = FLOAT_FIELDS + INT_FIELDS + PARAM_FIELDS
_X, _Y, _H, _V, _VT, _TIMER, _STEER, _ACC, _IMPX, _IMPY = (
    _FIELDS.index(name)
    for name in (
        "x",
        "y",
        "heading",
        "speed",
        "target_speed",
        "timer",
        "steering",
        "acceleration",
        "impact_x",
        "impact_y",
    )
)
_LANE, _TLANE, _CRASHED, _HASIMP, _KIND, _SPEED_INDEX = (
    _FIELDS.index(name) for name in ("lane", "target_lane", "crashed", "has_impact", "kind", "speed_index")
)


def sync_vehicles(vehicles: list[Any], records: np.ndarray, lane_list: list[tuple[Any, Any]]) -> None:
    """Write the records back into the highway-env vehicle objects (in order)."""
    for v, r in zip(vehicles, records.tolist()):
        position = v.position
        position[0], position[1] = r[_X], r[_Y]
        v.heading, v.speed = r[_H], r[_V]
        v.lane_index, v.lane = lane_list[r[_LANE]]
        v.target_lane_index = lane_list[r[_TLANE]][0]
        v.crashed = bool(r[_CRASHED])
        v.impact = np.array([r[_IMPX], r[_IMPY]]) if r[_HASIMP] else None
        v.action = {"steering": r[_STEER], "acceleration": r[_ACC]}
        if r[_KIND] == KIND_IDM:
            v.timer = r[_TIMER]
        elif r[_KIND] == KIND_MDP:
            v.speed_index, v.target_speed = r[_SPEED_INDEX], r[_VT]


def refresh_arrays(vehicles: list[Any], records: np.ndarray) -> None:
    """Read the vehicles' dynamic state back from the objects (a user may have edited them since).

    Positions, headings, speeds, target speeds (and speed indices), timers, lanes, target lanes,
    crash flags and pending impacts; the parameters are read at :func:`pack_vehicles` (reset).
    """
    rows = [
        (
            *v.position.tolist(),
            v.heading,
            v.speed,
            v.target_speed,
            getattr(v, "timer", 0.0),
            v.lane_index[2],
            v.target_lane_index[2],
            v.crashed,
            *((False, 0.0, 0.0) if v.impact is None else (True, *v.impact.tolist())),
            getattr(v, "speed_index", 0),
        )
        for v in vehicles
    ]
    for name, column in zip(_REFRESHED, zip(*rows)):
        records[name] = column
    records["speed_index"][records["kind"] != KIND_MDP] = 0


_REFRESHED = ("x", "y", "heading", "speed", "target_speed", "timer", "lane", "target_lane", "crashed", "has_impact",
              "impact_x", "impact_y", "speed_index")  # fmt: skip


def collide_objects(vehicles: list[Any], records: np.ndarray, pairs: np.ndarray, dt: float) -> None:
    """highway-env's own ``handle_collisions`` on the candidate ``pairs`` (rows ``i < j``, stock order),
    where the compiled test differs from it on this machine."""
    involved = sorted(set(pairs.ravel().tolist()))
    for n in involved:
        v, r = vehicles[n], records[n]
        v.position[0], v.position[1] = float(r["x"]), float(r["y"])
        v.heading, v.speed = float(r["heading"]), float(r["speed"])
        v.crashed = bool(r["crashed"])
        v.impact = None
    for i, j in pairs.tolist():
        vehicles[i].handle_collisions(vehicles[j], dt)
    for n in involved:
        v = vehicles[n]
        records["crashed"][n] = int(v.crashed)
        if v.impact is not None:
            records["has_impact"][n] = 1
            records["impact_x"][n], records["impact_y"][n] = float(v.impact[0]), float(v.impact[1])


def fast_lane_lookups(network: Any, lane_list: list[tuple[Any, Any]]) -> None:
    """Give this road's lanes and network scalar ``local_coordinates`` / ``get_closest_lane_index``.

    highway-env's placement at reset calls them O(vehicles^2) times with NumPy on 2-vectors. For a
    straight +x lane, ``np.dot(position - start, direction)`` is ``dx * 1 + dy * 0`` whatever
    the rounding mode of the dot product (both products are exact), i.e. ``dx + dy * 0.0``,
    signed zeros included; the closest lane is the first minimum of the same distances, summed
    in the same order. Only the lanes of a compiled road are changed (a new network per reset).
    """
    geometry = []
    for index, lane in lane_list:
        sx, sy = float(lane.start[0]), float(lane.start[1])
        geometry.append((index, sx, sy, float(lane.length), float(lane.heading)))

        def local_coordinates(position: np.ndarray, sx: float = sx, sy: float = sy) -> tuple[float, float]:
            dx, dy = float(position[0]) - sx, float(position[1]) - sy
            return dx + dy * 0.0, dy + dx * 0.0

        lane.local_coordinates = local_coordinates
    pi, two_pi = math.pi, 2 * math.pi

    def get_closest_lane_index(position: np.ndarray, heading: float | None = None) -> Any:
        x, y = float(position[0]), float(position[1])
        best, best_distance = None, 0.0
        for index, sx, sy, length, lane_heading in geometry:
            dx, dy = x - sx, y - sy
            s, r = dx + dy * 0.0, dy + dx * 0.0
            distance = abs(r) + max(s - length, 0) + max(0 - s, 0)
            if heading is not None:
                distance = distance + 1.0 * abs(((heading - lane_heading) + pi) % two_pi - pi)
            if best is None or distance < best_distance:
                best, best_distance = index, distance
        return best

    network.get_closest_lane_index = get_closest_lane_index
