"""``highway_env.vehicle.behavior.IDMVehicle``, compiled: IDM, MOBIL and the lane-change policy.

Each function is the highway-env method of the same name; ``self`` is the deciding driver (whose
parameters apply), the other arguments are vehicles (records of ``scene.vehicles``), ``-1`` for ``None``.
Our B-GAP drivers are ``IDMVehicle`` subclasses that change only parameters, so these rules are
theirs too. Planned routes are not supported (the packing refuses them).
"""

from __future__ import annotations

import math

from sb3_mqlc.envs.compiled.controller import speed_control, steering_control
from sb3_mqlc.envs.compiled.lane import is_reachable_from, on_lane
from sb3_mqlc.envs.compiled.layout import KIND_IDM, Scene
from sb3_mqlc.envs.compiled.utils import clip, dot, jit, not_zero


@jit
def free_road_base(scene: Scene, ego: int) -> float:
    """``max(ego.speed, 0) / abs(utils.not_zero(ego_target_speed))`` of ``acceleration``, with the
    target speed clipped to the ego's lane speed limit."""
    v = scene.vehicles
    target = v[ego].target_speed
    limit = scene.lanes[v[ego].lane].speed_limit
    if not math.isnan(limit):
        target = clip(target, 0.0, limit)
    speed = v[ego].speed
    speed = 0.0 if 0.0 > speed else speed
    return speed / abs(not_zero(target))


@jit
def free_road_term(scene: Scene, self: int, ego: int) -> float:
    """``np.power(free_road_base, self.DELTA)``: libm's ``pow`` where it equals NumPy's here, else the
    value NumPy computed for the pair (ego, self) at the start of this substep (``scene.power``)."""
    if scene.power.shape[0] == 0:
        return math.pow(free_road_base(scene, ego), scene.vehicles[self].DELTA)
    k = scene.vehicles[ego].env
    first, m = scene.starts[k], scene.starts[k + 1] - scene.starts[k]
    return scene.power[scene.power_offsets[k] + (ego - first) * m + (self - first)]


@jit
def lane_distance_to(scene: Scene, self: int, other: int) -> float:
    """``Vehicle.lane_distance_to(other)`` along ``self``'s lane."""
    v = scene.vehicles
    start_x = scene.lanes[v[self].lane].start_x
    return (v[other].x - start_x) - (v[self].x - start_x)


@jit
def desired_gap(scene: Scene, self: int, ego_vehicle: int, front_vehicle: int) -> float:
    """``IDMVehicle.desired_gap(ego_vehicle, front_vehicle, projected=True)``."""
    v = scene.vehicles
    d0 = v[self].DISTANCE_WANTED
    tau = v[self].TIME_WANTED
    ab = -v[self].COMFORT_ACC_MAX * v[self].COMFORT_ACC_MIN
    speed = v[ego_vehicle].speed
    c, s = v[ego_vehicle].cos, v[ego_vehicle].sin  # ego_vehicle.direction
    front_speed = v[front_vehicle].speed
    dvx = speed * c - front_speed * v[front_vehicle].cos  # ego_vehicle.velocity - front_vehicle.velocity
    dvy = speed * s - front_speed * v[front_vehicle].sin
    dv = dot(dvx, dvy, c, s, scene.fma_dot)
    return d0 + speed * tau + speed * dv / (2 * math.sqrt(ab))


@jit
def acceleration(scene: Scene, self: int, ego_vehicle: int, front_vehicle: int) -> float:
    """``IDMVehicle.acceleration(ego_vehicle, front_vehicle)`` with ``self``'s IDM parameters."""
    if ego_vehicle < 0:
        return 0.0
    comfort_acc_max = scene.vehicles[self].COMFORT_ACC_MAX
    acceleration = comfort_acc_max * (1 - free_road_term(scene, self, ego_vehicle))
    if front_vehicle >= 0:
        d = lane_distance_to(scene, ego_vehicle, front_vehicle)
        ratio = desired_gap(scene, self, ego_vehicle, front_vehicle) / not_zero(d)
        acceleration -= comfort_acc_max * (ratio * ratio)  # np.power(ratio, 2)
    return acceleration


