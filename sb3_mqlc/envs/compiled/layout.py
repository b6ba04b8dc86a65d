"""The state layout of the compiled core: every field of every vehicle and lane, by name.

The state of a road (or of a batch of K roads) is two NumPy structured arrays:

- ``vehicles`` (:data:`VEHICLE_DTYPE`), one record per vehicle: its dynamic state
  (:data:`FLOAT_FIELDS`, :data:`INT_FIELDS`, named as the attributes of highway-env's ``Vehicle`` /
  ``IDMVehicle``) and its parameters (:data:`PARAM_FIELDS`, highway-env's class constants
  ``COMFORT_ACC_MAX``, ``DELTA``, ... of that vehicle, read once at reset);
- ``lanes`` (:data:`LANE_DTYPE`), one record per lane in ``RoadNetwork.get_closest_lane_index`` order.

A kernel reads ``vehicles[ego_vehicle].speed``, ``vehicles[self].COMFORT_ACC_MAX``,
``lanes[lane].start_y`` where highway-env reads ``ego_vehicle.speed``, ``self.COMFORT_ACC_MAX``,
``lane.start[1]``; :class:`Scene` bundles what every kernel reads.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from sb3_mqlc.envs.compiled.utils import jit

FLOAT_FIELDS = (
    "x",  # position[0] [m]
    "y",  # position[1] [m]
    "heading",  # [rad]
    "speed",  # [m/s]
    "target_speed",  # [m/s]
    "timer",  # IDMVehicle.timer [s] (0 for other vehicles)
    "steering",  # action["steering"] [rad]
    "acceleration",  # action["acceleration"] [m/s2]
    "impact_x",  # impact[0] [m] (when has_impact)
    "impact_y",  # impact[1] [m]
    "cos",  # cos(heading) and sin(heading) of the current substep (direction)
    "sin",
)
INT_FIELDS = (
    "lane",  # lane_index[2]
    "target_lane",  # target_lane_index[2]
    "crashed",  # 0 / 1
    "has_impact",  # impact is not None
    "kind",  # KIND_MDP, KIND_IDM or KIND_OTHER
    "env",  # which env of the batch the vehicle drives in
    "speed_index",  # MDPVehicle.speed_index (0 for other vehicles)
)
PARAM_FIELDS = (
    "LENGTH",
    "WIDTH",
    "diagonal",
    "MAX_SPEED",
    "MIN_SPEED",
    "MAX_STEERING_ANGLE",
    "KP_A",
    "KP_HEADING",
    "KP_LATERAL",
    "ACC_MAX",
    "COMFORT_ACC_MAX",
    "COMFORT_ACC_MIN",
    "DISTANCE_WANTED",
    "TIME_WANTED",
    "DELTA",
    "POLITENESS",
    "LANE_CHANGE_MIN_ACC_GAIN",
    "LANE_CHANGE_MAX_BRAKING_IMPOSED",
    "LANE_CHANGE_DELAY",
    "enable_lane_change",
)
LANE_FIELDS = (
    "start_x",  # lane.start[0] [m]
    "start_y",  # lane.start[1] [m]
    "length",  # [m]
    "width",  # [m]
    "forbidden",  # 0 / 1
    "speed_limit",  # [m/s], NaN for None
    "heading",  # [rad]
    "VEHICLE_LENGTH",  # AbstractLane.VEHICLE_LENGTH [m] (on_lane's margins)
)
KIND_MDP, KIND_IDM, KIND_OTHER = 0, 1, 2
"""``kind``: highway-env's ``MDPVehicle`` (an agent), an IDM driver, or any other vehicle (reference only)."""

VEHICLE_DTYPE = np.dtype(
    [(name, np.float64) for name in FLOAT_FIELDS]
    + [(name, np.int64) for name in INT_FIELDS]
    + [(name, np.float64) for name in PARAM_FIELDS],
    align=True,
)
LANE_DTYPE = np.dtype([(name, np.float64) for name in LANE_FIELDS], align=True)

Scene = namedtuple("Scene", ("vehicles", "lanes", "starts", "fma_dot", "power", "power_offsets"))
"""What every kernel reads: the vehicles, the lanes, ``starts`` (the first vehicle of each env, then
the vehicle count: env ``k`` holds vehicles ``starts[k]`` to ``starts[k + 1] - 1``), whether
``np.dot`` of 2-vectors is a fused multiply-add here, and, where NumPy's ``power`` differs from
libm's, IDM's free-road terms computed by NumPy for this substep (empty otherwise; see
:func:`sb3_mqlc.envs.compiled.behavior.free_road_term`). Two arrays rather than one per field: a
call between kernels then passes (and reference-counts) a handful of arrays, not dozens."""

_NO_POWER = np.zeros(0)
_NO_OFFSETS = np.zeros(0, dtype=np.int64)


def allocate(m: int) -> np.ndarray:
    """Zeroed vehicle records for ``m`` vehicles."""
    return np.zeros(m, dtype=VEHICLE_DTYPE)


@jit
def scene(vehicles: np.ndarray, lanes: np.ndarray, starts: np.ndarray, fma_dot: bool) -> Scene:
    """The :class:`Scene` of a substep whose ``power`` is libm's (no NumPy table)."""
    return Scene(vehicles, lanes, starts, fma_dot, _NO_POWER, _NO_OFFSETS)
