"""A faster, bit-identical simulation of highway-env on straight multi-lane roads.

Stock highway-env spends most of a step in Python-level NumPy calls on scalars and 2-vectors
(``np.clip``, ``np.arcsin``, ``lane.local_coordinates``, ``np.linalg.norm``) and in searches over
every vehicle (``Road.neighbour_vehicles``, ``Road.step``'s all-pairs collision test,
``RoadNetwork.get_closest_lane_index``). This module re-implements those code paths for roads
whose lanes are all :class:`StraightLane` s along the +x axis (our ``MultiAgentHighway-v0`` road)
so that they compute **the same floating-point operations in the same order**, on Python floats:

- :class:`FastRoad`: a per-substep lane index of the vehicles for the neighbour queries of
  IDM/MOBIL (positions do not move while ``Road.act`` decides), a sort-and-sweep broad phase and
  a closed-form separating-axis test with a safety margin that skip only vehicle pairs which the
  stock collision test would find neither intersecting nor about to; the remaining pairs go
  through highway-env's own ``handle_collisions`` in the stock pair order.
- :class:`FastMDPVehicle`, :class:`FastIDMVehicle` and :class:`FastIDMMixin` (a base of our B-GAP
  drivers, which run the stock code on a plain :class:`Road`): scalar versions of the kinematics
  step, the closest-lane lookup, the steering and speed controllers, IDM and MOBIL.

Every scalar replacement of a NumPy call is checked against NumPy when this module is imported
(:data:`PRIMITIVES` tells which replacement is in use); where a replacement does not reproduce
NumPy's result bit for bit on this machine, the NumPy call is used instead. Anything outside the
supported case (curved or rotated lanes, road objects, connected-lane neighbour search, actions
that are not ``None``) falls back to highway-env's own code. ``tests/envs/test_fast_sim.py``
checks whole episodes against the reference simulation for exact equality.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import Road
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle, MDPVehicle
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Landmark

if TYPE_CHECKING:
    from highway_env.road.lane import AbstractLane
    from highway_env.road.road import LaneIndex

_PI = math.pi
_TWO_PI = 2 * math.pi
_QUARTER_PI = np.pi / 4
_MINUS_QUARTER_PI = -np.pi / 4


# --- exact scalar primitives -------------------------------------------------------------------
def _samples() -> list[float]:
    rng = np.random.default_rng(12345)
    parts = [
        rng.normal(0.0, 1e-3, 500),
        rng.normal(0.0, 0.05, 1000),
        rng.uniform(-1.0, 1.0, 1000),
        rng.uniform(-4.0, 4.0, 500),
        np.array([0.0, -0.0, 1.0, -1.0, 0.5, math.pi / 4, math.pi / 3]),
    ]
    return np.concatenate(parts).tolist()


def _agrees(fast: Any, reference: Any, args: list[tuple[float, ...]]) -> bool:
    try:
        return all(fast(*a) == reference(*a) for a in args)
    except (ValueError, OverflowError, ZeroDivisionError):
        return False


def _choose(name: str, fast: Any, reference: Any, args: list[tuple[float, ...]]) -> Any:
    if _agrees(fast, reference, args):
        PRIMITIVES[name] = "python"
        return fast
    PRIMITIVES[name] = "numpy"
    return lambda *a: float(reference(*a))


PRIMITIVES: dict[str, str] = {}
"""Which implementation each primitive uses: ``"python"`` (math / arithmetic) or ``"numpy"``."""

_S = _samples()
_sin = _choose("sin", math.sin, np.sin, [(x,) for x in _S])
_cos = _choose("cos", math.cos, np.cos, [(x,) for x in _S])
_tan = _choose("tan", math.tan, np.tan, [(x,) for x in _S])
_atan = _choose("arctan", math.atan, np.arctan, [(x,) for x in _S] + [(20 * x,) for x in _S])
_asin = _choose("arcsin", math.asin, np.arcsin, [(max(min(x, 1.0), -1.0),) for x in _S])
_BASES = [abs(x) for x in _S]
_pow = _choose(
    "power",
    lambda x, e: x**e,
    np.power,
    [(b, e) for b in _BASES[::7] for e in (3.5, 4.0, 4.5, 5.0, 3.7320508075688772, 4.1)],
)
_square = _choose("square", lambda x: x * x, lambda x: np.power(x, 2), [(10 * x,) for x in _S])


def _dot2_python(a0: float, a1: float, b0: float, b1: float) -> float:
    return a0 * b0 + a1 * b1


def _dot2_numpy(a0: float, a1: float, b0: float, b1: float) -> float:
    return float(np.dot(np.array([a0, a1]), np.array([b0, b1])))


_rng = np.random.default_rng(7)
_dot2 = _choose(
    "dot", _dot2_python, _dot2_numpy, [tuple(r) for r in (_rng.normal(0.0, 10.0, (1500, 4)) * [1, 1, 1, 0.05]).tolist()]
)
del _S, _BASES, _rng


def _not_zero(x: float, eps: float = 1e-2) -> float:
    """``highway_env.utils.not_zero``."""
    if abs(x) > eps:
        return x
    elif x >= 0:
        return eps
    else:
        return -eps


def _wrap_to_pi(x: float) -> float:
    """``highway_env.utils.wrap_to_pi`` (Python's float ``%`` is NumPy's ``remainder``)."""
    return ((x + _PI) % _TWO_PI) - _PI


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` of a scalar: ``min(max(x, low), high)``, ties keeping ``x`` as NumPy's clip does."""
    x = low if low > x else x
    return high if high < x else x


