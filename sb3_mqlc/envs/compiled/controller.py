"""``highway_env.vehicle.controller``, compiled: ``ControlledVehicle``'s steering and speed controllers,
its ``act`` and ``MDPVehicle``'s meta-actions.

``steering_control`` is a chain of NumPy calls (``arcsin``, ``arcsin``, ``tan``, ``arctan``). Where
NumPy's results equal libm's on this machine (:func:`sb3_mqlc.envs.compiled.checks.libm_exact`),
:func:`steering_control` runs the whole chain compiled. Elsewhere (NumPy's AVX-512 loops differ from
libm in the last bit) the road runs it in stages, NumPy on the arrays of all vehicles in between:
the stages below are the same function cut at its NumPy calls, so both paths share every operation.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_mqlc.envs.compiled.lane import is_reachable_from
from sb3_mqlc.envs.compiled.layout import Scene
from sb3_mqlc.envs.compiled.utils import clip, jit, not_zero, wrap_to_pi

# meta-action codes (DiscreteMetaAction.ACTIONS_ALL order)
LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER = range(5)


# --- ControlledVehicle.steering_control, in stages ------------------------------------------------
@jit
def lateral_speed_ratio(scene: Scene, n: int) -> float:
    """Stage 1: ``np.clip(lateral_speed_command / utils.not_zero(self.speed), -1, 1)``, the first ``arcsin``'s input.

    The target lane is straight along +x: ``lane_coords[1]`` is ``y - start_y`` and the lane's future
    heading is its heading.
    """
    v = scene.vehicles
    lateral = v[n].y - scene.lanes[v[n].target_lane].start_y
    lateral_speed_command = -v[n].KP_LATERAL * lateral
    return clip(lateral_speed_command / not_zero(v[n].speed), -1.0, 1.0)


@jit
def slip_angle_ratio(scene: Scene, n: int, heading_command: float) -> float:
    """Stage 2: from ``heading_command = arcsin(stage 1)`` to the input of the second ``arcsin``,
    ``np.clip(self.LENGTH / 2 / utils.not_zero(self.speed) * heading_rate_command, -1, 1)``."""
    v = scene.vehicles
    quarter = np.pi / 4
    heading_ref = scene.lanes[v[n].target_lane].heading + clip(heading_command, -quarter, quarter)
    heading_rate_command = v[n].KP_HEADING * wrap_to_pi(heading_ref - v[n].heading)
    return clip(v[n].LENGTH / 2 / not_zero(v[n].speed) * heading_rate_command, -1.0, 1.0)


@jit
def steering_angle(scene: Scene, n: int, arctan_of_two_tan_slip: float) -> float:
    """Stage 3: ``np.clip(np.arctan(2 * np.tan(slip_angle)), -MAX_STEERING_ANGLE, MAX_STEERING_ANGLE)``,
    given the ``arctan``; ``act`` clips once more, as highway-env does."""
    limit = scene.vehicles[n].MAX_STEERING_ANGLE
    return clip(clip(arctan_of_two_tan_slip, -limit, limit), -limit, limit)


@jit
def steering_control(scene: Scene, n: int) -> float:
    """``ControlledVehicle.steering_control(target_lane_index)`` with libm (the stages composed),
    clipped again as ``act`` does."""
    heading_command = math.asin(lateral_speed_ratio(scene, n))
    slip = math.asin(slip_angle_ratio(scene, n, heading_command))
    return steering_angle(scene, n, math.atan(2 * math.tan(slip)))


# --- speed ------------------------------------------------------------------------------------------
@jit
def speed_control(scene: Scene, n: int) -> float:
    """``ControlledVehicle.speed_control(self.target_speed)``."""
    v = scene.vehicles
    return scene.vehicles[n].KP_A * (v[n].target_speed - v[n].speed)


# --- MDPVehicle.act(action) -------------------------------------------------------------------------
@jit
def speed_to_index(speed: float, target_speeds: np.ndarray) -> int:
    """``MDPVehicle.speed_to_index``: the closest of uniformly spaced target speeds."""
    x = (speed - target_speeds[0]) / (target_speeds[-1] - target_speeds[0])
    return int(clip(np.round(x * (target_speeds.size - 1)), 0, target_speeds.size - 1))


@jit
def meta_action(scene: Scene, n: int, action: int, target_speeds: np.ndarray) -> None:
    """``MDPVehicle.act(name)`` of vehicle ``n``: its target speed index or target lane (``action``: a code above).

    The steering and acceleration highway-env also computes there are recomputed by the next
    substep's ``Road.act`` before anything reads them.
    """
    v = scene.vehicles
    if action == FASTER or action == SLOWER:
        index = speed_to_index(v[n].speed, target_speeds) + (1 if action == FASTER else -1)
        index = int(clip(index, 0, target_speeds.size - 1))
        v[n].speed_index = index
        v[n].target_speed = target_speeds[index]
    elif action == LANE_LEFT or action == LANE_RIGHT:
        lanes_count = scene.lanes.shape[0]
        lane = int(clip(v[n].target_lane + (1 if action == LANE_RIGHT else -1), 0, lanes_count - 1))
        if is_reachable_from(scene, lane, v[n].x, v[n].y):
            v[n].target_lane = lane


@jit
def meta_actions(scene: Scene, agents: np.ndarray, actions: np.ndarray, target_speeds: np.ndarray) -> None:
    """:func:`meta_action` of every agent: ``agents`` ``(K, N)`` vehicles, ``actions`` ``(K, N)`` codes,
    ``target_speeds`` ``(K, N, S)``."""
    for k in range(agents.shape[0]):
        for i in range(agents.shape[1]):
            meta_action(scene, agents[k, i], actions[k, i], target_speeds[k, i])
