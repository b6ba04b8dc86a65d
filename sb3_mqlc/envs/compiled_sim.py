"""A compiled (Numba) simulation core for straight multi-lane highways, bit-identical to highway-env.

The state of every vehicle lives in arrays (structure of arrays, :class:`CompiledRoad`), and one
policy step runs all its substeps as a few compiled phases over all vehicles:

1. ``np.power`` of every IDM free-road term (``max(v, 0) / |v_target|`` of each ego, raised to the
   ``DELTA`` of each deciding driver, all pairs of one env);
2. compiled :func:`_decide`: MOBIL lane changes and the abort rule (sequential, in road order, as
   ``Road.act``), IDM / speed-controller accelerations, ``clip_actions``, and the first inputs of
   the steering controller;
3. the steering controller's ``arcsin`` / ``tan`` / ``arctan`` chain and the kinematic slip angle
   with NumPy on the arrays of all vehicles;
4. compiled :func:`_move`: the bicycle-model step, impacts, the closest lane, and a conservative
   collision filter; the few pairs it cannot rule out go through :func:`_collide_all`
   (highway-env's polygon test with NumPy's rounding, checked against highway-env's own
   ``handle_collisions`` at first use; that one runs on the vehicle objects where they differ),
   in the stock pair order.

Why NumPy between the compiled phases: highway-env calls NumPy's ``tan``, ``arctan``, ``arcsin``
and ``power``; on CPUs where NumPy dispatches them to its AVX-512 (SVML) loops they differ from
libm (which Numba calls) in the last bit, while NumPy's array and scalar results agree. Calling
NumPy on whole arrays gets NumPy's own results on every CPU. ``sin``, ``cos`` and ``sqrt`` are
compiled (libm, compared with NumPy when the core is first used) and the 2-vector ``np.dot`` of
IDM's projected speed difference is reproduced with a fused multiply-add where that is what NumPy
does (:func:`compiled_primitives`). Anything this module cannot reproduce raises a clear error or,
for a primitive that disagrees, makes :func:`compiled_available` return ``False`` (the env then
falls back to the pure-Python fast path of :mod:`sb3_mqlc.envs.fast_sim`).

Supported scene: one road segment of :class:`StraightLane` s along +x (``straight_road_network``),
no road objects, vehicles that are highway-env :class:`MDPVehicle` s or IDM drivers with the stock
IDM/MOBIL code (our B-GAP drivers, highway-env's ``IDMVehicle``), no planned routes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from highway_env.road.road import Road
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

from sb3_mqlc.envs.behaviors import DRIVER_TYPES
from sb3_mqlc.envs.fast_sim import PRIMITIVES, FastIDMVehicle, FastMDPVehicle, _supported_lane

try:  # Numba is a core dependency; without it the env falls back to the fast path
    import numba
    from numba import njit
    from numba.core import types
    from numba.extending import intrinsic

    NUMBA_IMPORT_ERROR: str | None = None
except ImportError as exc:  # pragma: no cover - exercised only where Numba is missing
    numba = None  # type: ignore[assignment]
    NUMBA_IMPORT_ERROR = str(exc)

# --- state layout ------------------------------------------------------------------------------
# float state F[n, :]
X, Y, H, V, VT, TIMER, STEER, ACC, IMPX, IMPY, BASE, U1, HL, COS, SIN = range(15)
N_FLOAT = 15
# int state I[n, :]
LANE, TLANE, CRASHED, HASIMP, KIND = range(5)
N_INT = 5
KIND_MDP, KIND_IDM = 0, 1
# parameters Q[n, :]
(
    LENGTH,
    WIDTH,
    DIAG,
    MAXV,
    MINV,
    MAXSTEER,
    KPA,
    KPH,
    KPL,
    ACCMAX,
    CAMAX,
    CAMIN,
    D0,
    TAU,
    DELTA,
    POLITE,
    GAIN,
    BRAKE,
    DELAY,
    LANECHANGE,
) = range(20)
N_PARAM = 20
# lanes G[l, :]
SX, SY, LLEN, LWIDTH, FORBID, SPEEDLIM, LHEAD, VLEN = range(8)
N_LANE = 8

_IDM_CLASSES = (IDMVehicle, FastIDMVehicle, *DRIVER_TYPES.values())
_MDP_CLASSES = (MDPVehicle, FastMDPVehicle)

_SAT_MARGIN = 1e-6
"""[m] A pair is ruled out only when separated by more than this (rounding is ~1e-11 m here)."""


# --- compiled kernels ----------------------------------------------------------------------------
if numba is not None:

    @intrinsic
    def _fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
        """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``)."""
        sig = types.float64(types.float64, types.float64, types.float64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.fma(*args)

        return sig, codegen

    jit = njit(cache=True, nogil=True)

    @jit
    def _dot_fma(a0: float, a1: float, b0: float, b1: float) -> float:
        return _fma(a1, b1, a0 * b0)  # type: ignore[call-arg]  # an intrinsic: typed by Numba

    @jit
    def _dot_plain(a0: float, a1: float, b0: float, b1: float) -> float:
        return a0 * b0 + a1 * b1

    @jit
    def _libm(x: np.ndarray) -> np.ndarray:
        out = np.empty((3, x.shape[0]))
        for i in range(x.shape[0]):
            out[0, i] = math.sin(x[i])
            out[1, i] = math.cos(x[i])
            out[2, i] = math.sqrt(abs(x[i]))
        return out

    @jit
    def _not_zero(x: float) -> float:
        if abs(x) > 1e-2:
            return x
        elif x >= 0:
            return 1e-2
        return -1e-2

    @jit
    def _clip(x: float, low: float, high: float) -> float:
        x = low if low > x else x
        return high if high < x else x

    @jit
    def _bases(F: np.ndarray, I: np.ndarray, G: np.ndarray, starts: np.ndarray, pair_base: np.ndarray) -> None:  # noqa: E741
        """IDM's ``max(v, 0) / |not_zero(v_target)|`` of every vehicle as an ego, and of every (ego, driver) pair."""
        for n in range(F.shape[0]):
            target = F[n, VT]
            limit = G[I[n, LANE], SPEEDLIM]
            if not np.isnan(limit):
                target = _clip(target, 0.0, limit)
            speed = F[n, V]
            speed = 0.0 if 0.0 > speed else speed
            F[n, BASE] = speed / abs(_not_zero(target))
        p = 0
        for k in range(starts.shape[0] - 1):
            for e in range(starts[k], starts[k + 1]):
                for _ in range(starts[k], starts[k + 1]):
                    pair_base[p] = F[e, BASE]
                    p += 1

    @jit
    def _scale(x: np.ndarray, factor: float) -> None:
        for n in range(x.shape[0]):
            x[n] = factor * x[n]

    @jit
    def _steer_final(F: np.ndarray, I: np.ndarray, Q: np.ndarray, steering: np.ndarray) -> None:  # noqa: E741
        """The steering clips of ``steering_control`` and ``act``, and ``clip_actions``' zero for crashed vehicles."""
        for n in range(F.shape[0]):
            limit = Q[n, MAXSTEER]
            value = _clip(_clip(steering[n], -limit, limit), -limit, limit)
            if I[n, CRASHED] != 0:
                value = 0.0
            F[n, STEER] = steering[n] = value

    @jit
    def _gap(F: np.ndarray, Q: np.ndarray, j: int, e: int, f: int, fma_dot: bool) -> float:
        """``IDMVehicle.desired_gap(ego=e, front=f)`` with the parameters of driver ``j``."""
        ab = -Q[j, CAMAX] * Q[j, CAMIN]
        speed = F[e, V]
        c, s = F[e, COS], F[e, SIN]  # cos / sin of the headings, computed once per substep
        front_speed = F[f, V]
        cf, sf = F[f, COS], F[f, SIN]
        dvx = speed * c - front_speed * cf
        dvy = speed * s - front_speed * sf
        dv = _dot_fma(dvx, dvy, c, s) if fma_dot else _dot_plain(dvx, dvy, c, s)
        return Q[j, D0] + speed * Q[j, TAU] + speed * dv / (2 * math.sqrt(ab))

    @jit
    def _idm(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        Q: np.ndarray,
        G: np.ndarray,
        P: np.ndarray,
        p0: int,
        a: int,
        m: int,
        j: int,
        e: int,
        f: int,
        fma_dot: bool,
    ) -> float:
        """``IDMVehicle.acceleration(ego=e, front=f)`` of driver ``j`` (``e < 0``: no ego, ``f < 0``: no front)."""
        if e < 0:
            return 0.0
        acceleration = Q[j, CAMAX] * (1 - P[p0 + (e - a) * m + (j - a)])
        if f >= 0:
            sx = G[I[e, LANE], SX]
            d = _not_zero((F[f, X] - sx) - (F[e, X] - sx))
            r = _gap(F, Q, j, e, f, fma_dot) / d
            acceleration -= Q[j, CAMAX] * (r * r)
        return acceleration

    @jit
    def _neighbours(F: np.ndarray, G: np.ndarray, a: int, b: int, j: int, lane: int) -> tuple[int, int]:
        """``Road.neighbour_vehicles(j, lane)``: (front, rear) indices, ``-1`` for none."""
        sx, sy = G[lane, SX], G[lane, SY]
        band = G[lane, LWIDTH] / 2 + 1
        low, high = -G[lane, VLEN], G[lane, LLEN] + G[lane, VLEN]
        s = F[j, X] - sx
        front = rear = -1
        s_front = s_rear = 0.0
        for v in range(a, b):
            if v == j:
                continue
            if not abs(F[v, Y] - sy) <= band:
                continue
            s_v = F[v, X] - sx
            if not (low <= s_v < high):
                continue
            if s <= s_v and (front < 0 or s_v <= s_front):
                front, s_front = v, s_v
            if s_v < s and (rear < 0 or s_v > s_rear):
                rear, s_rear = v, s_v
        return front, rear

    @jit
    def _reachable(F: np.ndarray, G: np.ndarray, j: int, lane: int) -> bool:
        if G[lane, FORBID] != 0:
            return False
        s = F[j, X] - G[lane, SX]
        return abs(F[j, Y] - G[lane, SY]) <= 2 * G[lane, LWIDTH] and 0 <= s < G[lane, LLEN] + G[lane, VLEN]

    @jit
    def _mobil(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        Q: np.ndarray,
        G: np.ndarray,
        P: np.ndarray,
        p0: int,
        a: int,
        b: int,
        j: int,
        lane: int,
        fma_dot: bool,
    ) -> bool:
        """``IDMVehicle.mobil(lane)`` of driver ``j`` (no planned route)."""
        m = b - a
        new_preceding, new_following = _neighbours(F, G, a, b, j, lane)
        new_following_a = _idm(F, I, Q, G, P, p0, a, m, j, new_following, new_preceding, fma_dot)
        new_following_pred_a = _idm(F, I, Q, G, P, p0, a, m, j, new_following, j, fma_dot)
        if new_following_pred_a < -Q[j, BRAKE]:
            return False
        old_preceding, old_following = _neighbours(F, G, a, b, j, I[j, LANE])
        self_pred_a = _idm(F, I, Q, G, P, p0, a, m, j, j, new_preceding, fma_dot)
        self_a = _idm(F, I, Q, G, P, p0, a, m, j, j, old_preceding, fma_dot)
        old_following_a = _idm(F, I, Q, G, P, p0, a, m, j, old_following, j, fma_dot)
        old_following_pred_a = _idm(F, I, Q, G, P, p0, a, m, j, old_following, old_preceding, fma_dot)
        jerk = (
            self_pred_a
            - self_a
            + Q[j, POLITE] * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a)
        )
        return not jerk < Q[j, GAIN]

    @jit
    def _change_lane_policy(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        Q: np.ndarray,
        G: np.ndarray,
        P: np.ndarray,
        p0: int,
        a: int,
        b: int,
        j: int,
        n_lanes: int,
        fma_dot: bool,
    ) -> None:
        """``IDMVehicle.change_lane_policy`` of driver ``j``."""
        lane, target = I[j, LANE], I[j, TLANE]
        if lane != target:  # abort if someone else is already changing into the same lane
            sx = G[lane, SX]
            for v in range(a, b):
                if v != j and I[v, LANE] != target and I[v, TLANE] == target:
                    d = (F[v, X] - sx) - (F[j, X] - sx)
                    d_star = _gap(F, Q, j, j, v, fma_dot)
                    if 0 < d < d_star:
                        I[j, TLANE] = lane
                        break
            return
        if not Q[j, DELAY] < F[j, TIMER]:  # utils.do_every
            return
        F[j, TIMER] = 0.0
        for candidate in (lane - 1, lane + 1):
            if candidate < 0 or candidate >= n_lanes:
                continue
            if not _reachable(F, G, j, candidate):
                continue
            if abs(F[j, V]) < 1:
                continue
            if _mobil(F, I, Q, G, P, p0, a, b, j, candidate, fma_dot):
                I[j, TLANE] = candidate

    @jit
    def _decide(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        Q: np.ndarray,
        G: np.ndarray,
        P: np.ndarray,
        starts: np.ndarray,
        poff: np.ndarray,
        fma_dot: bool,
        u1: np.ndarray,
    ) -> None:
        """``Road.act`` of all envs: lane decisions, accelerations (after ``clip_actions``), steering inputs ``u1``."""
        n_lanes = G.shape[0]
        for n in range(F.shape[0]):
            F[n, COS], F[n, SIN] = math.cos(F[n, H]), math.sin(F[n, H])
        for k in range(starts.shape[0] - 1):
            a, b = starts[k], starts[k + 1]
            m, p0 = b - a, poff[k]
            for j in range(a, b):
                if I[j, KIND] == KIND_IDM and I[j, CRASHED] == 0 and Q[j, LANECHANGE] != 0:
                    _change_lane_policy(F, I, Q, G, P, p0, a, b, j, n_lanes, fma_dot)
            for j in range(a, b):
                speed = F[j, V]
                nz = _not_zero(speed)
                target = I[j, TLANE]
                u1[j] = _clip(-Q[j, KPL] * (F[j, Y] - G[target, SY]) / nz, -1.0, 1.0)
                F[j, HL] = Q[j, LENGTH] / 2 / nz
                if I[j, CRASHED] != 0:
                    acceleration = -1.0 * speed  # clip_actions
                elif I[j, KIND] == KIND_MDP:
                    acceleration = Q[j, KPA] * (F[j, VT] - speed)
                else:
                    front, _ = _neighbours(F, G, a, b, j, I[j, LANE])
                    acceleration = _idm(F, I, Q, G, P, p0, a, m, j, j, front, fma_dot)
                    if I[j, LANE] != target:
                        front, _ = _neighbours(F, G, a, b, j, target)
                        other = _idm(F, I, Q, G, P, p0, a, m, j, j, front, fma_dot)
                        acceleration = other if other < acceleration else acceleration
                    acceleration = _clip(acceleration, -Q[j, ACCMAX], Q[j, ACCMAX])
                if speed > Q[j, MAXV]:
                    limit = 1.0 * (Q[j, MAXV] - speed)
                    acceleration = limit if limit < acceleration else acceleration
                elif speed < Q[j, MINV]:
                    limit = 1.0 * (Q[j, MINV] - speed)
                    acceleration = limit if limit > acceleration else acceleration
                F[j, ACC] = acceleration

    @jit
    def _steer_heading(F: np.ndarray, I: np.ndarray, Q: np.ndarray, G: np.ndarray, arcsin_u1: np.ndarray) -> None:  # noqa: E741
        """``steering_control`` from ``arcsin(lateral speed command / v)`` to the slip-angle input (in place)."""
        pi, two_pi, quarter = math.pi, 2 * math.pi, np.pi / 4
        for j in range(F.shape[0]):
            heading_command = _clip(arcsin_u1[j], -quarter, quarter)
            heading_ref = G[I[j, TLANE], LHEAD] + heading_command
            heading_rate = Q[j, KPH] * (((heading_ref - F[j, H]) + pi) % two_pi - pi)
            arcsin_u1[j] = _clip(F[j, HL] * heading_rate, -1.0, 1.0)

    @jit
    def _surely_apart(F: np.ndarray, Q: np.ndarray, i: int, j: int, dt: float) -> bool:
        """Whether highway-env's collision test of ``(i, j)`` surely finds neither intersection nor a future one.

        As ``fast_sim._collision_candidates`` / ``fast_sim._surely_apart``: the stock spherical
        pre-check bound, then a closed-form separating-axis test of the two rectangles extended
        by their relative displacement, each with a margin far above rounding.
        """
        dx, dy = F[j, X] - F[i, X], F[j, Y] - F[i, Y]
        reach = F[i, V] * dt
        reach = 0.0 if 0.0 > reach else reach
        radius = ((Q[i, DIAG] + Q[j, DIAG]) / 2 + reach) * (1 + 1e-9) + 1e-6
        if abs(dx) > radius or abs(dy) > radius:
            return True  # the stock pre-check rejects the pair
        ca, sa = F[i, COS], F[i, SIN]
        cb, sb = F[j, COS], F[j, SIN]
        la, wa, lb, wb = Q[i, LENGTH] / 2, Q[i, WIDTH] / 2, Q[j, LENGTH] / 2, Q[j, WIDTH] / 2
        ddx = F[i, V] * ca * dt - F[j, V] * cb * dt
        ddy = F[i, V] * sa * dt - F[j, V] * sb * dt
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
            if center - rb - high_a > _SAT_MARGIN or low_a - (center + rb) > _SAT_MARGIN:
                return True
        return False

    @jit
    def _dot(a0: float, a1: float, b0: float, b1: float, fma_dot: bool) -> float:
        return _dot_fma(a0, a1, b0, b1) if fma_dot else _dot_plain(a0, a1, b0, b1)

    @jit
    def _polygon(F: np.ndarray, Q: np.ndarray, n: int, fma_dot: bool) -> np.ndarray:
        """``RoadObject.polygon()``: the 4 corners (rotation ``@`` corners, plus the position) and the first again."""
        c, s = F[n, COS], F[n, SIN]
        hl, hw = Q[n, LENGTH] / 2, Q[n, WIDTH] / 2
        out = np.empty((5, 2))
        corners = ((-hl, -hw), (-hl, hw), (hl, hw), (hl, -hw))
        for k in range(4):
            px, py = corners[k]
            out[k, 0] = _dot(c, -s, px, py, fma_dot) + F[n, X]
            out[k, 1] = _dot(s, c, px, py, fma_dot) + F[n, Y]
        out[4] = out[0]
        return out

    @jit
    def _project(polygon: np.ndarray, ax: float, ay: float, fma_dot: bool) -> tuple[float, float]:
        low = high = _dot(polygon[0, 0], polygon[0, 1], ax, ay, fma_dot)
        for k in range(1, 5):
            p = _dot(polygon[k, 0], polygon[k, 1], ax, ay, fma_dot)
            if p < low:
                low = p
            if p > high:
                high = p
        return low, high

    @jit
    def _interval_distance(min_a: float, max_a: float, min_b: float, max_b: float) -> float:
        return min_b - max_a if min_a < min_b else min_a - max_b

    @jit
    def _collide_pair(F: np.ndarray, I: np.ndarray, Q: np.ndarray, i: int, j: int, dt: float, fma_dot: bool) -> None:  # noqa: E741
        """``vehicles[i].handle_collisions(vehicles[j], dt)``: the stock ``_is_colliding`` (polygon SAT test)."""
        dx, dy = F[j, X] - F[i, X], F[j, Y] - F[i, Y]
        if math.sqrt(_dot(dx, dy, dx, dy, fma_dot)) > (Q[i, DIAG] + Q[j, DIAG]) / 2 + F[i, V] * dt:
            return
        a, b = _polygon(F, Q, i, fma_dot), _polygon(F, Q, j, fma_dot)
        dax, day = F[i, V] * F[i, COS] * dt, F[i, V] * F[i, SIN] * dt  # velocity * dt
        dbx, dby = F[j, V] * F[j, COS] * dt, F[j, V] * F[j, SIN] * dt
        ddx, ddy = dax - dbx, day - dby
        intersecting = will_intersect = True
        min_distance = np.inf
        tx = ty = 0.0
        done = False
        for which in range(2):
            polygon = a if which == 0 else b
            for k in range(4):
                nx = -polygon[k + 1, 1] + polygon[k, 1]
                ny = polygon[k + 1, 0] - polygon[k, 0]
                norm = math.sqrt(_dot(nx, ny, nx, ny, fma_dot))
                nx, ny = nx / norm, ny / norm
                min_a, max_a = _project(a, nx, ny, fma_dot)
                min_b, max_b = _project(b, nx, ny, fma_dot)
                if _interval_distance(min_a, max_a, min_b, max_b) > 0:
                    intersecting = False
                projection = _dot(nx, ny, ddx, ddy, fma_dot)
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
                    cx = (((a[0, 0] + a[1, 0]) + a[2, 0]) + a[3, 0]) / 4 - (
                        ((b[0, 0] + b[1, 0]) + b[2, 0]) + b[3, 0]
                    ) / 4
                    cy = (((a[0, 1] + a[1, 1]) + a[2, 1]) + a[3, 1]) / 4 - (
                        ((b[0, 1] + b[1, 1]) + b[2, 1]) + b[3, 1]
                    ) / 4
                    if _dot(cx, cy, nx, ny, fma_dot) > 0:
                        tx, ty = nx, ny
                    else:
                        tx, ty = -nx, -ny
            if done:
                break
        if will_intersect:
            tx, ty = min_distance * tx, min_distance * ty
            F[i, IMPX], F[i, IMPY], I[i, HASIMP] = tx / 2, ty / 2, 1
            F[j, IMPX], F[j, IMPY], I[j, HASIMP] = -tx / 2, -ty / 2, 1
        if intersecting:
            I[i, CRASHED] = 1
            I[j, CRASHED] = 1

    @jit
    def _collide_all(F: np.ndarray, I: np.ndarray, Q: np.ndarray, pairs: np.ndarray, dt: float, fma_dot: bool) -> None:  # noqa: E741
        for r in range(pairs.shape[0]):
            _collide_pair(F, I, Q, pairs[r, 0], pairs[r, 1], dt, fma_dot)

    @jit
    def _move(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        Q: np.ndarray,
        G: np.ndarray,
        starts: np.ndarray,
        beta: np.ndarray,
        dt: float,
        pairs: np.ndarray,
    ) -> int:
        """``Road.step`` of all envs up to the collision test; returns the number of candidate pairs."""
        n_lanes = G.shape[0]
        pi, two_pi = math.pi, 2 * math.pi
        for n in range(F.shape[0]):
            if I[n, KIND] == KIND_IDM:
                F[n, TIMER] += dt
            speed, heading, slip = F[n, V], F[n, H], beta[n]
            angle = heading + slip
            vx = speed * math.cos(angle)
            vy = speed * math.sin(angle)
            x = F[n, X] + vx * dt
            y = F[n, Y] + vy * dt
            if I[n, HASIMP] != 0:
                x += F[n, IMPX]
                y += F[n, IMPY]
                I[n, CRASHED] = 1
                I[n, HASIMP] = 0
            heading = heading + speed * math.sin(slip) / (Q[n, LENGTH] / 2) * dt
            F[n, X], F[n, Y], F[n, H] = x, y, heading
            F[n, COS], F[n, SIN] = math.cos(heading), math.sin(heading)  # for the collision filter
            F[n, V] = speed + F[n, ACC] * dt
            best, best_distance = 0, 0.0  # RoadNetwork.get_closest_lane_index (first minimum)
            w, w_heading = 0.0, np.nan
            for lane in range(n_lanes):
                s = x - G[lane, SX]
                beyond = s - G[lane, LLEN]
                beyond = 0.0 if 0.0 > beyond else beyond
                before = 0.0 - s
                before = 0.0 if 0.0 > before else before
                if G[lane, LHEAD] != w_heading:  # the wrapped heading error, once per lane heading
                    w_heading = G[lane, LHEAD]
                    w = ((heading - w_heading) + pi) % two_pi - pi
                distance = abs(y - G[lane, SY]) + beyond + before + 1.0 * abs(w)
                if lane == 0 or distance < best_distance:
                    best, best_distance = lane, distance
            I[n, LANE] = best
        count = 0
        for k in range(starts.shape[0] - 1):
            for i in range(starts[k], starts[k + 1]):
                for j in range(i + 1, starts[k + 1]):
                    if not _surely_apart(F, Q, i, j, dt):
                        pairs[count, 0], pairs[count, 1] = i, j
                        count += 1
        return count

    @jit
    def _observe(
        F: np.ndarray,
        Q: np.ndarray,
        I: np.ndarray,  # noqa: E741
        G: np.ndarray,
        starts: np.ndarray,
        egos: np.ndarray,
        perception: float,
        see_behind: bool,
        ranges: np.ndarray,
        out: np.ndarray,
    ) -> None:
        """``MultiAgentKinematicsObservation.observe``: ``out[k, i]`` is the ``(V, 5)`` of ego ``egos[k, i]``."""
        count = out.shape[2] - 1
        for k in range(egos.shape[0]):
            a, b = starts[k], starts[k + 1]
            m = b - a
            keys = np.empty(m)
            rows = np.empty(m, dtype=np.int64)
            for i in range(egos.shape[1]):
                e = egos[k, i]
                sx = G[I[e, LANE], SX]
                ex, ey = F[e, X], F[e, Y]
                long_e = ex - sx
                found = 0
                for v in range(a, b):  # neighbour_rows: near, not the ego, not far behind
                    dx, dy = F[v, X] - ex, F[v, Y] - ey
                    if v == e or not math.sqrt(dx * dx + dy * dy) < perception:
                        continue
                    longitudinal = (F[v, X] - sx) - long_e
                    if not see_behind and not -2 * Q[e, LENGTH] < longitudinal:
                        continue
                    keys[found], rows[found] = abs(longitudinal), v
                    found += 1
                order = np.argsort(keys[:found], kind="mergesort")  # stable, as np.argsort(kind="stable")
                taken = min(found, count)
                obs = out[k, i]
                obs[:] = 0.0
                ce, se = math.cos(F[e, H]), math.sin(F[e, H])
                evx, evy = F[e, V] * ce, F[e, V] * se
                obs[0, 0], obs[0, 1], obs[0, 2], obs[0, 3], obs[0, 4] = 1.0, ex, ey, evx, evy
                for r in range(taken):
                    v = rows[order[r]]
                    vx, vy = F[v, V] * math.cos(F[v, H]), F[v, V] * math.sin(F[v, H])
                    obs[r + 1, 0] = 1.0
                    obs[r + 1, 1], obs[r + 1, 2] = F[v, X] - ex, F[v, Y] - ey
                    obs[r + 1, 3], obs[r + 1, 4] = vx - evx, vy - evy
                for r in range(taken + 1):
                    for c in range(4):
                        low, high = ranges[c, 0], ranges[c, 1]
                        obs[r, c + 1] = _clip(-1.0 + (obs[r, c + 1] - low) * 2.0 / (high - low), -1.0, 1.0)

    @jit
    def _on_road(F: np.ndarray, I: np.ndarray, G: np.ndarray, n: int) -> bool:  # noqa: E741
        """``vehicle.on_road``: ``lane.on_lane(position)`` of its current lane (margin 0)."""
        lane = I[n, LANE]
        s = F[n, X] - G[lane, SX]
        return abs(F[n, Y] - G[lane, SY]) <= G[lane, LWIDTH] / 2 and -G[lane, VLEN] <= s < G[lane, LLEN] + G[lane, VLEN]

    @jit
    def _rewards(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        G: np.ndarray,
        egos: np.ndarray,
        weights: np.ndarray,
        speed_range: np.ndarray,
        normalize: bool,
        offroad_terminal: bool,
        ending: int,
        rewards: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        """``MultiAgentHighwayEnv.vehicle_reward`` of every ego and ``_is_terminated`` of every env.

        :param weights: ``collision_reward, right_lane_reward, high_speed_reward, on_road_reward``
        :param ending: the first ``ending`` agents' crashes (or leaving the road) end an episode
            (all N for ``termination="any"``, 1 for ``"first"``)
        """
        n_lanes = G.shape[0]
        lanes = n_lanes - 1 if n_lanes - 1 > 1 else 1
        for k in range(egos.shape[0]):
            done = False
            for i in range(egos.shape[1]):
                e = egos[k, i]
                forward_speed = F[e, V] * math.cos(F[e, H])
                scaled = 0 + (forward_speed - speed_range[0]) * 1 / (speed_range[1] - speed_range[0])
                on_road = 1.0 if _on_road(F, I, G, e) else 0.0
                reward = 0.0 + weights[0] * (1.0 if I[e, CRASHED] != 0 else 0.0)
                reward = reward + weights[1] * (I[e, TLANE] / lanes)
                reward = reward + weights[2] * _clip(scaled, 0.0, 1.0)
                reward = reward + weights[3] * on_road
                if normalize:
                    best = weights[2] + weights[1]
                    reward = 0 + (reward - weights[0]) * 1 / (best - weights[0])
                rewards[k, i] = reward * on_road
                if i < ending:
                    done = done or I[e, CRASHED] != 0 or (offroad_terminal and on_road == 0.0)
            terminated[k] = done

    @jit
    def _masks(
        F: np.ndarray,
        I: np.ndarray,  # noqa: E741
        G: np.ndarray,
        egos: np.ndarray,
        speed_index: np.ndarray,
        n_speeds: int,
        lateral: bool,
        longitudinal: bool,
        out: np.ndarray,
    ) -> None:
        """``DiscreteMetaAction.get_available_actions`` of every ego as ``(K, N, 5)`` booleans."""
        n_lanes = G.shape[0]
        for k in range(egos.shape[0]):
            for i in range(egos.shape[1]):
                e = egos[k, i]
                mask = out[k, i]
                mask[:] = False
                mask[1] = True
                lane = I[e, LANE]
                if lateral and lane > 0 and _reachable(F, G, e, lane - 1):
                    mask[0] = True
                if lateral and lane < n_lanes - 1 and _reachable(F, G, e, lane + 1):
                    mask[2] = True
                if longitudinal and speed_index[k, i] < n_speeds - 1:
                    mask[3] = True
                if longitudinal and speed_index[k, i] > 0:
                    mask[4] = True


# --- primitive checks ----------------------------------------------------------------------------
_CHECKED: dict[str, str] = {}


def _samples() -> np.ndarray:
    rng = np.random.default_rng(12345)
    return np.concatenate(
        [rng.normal(0.0, 1e-3, 500), rng.normal(0.0, 0.05, 1000), rng.uniform(-4.0, 4.0, 1500), [0.0, -0.0, 1.0, 0.5]]
    )


def compiled_primitives() -> dict[str, str]:
    """How the compiled core reproduces each NumPy primitive on this machine (checked once, on first use).

    ``sin``, ``cos``, ``sqrt``: ``"numba"`` where Numba's libm results equal NumPy's on a few
    thousand values, else ``"differs"`` (the core is then unavailable). ``dot`` (2-vectors):
    ``"fma"`` or ``"plain"``, whichever equals ``np.dot``, else ``"differs"``. ``square``:
    ``fast_sim.PRIMITIVES["square"]`` (``x * x`` equals ``np.power(x, 2)``). ``tan``, ``arctan``,
    ``arcsin``, ``power``: always ``"numpy"`` (array calls between the compiled phases).
    """
    if _CHECKED or numba is None:
        return dict(_CHECKED)
    x = _samples()
    libm = _libm(x)
    for row, (name, reference) in enumerate((("sin", np.sin(x)), ("cos", np.cos(x)), ("sqrt", np.sqrt(np.abs(x))))):
        _CHECKED[name] = "numba" if np.array_equal(libm[row], reference) else "differs"
    rng = np.random.default_rng(7)
    rows = rng.normal(0.0, 10.0, (1500, 4)) * [1, 1, 1, 0.05]
    expected = [float(np.dot(r[:2], r[2:])) for r in rows]
    _CHECKED["dot"] = "differs"
    for name, fn in (("fma", _dot_fma), ("plain", _dot_plain)):
        if all(fn(*r) == e for r, e in zip(rows.tolist(), expected)):
            _CHECKED["dot"] = name
            break
    _CHECKED["square"] = "python" if PRIMITIVES.get("square") == "python" else "differs"
    _CHECKED["collision"] = "numba" if _collisions_agree(_CHECKED["dot"] == "fma") else "highway-env"
    for name in ("tan", "arctan", "arcsin", "power"):
        _CHECKED[name] = "numpy"
    return dict(_CHECKED)


def _collision_scenes(count: int, seed: int) -> list[tuple[Any, Any]]:
    """Pairs of highway-env vehicles close enough for the polygon test (touching, overlapping or near)."""
    from highway_env.road.road import RoadNetwork

    rng = np.random.default_rng(seed)
    road = Road(RoadNetwork.straight_road_network(6, length=500.0))
    scenes = []
    for _ in range(count):
        a = IDMVehicle(road, [100.0 + rng.uniform(-1, 1), 4.0 + rng.uniform(-1, 1)], float(rng.normal(0, 0.2)),
                       float(rng.uniform(0, 40)))  # fmt: skip
        offset = rng.uniform([-8, -4], [8, 4])
        b = IDMVehicle(road, a.position + offset, float(rng.normal(0, 0.2)), float(rng.uniform(0, 40)))
        scenes.append((a, b))
    return scenes


def compiled_collision_matches(a: Any, b: Any, dt: float, fma_dot: bool) -> bool:
    """Whether :func:`_collide_pair` gives exactly what ``a.handle_collisions(b, dt)`` gives (impacts, crashes)."""
    F, I, Q = pack_vehicles([a, b])  # noqa: E741
    F[:, COS], F[:, SIN] = np.cos(F[:, H]), np.sin(F[:, H])
    _collide_pair(F, I, Q, 0, 1, dt, fma_dot)
    a.handle_collisions(b, dt)
    for n, v in enumerate((a, b)):
        impact = None if not I[n, HASIMP] else [F[n, IMPX], F[n, IMPY]]
        stock = None if v.impact is None else v.impact.tolist()
        if impact != stock or bool(I[n, CRASHED]) != v.crashed:
            return False
    return True


def _collisions_agree(fma_dot: bool) -> bool:
    """The compiled collision test against highway-env's on 200 close pairs (checked once per process)."""
    return all(compiled_collision_matches(a, b, 1 / 15, fma_dot) for a, b in _collision_scenes(200, 2024))


def compiled_available() -> tuple[bool, str]:
    """``(True, "")`` where the compiled core is exact on this machine, else ``(False, reason)``."""
    if numba is None:
        return False, f"numba is not importable ({NUMBA_IMPORT_ERROR})"
    bad = sorted(name for name, how in compiled_primitives().items() if how == "differs")  # "collision" falls back
    if bad:
        return False, f"compiled primitives differ from NumPy here: {bad}"
    return True, ""


# --- the road ------------------------------------------------------------------------------------
class CompiledRoad(Road):
    """A highway-env :class:`Road` whose vehicles are simulated by the compiled core.

    Same constructor as :class:`Road`. :meth:`pack` copies the vehicles' state into arrays (after
    placement); :meth:`simulate` runs policy-step substeps on the arrays and writes the state back
    into the vehicle objects (:meth:`sync`), so ``road.vehicles``, observations, rewards and
    rendering see the current vehicles. ``act`` / ``step`` (highway-env's per-substep API) run
    highway-env's own code on the objects and repack.
    """

    fresh = False
    """Whether the arrays hold the objects' current state (after :meth:`pack` / :meth:`simulate`, until the env
    hands the objects out again at the end of a step); the array-based observation, rewards and masks are
    used only then, highway-env's code on the objects otherwise."""

    compiled = True
    """Marks the road for :class:`~sb3_mqlc.envs.observation.MultiAgentKinematicsObservation` (no import cycle)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        ok, reason = compiled_available()
        if not ok:
            raise RuntimeError(f"the compiled simulation is unavailable: {reason}")
        self.lane_list, self.G = _lane_table(self)
        self.lane_indices = [index for index, _ in self.lane_list]
        _fast_lane_lookups(self.network, self.lane_list)
        self.fma_dot = compiled_primitives()["dot"] == "fma"
        self.packed: list[Any] = []

    # arrays <-> objects -----------------------------------------------------------------------
    def pack(self, controlled: list[Any] | None = None) -> None:
        """Copy every vehicle's state and parameters into the arrays (call after placing vehicles).

        :param controlled: the agents' vehicles, in agent order (default: the ``MDPVehicle`` s in road order)
        """
        if self.objects:
            raise ValueError(f"the compiled simulation supports no road objects, got {len(self.objects)}")
        self.packed = list(self.vehicles)
        self.F, self.I, self.Q = pack_vehicles(self.packed)
        m = len(self.packed)
        self.starts = np.array([0, m], dtype=np.int64)
        self.scratch = Scratch(self.Q, self.starts)
        if controlled is None:
            controlled = [v for n, v in enumerate(self.packed) if self.I[n, KIND] == KIND_MDP]
        self.controlled = list(controlled)
        rows = {id(v): n for n, v in enumerate(self.packed)}
        self.egos = np.array([[rows[id(v)] for v in self.controlled]], dtype=np.int64).reshape(1, -1)
        self.fresh = True

    def refresh(self) -> None:
        """Read the vehicles' dynamic state back from the objects (they may have been edited since the last step).

        Positions, headings, speeds, target speeds, timers, lanes, target lanes, crash flags and
        pending impacts; the driver parameters are read at :meth:`pack` (reset).
        """
        if self.packed != self.vehicles:
            return self.pack(self.controlled)
        vs, F, I = self.packed, self.F, self.I  # noqa: E741
        F[:, X : Y + 1] = [v.position for v in vs]
        F[:, H], F[:, V], F[:, VT] = [v.heading for v in vs], [v.speed for v in vs], [v.target_speed for v in vs]
        F[:, TIMER] = [getattr(v, "timer", 0.0) for v in vs]
        I[:, LANE], I[:, TLANE] = [v.lane_index[2] for v in vs], [v.target_lane_index[2] for v in vs]
        I[:, CRASHED] = [v.crashed for v in vs]
        I[:, HASIMP] = [v.impact is not None for v in vs]
        F[:, IMPX : IMPY + 1] = [(0.0, 0.0) if v.impact is None else v.impact for v in vs]
        self.fresh = True

    def pull_targets(self) -> None:
        """Read the controlled vehicles' target speed and lane back from the objects (after meta-actions)."""
        F, I = self.F, self.I  # noqa: E741
        for n, v in zip(self.egos[0].tolist(), self.controlled):
            F[n, VT] = v.target_speed
            I[n, TLANE] = v.target_lane_index[2]

    def meta_actions(self, names: list[str]) -> None:
        """``MDPVehicle.act(name)`` of every controlled vehicle (``"FASTER"``, ``"LANE_LEFT"``, ...), on the arrays."""
        apply_meta_actions(self.F, self.I, self.G, self.egos[0].tolist(), self.controlled, names)

    # observation, rewards, masks ------------------------------------------------------------------
    def observe(self, layout: Any, perception_distance: float, see_behind: bool) -> np.ndarray:
        """``(1, N, V, 5)`` float32 kinematic observation of every agent (:func:`observe_agents`)."""
        return observe_agents(self.F, self.Q, self.I, self.G, self.starts, self.egos, layout, perception_distance,
                              see_behind)  # fmt: skip

    def rewards(self, config: dict) -> tuple[np.ndarray, np.ndarray]:
        """``(1, N)`` agent rewards and ``(1,)`` terminations (:func:`agent_rewards`)."""
        return agent_rewards(self.F, self.I, self.G, self.egos, config)

    def masks(self, lateral: bool = True, longitudinal: bool = True) -> np.ndarray:
        """``(1, N, 5)`` bool: the meta-actions available to every agent (:func:`action_masks`)."""
        return action_masks(self.F, self.I, self.G, self.egos, [self.controlled], lateral, longitudinal)

    def sync(self) -> None:
        """Write the arrays back into the vehicle objects (positions, headings, speeds, lanes, flags)."""
        sync_vehicles(self.packed, self.F, self.I, self.lane_list)

    # simulation -------------------------------------------------------------------------------
    def simulate(self, frames: int, dt: float, after_frame: Callable[[int], None] | None = None) -> None:
        """Run ``frames`` substeps of ``dt`` (``Road.act`` + ``Road.step`` each), then :meth:`sync`.

        :param after_frame: called with the frame index after each substep, with the objects synced
        """
        if not self.fresh:
            self.refresh()
        for frame in range(frames):
            substep(self.F, self.I, self.Q, self.G, self.starts, self.scratch, dt, self.fma_dot, self._collide)
            if self.record_history or after_frame is not None:
                self.sync()
                if self.record_history:
                    for v in self.packed:
                        v.history.appendleft(v.create_from(v))
                if after_frame is not None:
                    after_frame(frame)
        self.sync()
        self.fresh = True

    def _collide(self, pairs: np.ndarray, dt: float) -> None:
        """highway-env's ``handle_collisions`` for the pairs the compiled filter kept, in stock order."""
        collide(self.packed, self.F, self.I, self.Q, pairs, dt, self.fma_dot)

    def act(self) -> None:
        super().act()
        self.fresh = False

    def step(self, dt: float) -> None:
        super().step(dt)
        self.fresh = False


class Scratch:
    """Work arrays of :func:`substep` for a batch of vehicles (``starts``: the first row of each env)."""

    def __init__(self, Q: np.ndarray, starts: np.ndarray) -> None:
        sizes = np.diff(starts)
        self.poff = np.concatenate([[0], np.cumsum(sizes * sizes)[:-1]]).astype(np.int64)
        """Offset of each env's (ego, driver) pairs in the pair arrays."""
        drivers = np.concatenate([np.tile(np.arange(a, b), b - a) for a, b in zip(starts[:-1], starts[1:])])
        self.pair_delta = np.ascontiguousarray(Q[drivers.astype(np.int64), DELTA])
        self.pair_base = np.zeros(len(drivers))
        self.power = np.zeros(len(drivers))
        self.buf = np.zeros(Q.shape[0])
        self.pairs = np.zeros((max(int((sizes * (sizes - 1) // 2).sum()), 1), 2), dtype=np.int64)


def substep(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    Q: np.ndarray,
    G: np.ndarray,
    starts: np.ndarray,
    scratch: Scratch,
    dt: float,
    fma_dot: bool,
    collide: Callable[[np.ndarray, float], None],
) -> None:
    """One ``Road.act`` + ``Road.step`` of every vehicle in the arrays (all envs of a batch).

    :param collide: runs highway-env's collision test on the candidate pairs (rows ``i < j``)
    """
    s = scratch
    buf = s.buf
    _bases(F, I, G, starts, s.pair_base)
    np.power(s.pair_base, s.pair_delta, out=s.power)  # IDM's free-road term of every (ego, driver) pair
    _decide(F, I, Q, G, s.power, starts, s.poff, fma_dot, buf)
    # ControlledVehicle.steering_control: its NumPy calls on all vehicles, compiled in between
    np.arcsin(buf, out=buf)
    _steer_heading(F, I, Q, G, buf)
    np.arcsin(buf, out=buf)
    np.tan(buf, out=buf)
    _scale(buf, 2.0)
    np.arctan(buf, out=buf)
    _steer_final(F, I, Q, buf)  # the clips, and Vehicle.clip_actions
    np.tan(buf, out=buf)  # Vehicle.step's slip angle
    _scale(buf, 1 / 2)
    np.arctan(buf, out=buf)
    count = _move(F, I, Q, G, starts, buf, dt, s.pairs)
    if count:
        collide(s.pairs[:count], dt)


def observe_agents(
    F: np.ndarray,
    Q: np.ndarray,
    I: np.ndarray,  # noqa: E741
    G: np.ndarray,
    starts: np.ndarray,
    egos: np.ndarray,
    layout: Any,
    perception_distance: float,
    see_behind: bool,
) -> np.ndarray:
    """``(K, N, V, 5)`` float32 ``MultiAgentKinematicsObservation`` of the agents at rows ``egos`` ``(K, N)``."""
    ranges = layout.ranges()
    table = np.array([ranges[name] for name in ("x", "y", "vx", "vy")], dtype=np.float64)
    out = np.empty((*egos.shape, layout.vehicles_count, 5))
    _observe(F, Q, I, G, starts, egos, float(perception_distance), bool(see_behind), table, out)
    return out.astype(np.float32)


def agent_rewards(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    G: np.ndarray,
    egos: np.ndarray,
    config: dict,
) -> tuple[np.ndarray, np.ndarray]:
    """``(K, N)`` rewards (``MultiAgentHighwayEnv.vehicle_reward``) and ``(K,)`` terminations of the envs
    (``config["termination"]``: any agent's crash, or only the first agent's)."""
    names = ("collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward")
    weights = np.array([float(config.get(name, 0)) for name in names])
    speed_range = np.array(config["reward_speed_range"], dtype=np.float64)
    rewards = np.empty(egos.shape)
    terminated = np.empty(egos.shape[0], dtype=np.bool_)
    normalize, offroad = bool(config["normalize_reward"]), bool(config["offroad_terminal"])
    ending = egos.shape[1] if config.get("termination", "any") == "any" else 1  # MultiAgentHighwayEnv._is_terminated
    _rewards(F, I, G, egos, weights, speed_range, normalize, offroad, ending, rewards, terminated)
    return rewards, terminated


def action_masks(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    G: np.ndarray,
    egos: np.ndarray,
    controlled: list[list[Any]],
    lateral: bool,
    longitudinal: bool,
) -> np.ndarray:
    """``(K, N, 5)`` bool ``get_available_actions`` of the agents (``controlled[k][i]`` is at ``egos[k, i]``)."""
    speed_index = np.array([[v.speed_index for v in vs] for vs in controlled], dtype=np.int64)
    sizes = {v.target_speeds.size for vs in controlled for v in vs}
    if len(sizes) != 1:
        raise ValueError(f"the agents' target_speeds must have one size, got sizes {sorted(sizes)}")
    out = np.empty((*egos.shape, 5), dtype=np.bool_)
    _masks(F, I, G, egos, speed_index, sizes.pop(), lateral, longitudinal, out)
    return out


def apply_meta_actions(
    F: np.ndarray,
    I: np.ndarray,  # noqa: E741
    G: np.ndarray,
    rows: list[int],
    vehicles: list[Any],
    names: list[str],
) -> None:
    """``MDPVehicle.act(name)`` of the vehicles at ``rows``: only their target speed / lane change.

    The steering and acceleration that highway-env also computes there are overwritten by the
    substep's ``Road.act``. The objects' ``speed_index`` and ``target_speed`` are updated too.
    """
    n_lanes = G.shape[0]
    for n, v, name in zip(rows, vehicles, names):
        if name in ("FASTER", "SLOWER"):
            index = int(v.speed_to_index(F[n, V])) + (1 if name == "FASTER" else -1)
            v.speed_index = int(np.clip(index, 0, v.target_speeds.size - 1))
            v.target_speed = v.index_to_speed(v.speed_index)
            F[n, VT] = v.target_speed
        elif name in ("LANE_LEFT", "LANE_RIGHT"):
            lane = min(max(int(I[n, TLANE]) + (1 if name == "LANE_RIGHT" else -1), 0), n_lanes - 1)
            if _reachable(F, G, n, lane):
                I[n, TLANE] = lane
        elif name != "IDLE":
            raise ValueError(f"unknown meta-action {name!r}; expected one of DiscreteMetaAction.ACTIONS_ALL")


def collide(vehicles: list[Any], F: np.ndarray, I: np.ndarray, Q: np.ndarray, pairs: np.ndarray, dt: float,  # noqa: E741
            fma_dot: bool) -> None:  # fmt: skip
    """The collision test of the candidate ``pairs``: compiled where it matched highway-env's on this machine."""
    if _CHECKED.get("collision") == "numba":
        _collide_all(F, I, Q, pairs, dt, fma_dot)
    else:
        collide_pairs(vehicles, F, I, pairs, dt)


def collide_pairs(vehicles: list[Any], F: np.ndarray, I: np.ndarray, pairs: np.ndarray, dt: float) -> None:  # noqa: E741
    """Run highway-env's own ``handle_collisions`` on ``pairs`` (rows ``i < j``, stock order)."""
    involved = sorted(set(pairs.ravel().tolist()))
    for n in involved:
        v = vehicles[n]
        v.position[0], v.position[1] = F[n, X], F[n, Y]
        v.heading, v.speed = float(F[n, H]), float(F[n, V])
        v.crashed = bool(I[n, CRASHED])
        v.impact = None
    for i, j in pairs.tolist():
        vehicles[i].handle_collisions(vehicles[j], dt)
    for n in involved:
        v = vehicles[n]
        I[n, CRASHED] = int(v.crashed)
        if v.impact is not None:
            I[n, HASIMP] = 1
            F[n, IMPX], F[n, IMPY] = float(v.impact[0]), float(v.impact[1])


def _lane_table(road: Road) -> tuple[list[tuple[Any, Any]], np.ndarray]:
    """The lanes of ``road`` in ``get_closest_lane_index`` order and their geometry table ``G``."""
    graph = road.network.graph
    segments = [(a, b) for a, to in graph.items() for b in to]
    if len(segments) != 1:
        raise ValueError(f"the compiled simulation needs a road of one segment, got segments {segments}")
    a, b = segments[0]
    lane_list = [((a, b, i), lane) for i, lane in enumerate(graph[a][b])]
    for index, lane in lane_list:
        if not _supported_lane(lane):
            raise ValueError(f"the compiled simulation needs straight lanes along +x, lane {index} is {lane!r}")
    G = np.zeros((len(lane_list), N_LANE))
    for i, (_, lane) in enumerate(lane_list):
        limit = np.nan if lane.speed_limit is None else float(lane.speed_limit)
        G[i] = (lane.start[0], lane.start[1], lane.length, lane.width, lane.forbidden, limit, lane.heading,
                lane.VEHICLE_LENGTH)  # fmt: skip
    return lane_list, G


def _fast_lane_lookups(network: Any, lane_list: list[tuple[Any, Any]]) -> None:
    """Give this road's lanes and network scalar ``local_coordinates`` / ``get_closest_lane_index``.

    highway-env's placement at reset calls them O(vehicles^2) times with NumPy on 2-vectors. For a
    straight +x lane, ``np.dot(position - start, direction)`` is ``dx * 1 + dy * 0`` whatever
    the rounding mode of the dot product (both products are exact), i.e. ``dx + dy * 0.0``,
    signed zeros included; the closest lane is the first minimum of the same distances, summed
    in the same order (as in :mod:`sb3_mqlc.envs.fast_sim`). Only the lanes of a
    :class:`CompiledRoad` are changed (a new network per reset).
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


def pack_vehicles(vehicles: list[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, I, Q)``: float state, int state and parameters of ``vehicles`` (see the column names)."""
    m = len(vehicles)
    F, I, Q = np.zeros((m, N_FLOAT)), np.zeros((m, N_INT), dtype=np.int64), np.zeros((m, N_PARAM))  # noqa: E741
    for n, v in enumerate(vehicles):
        cls = type(v)
        if cls in _IDM_CLASSES:
            kind = KIND_IDM
        elif cls in _MDP_CLASSES:
            kind = KIND_MDP
        else:
            names = [c.__name__ for c in _IDM_CLASSES]
            raise ValueError(
                f"the compiled simulation supports MDPVehicle and the IDM drivers {names}, "
                f"got vehicle {n} of class {cls.__name__}; use simulation='reference'"
            )
        if getattr(v, "route", None):
            raise ValueError(f"the compiled simulation supports no planned routes, vehicle {n} has {v.route!r}")
        impact = v.impact
        F[n, X], F[n, Y] = v.position
        F[n, H], F[n, V], F[n, VT] = v.heading, v.speed, v.target_speed
        F[n, TIMER] = getattr(v, "timer", 0.0) if kind == KIND_IDM else 0.0
        F[n, STEER], F[n, ACC] = v.action["steering"], v.action["acceleration"]
        if impact is not None:
            F[n, IMPX], F[n, IMPY] = impact
        I[n] = (v.lane_index[2], v.target_lane_index[2], v.crashed, impact is not None, kind)
        idm = kind == KIND_IDM
        Q[n] = (
            v.LENGTH,
            v.WIDTH,
            v.diagonal,
            v.MAX_SPEED,
            v.MIN_SPEED,
            v.MAX_STEERING_ANGLE,
            v.KP_A,
            v.KP_HEADING,
            v.KP_LATERAL,
            v.ACC_MAX if idm else 0.0,
            v.COMFORT_ACC_MAX if idm else 0.0,
            v.COMFORT_ACC_MIN if idm else 0.0,
            v.DISTANCE_WANTED if idm else 0.0,
            v.TIME_WANTED if idm else 0.0,
            v.DELTA if idm else 1.0,
            v.POLITENESS if idm else 0.0,
            v.LANE_CHANGE_MIN_ACC_GAIN if idm else 0.0,
            v.LANE_CHANGE_MAX_BRAKING_IMPOSED if idm else 0.0,
            v.LANE_CHANGE_DELAY if idm else 0.0,
            bool(getattr(v, "enable_lane_change", False)),
        )
    return F, I, Q


def sync_vehicles(vehicles: list[Any], F: np.ndarray, I: np.ndarray, lane_list: list[tuple[Any, Any]]) -> None:  # noqa: E741
    """Write the arrays back into the highway-env vehicle objects."""
    floats, ints = F.tolist(), I.tolist()
    for v, f, i in zip(vehicles, floats, ints):
        position = v.position
        position[0], position[1] = f[X], f[Y]
        v.heading, v.speed = f[H], f[V]
        v.lane_index, v.lane = lane_list[i[LANE]]
        v.target_lane_index = lane_list[i[TLANE]][0]
        v.crashed = bool(i[CRASHED])
        v.impact = np.array([f[IMPX], f[IMPY]]) if i[HASIMP] else None
        v.action = {"steering": f[STEER], "acceleration": f[ACC]}
        if i[KIND] == KIND_IDM:
            v.timer = f[TIMER]


def warn_fallback(reason: str) -> None:
    """Say once per reason that ``simulation="compiled"`` runs the fast path instead."""
    if reason not in _WARNED:
        _WARNED.add(reason)
        warnings.warn(f"simulation='compiled' falls back to 'fast': {reason}", RuntimeWarning, stacklevel=3)


_WARNED: set[str] = set()