_IS_TYPE: dict[tuple[type, type], bool] = {}


def _is(obj: Any, cls: type) -> bool:
    """``isinstance(obj, cls)`` for vehicle classes, cached per type (ABC checks are slow)."""
    key = (type(obj), cls)
    known = _IS_TYPE.get(key)
    if known is None:
        known = _IS_TYPE[key] = isinstance(obj, cls)
    return known


# --- road ----------------------------------------------------------------------------------------
class _Lane:
    """Geometry of one straight lane along +x, as plain floats."""

    __slots__ = ("index", "lane", "sx", "sy", "length", "heading", "band", "reach", "end", "forbidden")

    def __init__(self, index: LaneIndex, lane: StraightLane) -> None:
        self.index = index
        self.lane = lane
        self.sx = float(lane.start[0])
        self.sy = float(lane.start[1])
        self.length = float(lane.length)
        self.heading = float(lane.heading)
        self.band = lane.width / 2 + 1  # on_lane(margin=1), as in Road.neighbour_vehicles
        self.reach = 2 * lane.width  # is_reachable_from
        self.end = lane.length - lane.VEHICLE_LENGTH / 2  # after_end
        self.forbidden = lane.forbidden


def _supported_lane(lane: AbstractLane) -> bool:
    return (
        type(lane) is StraightLane
        and lane.direction.tolist() == [1.0, 0.0]
        and lane.direction_lateral.tolist() == [0.0, 1.0]
        and float(lane.heading) == 0.0
        and isinstance(lane.width, (int, float))
    )


