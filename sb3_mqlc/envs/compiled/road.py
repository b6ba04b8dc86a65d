"""``highway_env.road.road.Road``, compiled: ``act`` and ``step`` of every vehicle of a batch of roads.

One substep is ``Road.act`` (every vehicle decides, in road order) then ``Road.step`` (every vehicle
moves, then the collision test of every pair ``i < j`` in road order). Two paths give the same bits:

- :func:`simulate`, the whole policy step in one compiled call, where NumPy's ``tan``, ``arctan``,
  ``arcsin`` and ``power`` equal libm's on this machine (:func:`checks.libm_exact`, true on the
  AVX2 CPUs measured) and the compiled collision test equals highway-env's;
- :func:`substep_staged` elsewhere (NumPy's AVX-512 loops): the same rules cut at highway-env's
  NumPy calls, which run on the arrays of all vehicles in between (``controller``'s stages).

Every vehicle is visited in road order; vehicle ``n`` drives in env ``vehicles.env[n]``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sb3_mqlc.envs.compiled import behavior, controller, kinematics
from sb3_mqlc.envs.compiled.controller import lateral_speed_ratio, slip_angle_ratio, steering_angle
from sb3_mqlc.envs.compiled.layout import Scene, scene
from sb3_mqlc.envs.compiled.utils import jit


@jit
def directions(scene: Scene) -> None:
    """``cos`` / ``sin`` of every heading (``Vehicle.direction``), once per substep."""
    v = scene.vehicles
    for n in range(v.shape[0]):
        v[n].cos, v[n].sin = np.cos(v[n].heading), np.sin(v[n].heading)


@jit
def act(scene: Scene) -> None:
    """``Road.act``: every vehicle's ``act()`` in road order."""
    for n in range(scene.vehicles.shape[0]):
        behavior.act(scene, n)


@jit
def move(scene: Scene, dt: float, pairs: np.ndarray) -> int:
    """``Road.step`` up to the collision test: every vehicle's ``step(dt)``; then the pairs ``i < j`` of
    each env (in the stock loop order) that :func:`kinematics.surely_apart` cannot rule out, into
    ``pairs``; returns their count."""
    v = scene.vehicles
    for n in range(v.shape[0]):
        kinematics.clip_actions(scene, n)
        kinematics.step(scene, n, dt, kinematics.slip_angle(v[n].steering))
    return candidate_pairs(scene, dt, pairs)


@jit
def candidate_pairs(scene: Scene, dt: float, pairs: np.ndarray) -> int:
    count = 0
    starts = scene.starts
    for k in range(starts.shape[0] - 1):
        for i in range(starts[k], starts[k + 1]):
            for j in range(i + 1, starts[k + 1]):
                if not kinematics.surely_apart(scene, i, j, dt):
                    pairs[count, 0], pairs[count, 1] = i, j
                    count += 1
    return count


@jit
def handle_collisions(scene: Scene, pairs: np.ndarray, count: int, dt: float) -> None:
    """The rest of ``Road.step``: ``handle_collisions`` of the candidate pairs, in order."""
    for r in range(count):
        kinematics.handle_collisions(scene, pairs[r, 0], pairs[r, 1], dt)


@jit
def simulate(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    frames: int,
    dt: float,
    pairs: np.ndarray,
    collide: bool,
) -> int:
    """``frames`` substeps (``Road.act`` + ``Road.step``) of every env, with libm throughout.

    :param collide: run the compiled collision test; if ``False`` (it differs from highway-env's
        here), ``frames`` must be 1 and the candidate pairs are left in ``pairs`` for the caller
    :return: the number of candidate pairs left for the caller (0 when ``collide``)
    """
    s = scene(vehicles, lanes, starts, fma_dot)
    count = 0
    for _ in range(frames):
        directions(s)
        act(s)
        count = move(s, dt, pairs)
        if collide:
            handle_collisions(s, pairs, count, dt)
            count = 0
    return count


# --- the staged path: highway-env's NumPy calls on whole arrays between the compiled stages ----------
class Stages:
    """Work arrays of :func:`substep_staged` for one batch (the IDM exponents are read at reset).

    :param vehicles: the batch's vehicles (their IDM exponents)
    :param starts: the first vehicle of each env, then the vehicle count
    """

    def __init__(self, vehicles: np.ndarray, starts: np.ndarray) -> None:
        sizes = np.diff(starts)
        self.power_offsets = np.concatenate([[0], np.cumsum(sizes * sizes)[:-1]]).astype(np.int64)
        """Where each env's (ego, driver) pairs start in the free-road arrays."""
        drivers = np.concatenate([np.tile(np.arange(a, b), b - a) for a, b in zip(starts[:-1], starts[1:])])
        self.delta = np.ascontiguousarray(vehicles["DELTA"][drivers.astype(np.int64)])
        self.base = np.zeros(len(drivers))
        self.power = np.zeros(len(drivers))
        self.u = np.zeros(vehicles.shape[0])


