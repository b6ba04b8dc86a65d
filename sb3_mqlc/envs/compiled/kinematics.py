"""``highway_env.vehicle.kinematics.Vehicle`` and ``objects.RoadObject``, compiled: the bicycle model,
the closest-lane update and the collision test, one function per highway-env method.

``n`` is a vehicle (a record of ``scene.vehicles``), which the functions read and write.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_mqlc.envs.compiled.layout import KIND_IDM, Scene
from sb3_mqlc.envs.compiled.utils import dot, jit

SAT_MARGIN = 1e-6
"""[m] :func:`surely_apart` rules a pair out only when separated by more than this (rounding is ~1e-11 m here)."""


@jit
def clip_actions(scene: Scene, n: int) -> None:
    """``Vehicle.clip_actions``: a crashed vehicle brakes to a stop; the speed stays within its bounds."""
    v = scene.vehicles
    speed = v[n].speed
    if v[n].crashed != 0:
        v[n].steering = 0.0
        v[n].acceleration = -1.0 * speed
    if speed > v[n].MAX_SPEED:
        limit = 1.0 * (v[n].MAX_SPEED - speed)
        v[n].acceleration = limit if limit < v[n].acceleration else v[n].acceleration  # min(acceleration, limit)
    elif speed < v[n].MIN_SPEED:
        limit = 1.0 * (v[n].MIN_SPEED - speed)
        v[n].acceleration = limit if limit > v[n].acceleration else v[n].acceleration  # max(acceleration, limit)


@jit
def slip_angle(steering: float) -> float:
    """``beta = np.arctan(1 / 2 * np.tan(delta_f))`` of ``Vehicle.step`` (libm; checked equal to NumPy's here)."""
    return math.atan(1 / 2 * math.tan(steering))


@jit
def step(scene: Scene, n: int, dt: float, beta: float) -> None:
    """``Vehicle.step`` after ``clip_actions``, given the slip angle ``beta`` of the steering
    (``IDMVehicle.step`` first advances its lane-change timer)."""
    v = scene.vehicles
    if v[n].kind == KIND_IDM:
        v[n].timer += dt
    speed, heading = v[n].speed, v[n].heading
    angle = heading + beta
    vx = speed * math.cos(angle)
    vy = speed * math.sin(angle)
    x = v[n].x + vx * dt
    y = v[n].y + vy * dt
    if v[n].has_impact != 0:
        x += v[n].impact_x
        y += v[n].impact_y
        v[n].crashed = 1
        v[n].has_impact = 0
    heading = heading + speed * math.sin(beta) / (v[n].LENGTH / 2) * dt
    v[n].x, v[n].y, v[n].heading = x, y, heading
    v[n].cos, v[n].sin = math.cos(heading), math.sin(heading)  # the direction, for the collision test
    v[n].speed = speed + v[n].acceleration * dt
    on_state_update(scene, n)


@jit
def on_state_update(scene: Scene, n: int) -> None:
    """``Vehicle.on_state_update``: ``lane_index = network.get_closest_lane_index(position, heading)``,
    the first lane of least ``lane.distance_with_heading`` (heading weight 1)."""
    v, lanes = scene.vehicles, scene.lanes
    x, y, heading = v[n].x, v[n].y, v[n].heading
    pi, two_pi = math.pi, 2 * math.pi
    best, best_distance = 0, 0.0
    wrapped, wrapped_heading = 0.0, np.nan
    for lane in range(lanes.shape[0]):
        s = x - lanes[lane].start_x
        beyond = s - lanes[lane].length
        beyond = 0.0 if 0.0 > beyond else beyond
        before = 0.0 - s
        before = 0.0 if 0.0 > before else before
        if lanes[lane].heading != wrapped_heading:  # the wrapped heading error, once per lane heading
            wrapped_heading = lanes[lane].heading
            wrapped = ((heading - wrapped_heading) + pi) % two_pi - pi
        distance = abs(y - lanes[lane].start_y) + beyond + before + 1.0 * abs(wrapped)
        if lane == 0 or distance < best_distance:
            best, best_distance = lane, distance
    v[n].lane = best


@jit
def polygon(scene: Scene, n: int) -> np.ndarray:
    """``RoadObject.polygon()``: the 4 corners (rotation ``@`` corners, plus the position) and the first again."""
    v = scene.vehicles
    c, s = v[n].cos, v[n].sin
    hl, hw = v[n].LENGTH / 2, v[n].WIDTH / 2
    out = np.empty((5, 2))
    corners = ((-hl, -hw), (-hl, hw), (hl, hw), (hl, -hw))
    for k in range(4):
        px, py = corners[k]
        out[k, 0] = dot(c, -s, px, py, scene.fma_dot) + v[n].x
        out[k, 1] = dot(s, c, px, py, scene.fma_dot) + v[n].y
    out[4] = out[0]
    return out


@jit
def _project(polygon: np.ndarray, ax: float, ay: float, fma_dot: bool) -> tuple[float, float]:
    """``utils.project_polygon``."""
    low = high = dot(polygon[0, 0], polygon[0, 1], ax, ay, fma_dot)
    for k in range(1, 5):
        projection = dot(polygon[k, 0], polygon[k, 1], ax, ay, fma_dot)
        if projection < low:
            low = projection
        if projection > high:
            high = projection
    return low, high


@jit
def _interval_distance(min_a: float, max_a: float, min_b: float, max_b: float) -> float:
    """``utils.interval_distance``."""
    return min_b - max_a if min_a < min_b else min_a - max_b


@jit
def handle_collisions(scene: Scene, i: int, j: int, dt: float) -> None:
    """``vehicle_i.handle_collisions(vehicle_j, dt)``: ``_is_colliding`` (the spherical pre-check, then
    ``utils.are_polygons_intersecting``), an impact of half the translation each, both crashed."""
    v, fma_dot = scene.vehicles, scene.fma_dot
    dx, dy = v[j].x - v[i].x, v[j].y - v[i].y
    if math.sqrt(dot(dx, dy, dx, dy, fma_dot)) > (v[i].diagonal + v[j].diagonal) / 2 + v[i].speed * dt:
        return
    a, b = polygon(scene, i), polygon(scene, j)
    dax, day = v[i].speed * v[i].cos * dt, v[i].speed * v[i].sin * dt  # velocity * dt
    dbx, dby = v[j].speed * v[j].cos * dt, v[j].speed * v[j].sin * dt
    ddx, ddy = dax - dbx, day - dby
    intersecting = will_intersect = True
    min_distance = np.inf
    tx = ty = 0.0
    done = False
    for which in range(2):
        edges = a if which == 0 else b
        for k in range(4):
            nx = -edges[k + 1, 1] + edges[k, 1]
            ny = edges[k + 1, 0] - edges[k, 0]
            norm = math.sqrt(dot(nx, ny, nx, ny, fma_dot))
            nx, ny = nx / norm, ny / norm
            min_a, max_a = _project(a, nx, ny, fma_dot)
            min_b, max_b = _project(b, nx, ny, fma_dot)
            if _interval_distance(min_a, max_a, min_b, max_b) > 0:
                intersecting = False
            projection = dot(nx, ny, ddx, ddy, fma_dot)
            if projection < 0:
                min_a += projection
            else:
                max_a += projection
            distance = _interval_distance(min_a, max_a, min_b, max_b)
            if distance > 0:
                will_intersect = False
            if not intersecting and not will_intersect:
                done = True
                break
            if abs(distance) < min_distance:
                min_distance = abs(distance)
                cx = (((a[0, 0] + a[1, 0]) + a[2, 0]) + a[3, 0]) / 4 - (((b[0, 0] + b[1, 0]) + b[2, 0]) + b[3, 0]) / 4
                cy = (((a[0, 1] + a[1, 1]) + a[2, 1]) + a[3, 1]) / 4 - (((b[0, 1] + b[1, 1]) + b[2, 1]) + b[3, 1]) / 4
                if dot(cx, cy, nx, ny, fma_dot) > 0:
                    tx, ty = nx, ny
                else:
                    tx, ty = -nx, -ny
        if done:
            break
    if will_intersect:
        tx, ty = min_distance * tx, min_distance * ty
        v[i].impact_x, v[i].impact_y, v[i].has_impact = tx / 2, ty / 2, 1
        v[j].impact_x, v[j].impact_y, v[j].has_impact = -tx / 2, -ty / 2, 1
    if intersecting:
        v[i].crashed = 1
        v[j].crashed = 1


@jit
def surely_apart(scene: Scene, i: int, j: int, dt: float) -> bool:
    """Whether :func:`handle_collisions` of ``(i, j)`` surely finds neither an intersection nor a future one.

    Not a highway-env rule: a filter that skips most pairs cheaply. The spherical pre-check's bound,
    then a closed-form separating-axis test of the two rectangles extended by their relative
    displacement, each with a margin (:data:`SAT_MARGIN`) far above rounding, so it never drops a
    pair the stock test would find colliding (``tests/envs/test_compiled.py`` checks this).
    """
    v = scene.vehicles
    dx, dy = v[j].x - v[i].x, v[j].y - v[i].y
    reach = v[i].speed * dt
    reach = 0.0 if 0.0 > reach else reach
    radius = ((v[i].diagonal + v[j].diagonal) / 2 + reach) * (1 + 1e-9) + 1e-6
    if abs(dx) > radius or abs(dy) > radius:
        return True  # the stock pre-check rejects the pair
    ca, sa = v[i].cos, v[i].sin
    cb, sb = v[j].cos, v[j].sin
    la, wa, lb, wb = v[i].LENGTH / 2, v[i].WIDTH / 2, v[j].LENGTH / 2, v[j].WIDTH / 2
    ddx = v[i].speed * ca * dt - v[j].speed * cb * dt
    ddy = v[i].speed * sa * dt - v[j].speed * sb * dt
    for axis in range(4):
        if axis == 0:
            nx, ny = ca, sa
        elif axis == 1:
            nx, ny = -sa, ca
        elif axis == 2:
            nx, ny = cb, sb
        else:
            nx, ny = -sb, cb
        center = dx * nx + dy * ny
        ra = la * abs(ca * nx + sa * ny) + wa * abs(-sa * nx + ca * ny)
        rb = lb * abs(cb * nx + sb * ny) + wb * abs(-sb * nx + cb * ny)
        shift = ddx * nx + ddy * ny
        low_a = -ra + (shift if shift < 0.0 else 0.0)
        high_a = ra + (shift if shift > 0.0 else 0.0)
        if center - rb - high_a > SAT_MARGIN or low_a - (center + rb) > SAT_MARGIN:
            return True
    return False