class FastRoad(Road):
    """A :class:`Road` with a lane index for neighbour queries and a collision broad phase.

    Same constructor as :class:`Road`. On a network of straight +x lanes without road objects its
    ``act``, ``step`` and ``neighbour_vehicles`` give exactly the stock results, faster; otherwise
    they run the stock code.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        lanes = []
        for _from, to_dict in self.network.graph.items():
            for _to, lane_list in to_dict.items():
                for _id, lane in enumerate(lane_list):
                    lanes.append(((_from, _to, _id), lane))
        supported = bool(lanes) and all(_supported_lane(lane) for _, lane in lanes)
        self.fast_lanes: list[_Lane] | None = [_Lane(i, lane) for i, lane in lanes] if supported else None
        """The lanes in ``get_closest_lane_index`` order, or ``None`` where the fast paths do not apply."""
        self.fast_lane_by_index: dict[Any, _Lane] = {g.index: g for g in self.fast_lanes or []}
        self.fast_lane_by_id: dict[int, _Lane] = {id(g.lane): g for g in self.fast_lanes or []}
        self.fast_uniform = None
        """``(start x, length, heading, [start y per lane])`` when all lanes share the first three."""
        if self.fast_lanes and len({(g.sx, g.length, g.heading) for g in self.fast_lanes}) == 1:
            g = self.fast_lanes[0]
            self.fast_uniform = (g.sx, g.length, g.heading, [g.sy for g in self.fast_lanes])
        self._members: dict[Any, list[tuple[float, Vehicle]]] | None = None

    @property
    def fast(self) -> bool:
        """Whether the fast paths apply (straight +x lanes, no objects, no connected-lane search)."""
        return self.fast_lanes is not None and not self.objects and not self.neighbour_vehicles_connected_lanes

    # decisions ------------------------------------------------------------------------------
    def act(self) -> None:
        if not self.fast or not all(type(v).act in _POSITION_KEEPING_ACTS for v in self.vehicles):
            return super().act()
        self._members = self._lane_members()
        try:
            for vehicle in self.vehicles:
                vehicle.act()
        finally:
            self._members = None

    def _lane_members(self) -> dict[Any, list[tuple[float, Vehicle]]]:
        """For every lane, ``(longitudinal, vehicle)`` of the vehicles ``on_lane(margin=1)``, in road order."""
        lanes = self.fast_lanes
        lists = [[] for _ in lanes]
        bands = [
            (g.sy, g.band, g.sx, -g.lane.VEHICLE_LENGTH, g.length + g.lane.VEHICLE_LENGTH, lists[k])
            for k, g in enumerate(lanes)
        ]
        for v in self.vehicles:
            if _is(v, Landmark):
                continue
            x, y = v.position.tolist()
            for sy, band, sx, low, high, members in bands:
                if abs(y - sy) <= band:  # lane.on_lane(position, margin=1)
                    s = x - sx
                    if low <= s < high:
                        members.append((s, v))
        return {g.index: lists[k] for k, g in enumerate(lanes)}

    def neighbour_vehicles(
        self, vehicle: Vehicle, lane_index: LaneIndex = None
    ) -> tuple[Vehicle | None, Vehicle | None]:
        members = self._members
        if members is None:
            return super().neighbour_vehicles(vehicle, lane_index)
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        candidates = members.get(lane_index)
        if candidates is None:
            return super().neighbour_vehicles(vehicle, lane_index)
        s = vehicle.position.item(0) - self.fast_lane_by_index[lane_index].sx
        s_front = s_rear = None
        v_front = v_rear = None
        for s_v, v in candidates:
            if v is vehicle:
                continue
            if s <= s_v and (s_front is None or s_v <= s_front):
                s_front = s_v
                v_front = v
            if s_v < s and (s_rear is None or s_v > s_rear):
                s_rear = s_v
                v_rear = v
        return v_front, v_rear

    # dynamics -------------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        if not self.fast:
            return super().step(dt)
        vehicles = self.vehicles
        for vehicle in vehicles:
            vehicle.step(dt)
        boxes: dict[int, tuple[float, ...] | None] = {}
        for i, j in self._collision_candidates(dt):
            if i not in boxes:
                boxes[i] = _swept_box(vehicles[i], dt)
            if j not in boxes:
                boxes[j] = _swept_box(vehicles[j], dt)
            if _surely_apart(boxes[i], boxes[j]):
                continue  # stock handle_collisions would find neither an intersection nor a future one
            vehicles[i].handle_collisions(vehicles[j], dt)

    def _collision_candidates(self, dt: float) -> list[tuple[int, int]]:
        """Pairs ``i < j`` (in the stock loop order) that the stock spherical pre-check may accept.

        The stock test rejects a pair when ``|p_j - p_i| > (diag_i + diag_j) / 2 + speed_i * dt``;
        a pair is dropped here only when ``|dx|`` or ``|dy|`` exceeds an upper bound of that radius
        over all pairs (with a margin far above rounding), so no pair that could collide is lost.
        """
        vehicles = self.vehicles
        n = len(vehicles)
        if n < 2:
            return []
        points = []
        diagonal = 0.0
        reach = 0.0
        for i, v in enumerate(vehicles):
            x, y = v.position.tolist()
            points.append((x, y, i))
            diagonal = max(diagonal, float(v.diagonal))
            reach = max(reach, float(v.speed) * dt)
        radius = (diagonal + reach) * (1 + 1e-9) + 1e-6
        if not math.isfinite(radius):
            return [(i, j) for i in range(n) for j in range(i + 1, n)]
        points.sort()
        pairs = []
        for k, (x, y, i) in enumerate(points):
            for m in range(k + 1, n):
                x2, y2, j = points[m]
                if x2 - x > radius:
                    break
                if abs(y2 - y) <= radius:
                    pairs.append((i, j) if i < j else (j, i))
        pairs.sort()
        return pairs


_SAT_MARGIN = 1e-6
"""[m] A pair is skipped only when separated by more than this (rounding is ~1e-11 m here)."""


def _swept_box(v: Any, dt: float) -> tuple[float, ...] | None:
    """``(x, y, cos, sin, L/2, W/2, dx, dy)`` of a stock rectangular object, or ``None``."""
    cls = type(v)
    if not (
        cls.polygon is _STOCK_POLYGON
        and cls._is_colliding is _STOCK_IS_COLLIDING
        and cls.handle_collisions is _STOCK_HANDLE_COLLISIONS
        and cls.velocity is _STOCK_VELOCITY
    ):
        return None
    x, y = v.position.tolist()
    c, s = math.cos(v.heading), math.sin(v.heading)
    speed = float(v.speed)
    return x, y, c, s, v.LENGTH / 2, v.WIDTH / 2, speed * c * dt, speed * s * dt


def _surely_apart(a: tuple[float, ...] | None, b: tuple[float, ...] | None) -> bool:
    """Whether ``utils.are_polygons_intersecting`` surely returns neither intersecting nor will_intersect.

    The stock test projects both rectangles on the edge normals of both and extends the interval
    of the first by its displacement relative to the second (``velocity * dt``); it reports
    "will intersect" unless one axis separates the extended interval, and "intersecting" unless
    one axis separates the plain interval (a subset of the extended one). One axis separating the
    extended intervals by more than :data:`_SAT_MARGIN`, computed here in closed form for the
    rectangles, therefore decides both flags False whatever the rounding of the stock code.
    """
    if a is None or b is None:
        return False
    xa, ya, ca, sa, la, wa, dxa, dya = a
    xb, yb, cb, sb, lb, wb, dxb, dyb = b
    ddx, ddy = dxa - dxb, dya - dyb
    for nx, ny in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        center = (xb - xa) * nx + (yb - ya) * ny  # B's centre relative to A's, along the axis
        ra = la * abs(ca * nx + sa * ny) + wa * abs(-sa * nx + ca * ny)
        rb = lb * abs(cb * nx + sb * ny) + wb * abs(-sb * nx + cb * ny)
        shift = ddx * nx + ddy * ny
        low_a, high_a = -ra + min(shift, 0.0), ra + max(shift, 0.0)
        if center - rb - high_a > _SAT_MARGIN or low_a - (center + rb) > _SAT_MARGIN:
            return True
    return False


# --- vehicles ------------------------------------------------------------------------------------
def _fast_lanes(vehicle: Vehicle) -> FastRoad | None:
    road = vehicle.road
    return road if getattr(road, "fast_lanes", None) is not None else None


class FastVehicleMixin:
    """Scalar kinematics (``Vehicle.step``) and lane lookups; put it before a Vehicle class."""

    def step(self, dt: float) -> None:
        road = _fast_lanes(self)
        if road is None:
            return super().step(dt)
        self.clip_actions()
        action = self.action
        speed = self.speed
        beta = _atan(1 / 2 * _tan(action["steering"]))
        heading = self.heading
        angle = heading + beta
        vx = speed * _cos(angle)
        vy = speed * _sin(angle)
        position = self.position
        x, y = position.tolist()
        position[0] = x + vx * dt
        position[1] = y + vy * dt
        if self.impact is not None:
            self.position += self.impact
            self.crashed = True
            self.impact = None
        self.heading = heading + speed * _sin(beta) / (self.LENGTH / 2) * dt
        self.speed = speed + action["acceleration"] * dt
        self.on_state_update()

    def on_state_update(self) -> None:
        road = _fast_lanes(self)
        if road is None:
            return super().on_state_update()
        x, y = self.position.tolist()
        heading = self.heading
        # RoadNetwork.get_closest_lane_index: argmin of lane.distance_with_heading, first on ties
        uniform = road.fast_uniform
        if uniform is not None:  # every lane has the same start x, length and heading
            sx, length, lane_heading, starts_y = uniform
            s = x - sx
            beyond = s - length
            beyond = 0 if 0 > beyond else beyond
            before = 0 - s
            before = 0 if 0 > before else before
            angle = abs(_wrap_to_pi(heading - lane_heading))
            angle = 1.0 * angle
            distances = [abs(y - sy) + beyond + before + angle for sy in starts_y]
            best = road.fast_lanes[distances.index(min(distances))]
        else:
            best = None
            best_distance = 0.0
            for g in road.fast_lanes:
                s = x - g.sx
                r = y - g.sy
                angle = abs(_wrap_to_pi(heading - g.heading))
                distance = abs(r) + max(s - g.length, 0) + max(0 - s, 0) + 1.0 * angle
                if best is None or distance < best_distance:
                    best, best_distance = g, distance
        self.lane_index = best.index
        self.lane = best.lane
        if road.record_history:
            self.history.appendleft(self.create_from(self))

    def lane_distance_to(self, other: Any, lane: AbstractLane = None) -> float:
        if not other:
            return np.nan
        if not lane:
            lane = self.lane
        road = _fast_lanes(self)
        g = road.fast_lane_by_id.get(id(lane)) if road is not None else None
        if g is None or g.lane is not lane:
            return super().lane_distance_to(other, lane)
        return (other.position.item(0) - g.sx) - (self.position.item(0) - g.sx)


class FastControlledMixin(FastVehicleMixin):
    """Scalar steering / speed controllers and road following of a ControlledVehicle."""

    def _target_lane(self, lane_index: LaneIndex) -> _Lane | None:
        road = _fast_lanes(self)
        return road.fast_lane_by_index.get(lane_index) if road is not None else None

    def follow_road(self) -> None:
        g = self._target_lane(self.target_lane_index)
        if g is None or self.position.item(0) - g.sx > g.end:
            return super().follow_road()  # stock after_end / next_lane (never on a long road)

    def steering_control(self, target_lane_index: LaneIndex) -> float:
        g = self._target_lane(target_lane_index)
        if g is None:
            return super().steering_control(target_lane_index)
        return self._steer(g)

    def _steer(self, g: _Lane) -> float:
        """``ControlledVehicle.steering_control`` towards lane ``g`` (helpers inlined, same operations)."""
        lateral = self.position.item(1) - g.sy
        speed = self.speed
        nz = speed if abs(speed) > 1e-2 else (1e-2 if speed >= 0 else -1e-2)  # utils.not_zero
        lane_future_heading = g.heading  # a straight lane's heading_at(...)
        lateral_speed_command = -self.KP_LATERAL * lateral
        u = lateral_speed_command / nz
        u = -1 if -1 > u else u  # np.clip(u, -1, 1)
        u = 1 if 1 < u else u
        heading_command = _asin(u)
        heading_command = _MINUS_QUARTER_PI if _MINUS_QUARTER_PI > heading_command else heading_command
        heading_command = _QUARTER_PI if _QUARTER_PI < heading_command else heading_command
        heading_ref = lane_future_heading + heading_command
        heading_rate_command = self.KP_HEADING * (((heading_ref - self.heading + _PI) % _TWO_PI) - _PI)
        u = self.LENGTH / 2 / nz * heading_rate_command
        u = -1 if -1 > u else u
        u = 1 if 1 < u else u
        slip_angle = _asin(u)
        steering_angle = _atan(2 * _tan(slip_angle))
        limit = self.MAX_STEERING_ANGLE
        steering_angle = -limit if -limit > steering_angle else steering_angle
        steering_angle = limit if limit < steering_angle else steering_angle
        return float(steering_angle)

    def _is_reachable(self, lane_index: LaneIndex) -> bool:
        """``network.get_lane(lane_index).is_reachable_from(self.position)``."""
        g = self._target_lane(lane_index)
        if g is None:
            return self.road.network.get_lane(lane_index).is_reachable_from(self.position)
        if g.forbidden:
            return False
        x, y = self.position.tolist()
        s = x - g.sx
        return abs(y - g.sy) <= g.reach and 0 <= s < g.length + g.lane.VEHICLE_LENGTH


class FastMDPVehicle(FastControlledMixin, MDPVehicle):
    """highway-env's :class:`MDPVehicle` (the controlled vehicle) on the fast code paths."""

    def act(self, action: dict | str = None) -> None:
        if action is not None or self._target_lane(self.target_lane_index) is None:
            return super().act(action)  # meta-actions: once per policy step, stock code
        # ControlledVehicle.act(None) then Vehicle.act
        self.follow_road()
        steering = self.steering_control(self.target_lane_index)
        acceleration = self.speed_control(self.target_speed)
        self.action = {
            "steering": _clip(steering, -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE),
            "acceleration": acceleration,
        }