@jit
def neighbour_vehicles(scene: Scene, vehicle: int, lane: int) -> tuple[int, int]:
    """``Road.neighbour_vehicles(vehicle, lane_index)``: the closest vehicles ahead and behind on that
    lane (``on_lane(margin=1)``), ``-1`` for none; ties to the first in road order."""
    v, lanes = scene.vehicles, scene.lanes
    k = v[vehicle].env
    start_x = lanes[lane].start_x
    s = v[vehicle].x - start_x
    front = rear = -1
    s_front = s_rear = 0.0
    for other in range(scene.starts[k], scene.starts[k + 1]):
        if other == vehicle or not on_lane(scene, lane, v[other].x, v[other].y, 1.0):
            continue
        s_v = v[other].x - start_x
        if s <= s_v and (front < 0 or s_v <= s_front):
            front, s_front = other, s_v
        if s_v < s and (rear < 0 or s_v > s_rear):
            rear, s_rear = other, s_v
    return front, rear


@jit
def mobil(scene: Scene, self: int, lane: int) -> bool:
    """``IDMVehicle.mobil(lane_index)``: is the change safe for the new follower, and worth it (no route)?"""
    v = scene.vehicles
    new_preceding, new_following = neighbour_vehicles(scene, self, lane)
    new_following_a = acceleration(scene, self, new_following, new_preceding)
    new_following_pred_a = acceleration(scene, self, new_following, self)
    if new_following_pred_a < -v[self].LANE_CHANGE_MAX_BRAKING_IMPOSED:
        return False
    old_preceding, old_following = neighbour_vehicles(scene, self, scene.vehicles[self].lane)
    self_pred_a = acceleration(scene, self, self, new_preceding)
    self_a = acceleration(scene, self, self, old_preceding)
    old_following_a = acceleration(scene, self, old_following, self)
    old_following_pred_a = acceleration(scene, self, old_following, old_preceding)
    jerk = (
        self_pred_a
        - self_a
        + v[self].POLITENESS * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a)
    )
    return not jerk < v[self].LANE_CHANGE_MIN_ACC_GAIN


@jit
def change_lane_policy(scene: Scene, self: int) -> None:
    """``IDMVehicle.change_lane_policy``: abort a change someone else makes into the same lane; else,
    every ``LANE_CHANGE_DELAY``, ask MOBIL about each side lane."""
    v = scene.vehicles
    lane, target = v[self].lane, v[self].target_lane
    if lane != target:
        k = v[self].env
        for other in range(scene.starts[k], scene.starts[k + 1]):
            if other != self and v[other].lane != target and v[other].target_lane == target:
                d = lane_distance_to(scene, self, other)
                d_star = desired_gap(scene, self, self, other)
                if 0 < d < d_star:
                    v[self].target_lane = lane
                    break
        return
    if not v[self].LANE_CHANGE_DELAY < v[self].timer:  # utils.do_every
        return
    v[self].timer = 0.0
    for side in (lane - 1, lane + 1):  # network.side_lanes(lane_index)
        if side < 0 or side >= scene.lanes.shape[0]:
            continue
        if not is_reachable_from(scene, side, v[self].x, v[self].y):
            continue
        if abs(v[self].speed) < 1:
            continue
        if mobil(scene, self, side):
            v[self].target_lane = side


@jit
def idm_acceleration(scene: Scene, self: int) -> float:
    """The acceleration of ``IDMVehicle.act``: IDM behind the front vehicle of the current lane and,
    during a lane change, of the target lane (the smaller), clipped to ``ACC_MAX``."""
    v = scene.vehicles
    front, _ = neighbour_vehicles(scene, self, v[self].lane)
    result = acceleration(scene, self, self, front)
    if v[self].lane != v[self].target_lane:
        front, _ = neighbour_vehicles(scene, self, v[self].target_lane)
        target_idm_acceleration = acceleration(scene, self, self, front)
        result = target_idm_acceleration if target_idm_acceleration < result else result
    limit = scene.vehicles[self].ACC_MAX
    return clip(result, -limit, limit)


@jit
def decide(scene: Scene, self: int) -> None:
    """``IDMVehicle.act`` up to the steering: the lane-change policy (a crashed driver decides nothing),
    then the acceleration; ``ControlledVehicle.act``'s ``speed_control`` for the agents.

    The steering follows from the target lane decided here (:func:`act`, or the road's stages).
    """
    v = scene.vehicles
    if v[self].kind == KIND_IDM:
        if v[self].crashed == 0 and scene.vehicles[self].enable_lane_change != 0:
            change_lane_policy(scene, self)
        v[self].acceleration = idm_acceleration(scene, self)
    else:
        v[self].acceleration = speed_control(scene, self)


@jit
def act(scene: Scene, self: int) -> None:
    """``IDMVehicle.act()`` / ``ControlledVehicle.act()``: decide, then steer towards the target lane."""
    decide(scene, self)
    scene.vehicles[self].steering = steering_control(scene, self)