@jit
def _stage_decide(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    power: np.ndarray,
    power_offsets: np.ndarray,
    u: np.ndarray,
) -> None:
    """Every vehicle's decision (``behavior.decide``) and the input of its first ``arcsin``."""
    s = Scene(vehicles, lanes, starts, fma_dot, power, power_offsets)
    for n in range(u.shape[0]):
        behavior.decide(s, n)
        u[n] = lateral_speed_ratio(s, n)


@jit
def _stage_bases(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    base: np.ndarray,
) -> None:
    """The directions, and ``behavior.free_road_base`` of every ego for every driver of its env."""
    s = scene(vehicles, lanes, starts, fma_dot)
    directions(s)
    p = 0
    for k in range(starts.shape[0] - 1):
        for ego in range(starts[k], starts[k + 1]):
            value = behavior.free_road_base(s, ego)
            for _ in range(starts[k], starts[k + 1]):
                base[p] = value
                p += 1


@jit
def _stage_heading(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    u: np.ndarray,
) -> None:
    """``u = slip_angle_ratio(heading_command = u)`` of every vehicle."""
    s = scene(vehicles, lanes, starts, fma_dot)
    for n in range(u.shape[0]):
        u[n] = slip_angle_ratio(s, n, u[n])


@jit
def _stage_steering(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    u: np.ndarray,
) -> None:
    """The steering of every vehicle from ``u = arctan(2 tan(slip))``, ``clip_actions``; ``u`` = the steering."""
    s = scene(vehicles, lanes, starts, fma_dot)
    v = s.vehicles
    for n in range(u.shape[0]):
        v[n].steering = steering_angle(s, n, u[n])
        kinematics.clip_actions(s, n)
        u[n] = v[n].steering


@jit
def _stage_move(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    beta: np.ndarray,
    dt: float,
    pairs: np.ndarray,
) -> int:
    """Every vehicle's ``step`` with slip angle ``beta``; the candidate pairs (:func:`candidate_pairs`)."""
    s = scene(vehicles, lanes, starts, fma_dot)
    for n in range(beta.shape[0]):
        kinematics.step(s, n, dt, beta[n])
    return candidate_pairs(s, dt, pairs)


@jit
def _scale(x: np.ndarray, factor: float) -> None:
    for n in range(x.shape[0]):
        x[n] = factor * x[n]


@jit
def _collide_compiled(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    pairs: np.ndarray,
    count: int,
    dt: float,
) -> None:
    handle_collisions(scene(vehicles, lanes, starts, fma_dot), pairs, count, dt)


def substep_staged(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    stages: Stages,
    dt: float,
    pairs: np.ndarray,
    collide: Callable[[np.ndarray, float], None] | None,
) -> None:
    """One ``Road.act`` + ``Road.step`` of every vehicle with NumPy's own ``power``, ``arcsin``, ``tan``, ``arctan``.

    :param collide: highway-env's collision test of the candidate pairs on the vehicle objects, or
        ``None`` for the compiled one
    """
    args = (vehicles, lanes, starts, fma_dot)
    u = stages.u
    _stage_bases(*args, stages.base)
    np.power(stages.base, stages.delta, out=stages.power)  # IDM's free-road term of every (ego, driver) pair
    _stage_decide(*args, stages.power, stages.power_offsets, u)
    np.arcsin(u, out=u)  # steering_control: heading_command
    _stage_heading(*args, u)
    np.arcsin(u, out=u)  # slip_angle
    np.tan(u, out=u)
    _scale(u, 2.0)
    np.arctan(u, out=u)  # steering_angle
    _stage_steering(*args, u)
    np.tan(u, out=u)  # Vehicle.step's beta
    _scale(u, 1 / 2)
    np.arctan(u, out=u)
    count = _stage_move(*args, u, dt, pairs)
    if count:
        if collide is None:
            _collide_compiled(*args, pairs, count, dt)
        else:
            collide(pairs[:count], dt)


@jit
def meta_actions(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    fma_dot: bool,
    agents: np.ndarray,
    codes: np.ndarray,
    target_speeds: np.ndarray,
) -> None:
    """``MDPVehicle.act(action)`` of every agent (:func:`sb3_mqlc.envs.compiled.controller.meta_actions`)."""
    controller.meta_actions(scene(vehicles, lanes, starts, fma_dot), agents, codes, target_speeds)