class FastIDMMixin(FastControlledMixin):
    """Scalar IDM and MOBIL of an :class:`IDMVehicle` subclass; put it first in the bases.

    On a road that is not a :class:`FastRoad` every method runs highway-env's own code.
    """

    def step(self, dt: float) -> None:
        if _fast_lanes(self) is None:
            return IDMVehicle.step(self, dt)
        self.timer += dt
        FastVehicleMixin.step(self, dt)

    def act(self, action: dict | str = None) -> None:
        road = _fast_lanes(self)
        lanes = road.fast_lane_by_index if road is not None else {}
        g = lanes.get(self.target_lane_index)
        if g is None:
            return IDMVehicle.act(self, action)
        if self.crashed:
            return
        if self.position.item(0) - g.sx > g.end:  # follow_road: stock after_end / next_lane
            ControlledVehicle.follow_road(self)
        if self.enable_lane_change:
            self.change_lane_policy()
        g = lanes.get(self.target_lane_index)
        steering = self._steer(g) if g is not None else self.steering_control(self.target_lane_index)
        limit = self.MAX_STEERING_ANGLE
        steering = -limit if -limit > steering else steering  # np.clip
        steering = limit if limit < steering else steering
        front_vehicle, rear_vehicle = road.neighbour_vehicles(self, self.lane_index)
        acceleration = self.acceleration(self, front_vehicle, rear_vehicle)
        if self.lane_index != self.target_lane_index:
            front_vehicle, rear_vehicle = road.neighbour_vehicles(self, self.target_lane_index)
            target_idm_acceleration = self.acceleration(self, front_vehicle, rear_vehicle)
            acceleration = min(acceleration, target_idm_acceleration)
        acceleration = _clip(acceleration, -self.ACC_MAX, self.ACC_MAX)
        self.action = {"steering": steering, "acceleration": acceleration}

    def acceleration(self, ego_vehicle: Any, front_vehicle: Any = None, rear_vehicle: Any = None) -> float:
        if _fast_lanes(self) is None:
            return IDMVehicle.acceleration(self, ego_vehicle, front_vehicle, rear_vehicle)
        if not ego_vehicle or not _is(ego_vehicle, Vehicle):
            return 0
        ego_target_speed = getattr(ego_vehicle, "target_speed", 0)
        lane = ego_vehicle.lane
        if lane and lane.speed_limit is not None:
            ego_target_speed = _clip(ego_target_speed, 0, lane.speed_limit)
        speed = ego_vehicle.speed
        speed = 0 if 0 > speed else speed  # max(speed, 0)
        t = ego_target_speed
        t = t if abs(t) > 1e-2 else (1e-2 if t >= 0 else -1e-2)  # utils.not_zero
        acceleration = self.COMFORT_ACC_MAX * (1 - _pow(speed / abs(t), self.DELTA))
        if front_vehicle:
            d = ego_vehicle.lane_distance_to(front_vehicle)
            d = d if abs(d) > 1e-2 else (1e-2 if d >= 0 else -1e-2)
            acceleration -= self.COMFORT_ACC_MAX * _square(self.desired_gap(ego_vehicle, front_vehicle) / d)
        return acceleration

    def desired_gap(self, ego_vehicle: Any, front_vehicle: Any = None, projected: bool = True) -> float:
        if _fast_lanes(self) is None:
            return IDMVehicle.desired_gap(self, ego_vehicle, front_vehicle, projected)
        if projected and not (
            type(ego_vehicle).direction is _STOCK_DIRECTION
            and type(ego_vehicle).velocity is _STOCK_VELOCITY
            and type(front_vehicle).velocity is _STOCK_VELOCITY
        ):
            return IDMVehicle.desired_gap(self, ego_vehicle, front_vehicle, projected)
        d0 = self.DISTANCE_WANTED
        tau = self.TIME_WANTED
        ab = -self.COMFORT_ACC_MAX * self.COMFORT_ACC_MIN
        speed = ego_vehicle.speed
        if projected:  # np.dot(ego.velocity - front.velocity, ego.direction)
            c, s = _cos(ego_vehicle.heading), _sin(ego_vehicle.heading)
            front_speed = front_vehicle.speed
            cf, sf = _cos(front_vehicle.heading), _sin(front_vehicle.heading)
            dv = _dot2(speed * c - front_speed * cf, speed * s - front_speed * sf, c, s)
        else:
            dv = speed - front_vehicle.speed
        return d0 + speed * tau + speed * dv / (2 * math.sqrt(ab))

    def change_lane_policy(self) -> None:
        road = _fast_lanes(self)
        if road is None:
            return IDMVehicle.change_lane_policy(self)
        if self.lane_index != self.target_lane_index:
            if self.lane_index[:2] == self.target_lane_index[:2]:
                for v in road.vehicles:
                    if (
                        v is not self
                        and v.lane_index != self.target_lane_index
                        and _is(v, ControlledVehicle)
                        and v.target_lane_index == self.target_lane_index
                    ):
                        d = self.lane_distance_to(v)
                        d_star = self.desired_gap(self, v)
                        if 0 < d < d_star:
                            self.target_lane_index = self.lane_index
                            break
            return
        if not self.LANE_CHANGE_DELAY < self.timer:  # utils.do_every
            return
        self.timer = 0
        for lane_index in road.network.side_lanes(self.lane_index):
            if not self._is_reachable(lane_index):
                continue
            if abs(self.speed) < 1:
                continue
            if self.mobil(lane_index):
                self.target_lane_index = lane_index

    def mobil(self, lane_index: LaneIndex) -> bool:
        road = _fast_lanes(self)
        if road is None:
            return IDMVehicle.mobil(self, lane_index)
        new_preceding, new_following = road.neighbour_vehicles(self, lane_index)
        new_following_a = self.acceleration(ego_vehicle=new_following, front_vehicle=new_preceding)
        new_following_pred_a = self.acceleration(ego_vehicle=new_following, front_vehicle=self)
        if new_following_pred_a < -self.LANE_CHANGE_MAX_BRAKING_IMPOSED:
            return False
        old_preceding, old_following = road.neighbour_vehicles(self)
        self_pred_a = self.acceleration(ego_vehicle=self, front_vehicle=new_preceding)
        if self.route and self.route[0][2] is not None:
            if np.sign(lane_index[2] - self.target_lane_index[2]) != np.sign(
                self.route[0][2] - self.target_lane_index[2]
            ):
                return False
            elif self_pred_a < -self.LANE_CHANGE_MAX_BRAKING_IMPOSED:
                return False
        else:
            self_a = self.acceleration(ego_vehicle=self, front_vehicle=old_preceding)
            old_following_a = self.acceleration(ego_vehicle=old_following, front_vehicle=self)
            old_following_pred_a = self.acceleration(ego_vehicle=old_following, front_vehicle=old_preceding)
            jerk = (
                self_pred_a
                - self_a
                + self.POLITENESS * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a)
            )
            if jerk < self.LANE_CHANGE_MIN_ACC_GAIN:
                return False
        return True


class FastIDMVehicle(FastIDMMixin, IDMVehicle):
    """highway-env's :class:`IDMVehicle` with the fast code paths."""


_FAST_VARIANTS: dict[type, type] = {IDMVehicle: FastIDMVehicle, MDPVehicle: FastMDPVehicle}


def fast_variant(cls: type) -> type:
    """The fast variant of a vehicle class (``cls`` itself where it has none, or is one already).

    Our B-GAP drivers (:mod:`sb3_mqlc.envs.behaviors`) are fast already: they include
    :class:`FastIDMMixin`, which runs the stock code wherever the road is not a :class:`FastRoad`.
    """
    if issubclass(cls, FastVehicleMixin):
        return cls
    return _FAST_VARIANTS.get(cls, cls)


def fast_vehicle_factory(factory: Any) -> Any:
    """``factory`` (a vehicle class or a ``functools.partial`` of one) with the fast variant class."""
    if isinstance(factory, functools.partial):
        return functools.partial(fast_variant(factory.func), *factory.args, **factory.keywords)
    return fast_variant(factory)


_STOCK_DIRECTION = Vehicle.direction
_STOCK_POLYGON = Vehicle.polygon
_STOCK_IS_COLLIDING = Vehicle._is_colliding
_STOCK_HANDLE_COLLISIONS = Vehicle.handle_collisions
_STOCK_VELOCITY = Vehicle.velocity
_POSITION_KEEPING_ACTS = {
    Vehicle.act,
    ControlledVehicle.act,
    MDPVehicle.act,
    IDMVehicle.act,
    FastMDPVehicle.act,
    FastIDMMixin.act,
}
"""``act`` methods that only decide (never move a vehicle), so the lane index stays valid."""
