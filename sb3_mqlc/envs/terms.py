"""Every env term, once, from the arrays: observation, agent rewards, termination, action masks, infos.

The single env (:class:`~sb3_mqlc.envs.multi_agent_highway.MultiAgentHighwayEnv`, compiled or
reference simulation) and the batched env (:class:`~sb3_mqlc.envs.batched.BatchedHighwayVecEnv`)
both read their terms here, from a :class:`State` of K envs: the same numbers by construction.
Each term is the highway-env computation it names (checked against highway-env's own code, its
pandas ``KinematicObservation``, ``HighwayEnv._reward`` and ``get_available_actions``, for both
simulations in ``tests/envs/test_multi_agent_highway.py``); ``cos`` / ``sin`` of the headings are
NumPy's (``Vehicle.direction``).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from sb3_mqlc.envs.compiled.lane import is_reachable_from, on_lane
from sb3_mqlc.envs.compiled.layout import scene
from sb3_mqlc.envs.compiled.utils import clip, jit

TERMINATIONS = ("any", "first")
"""``config["termination"]``: any AV's crash ends the episode, or only the first AV's (the authors' code)."""


class State(NamedTuple):
    """The vehicles and lanes of K envs (the :mod:`~sb3_mqlc.envs.compiled.layout` of the compiled
    core), where each env starts (``starts``) and which vehicles are the agents: ``agents[k, i]`` is
    agent ``i`` of env ``k``."""

    vehicles: np.ndarray
    lanes: np.ndarray
    starts: np.ndarray
    agents: np.ndarray

    def velocities(self) -> np.ndarray:
        """``(M, 2)`` velocities ``speed * [np.cos(heading), np.sin(heading)]`` (``Vehicle.velocity``)."""
        heading, speed = self.vehicles["heading"], self.vehicles["speed"]
        out = np.empty((heading.shape[0], 2))
        np.multiply(speed, np.cos(heading), out=out[:, 0])
        np.multiply(speed, np.sin(heading), out=out[:, 1])
        return out

    def kinematics(self) -> tuple[np.ndarray, np.ndarray]:
        """``(M, 2)`` positions and ``(M, 2)`` velocities."""
        return np.stack([self.vehicles["x"], self.vehicles["y"]], axis=1), self.velocities()

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.vehicles, self.lanes, self.starts


# --- observation ------------------------------------------------------------------------------------
@jit
def _observe(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    velocities: np.ndarray,
    agents: np.ndarray,
    perception: float,
    see_behind: bool,
    ranges: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray,
) -> None:
    """``out[k, i]``: the ``(V, 5)`` features of agent ``agents[k, i]``; ``rows[k, i]`` the vehicles observed."""
    s = scene(vehicles, lanes, starts, False)
    v = vehicles
    count = out.shape[2] - 1
    for k in range(agents.shape[0]):
        first, end = s.starts[k], s.starts[k + 1]
        keys = np.empty(end - first)
        found_rows = np.empty(end - first, dtype=np.int64)
        for i in range(agents.shape[1]):
            e = agents[k, i]
            start_x = lanes[v[e].lane].start_x
            ex, ey = v[e].x, v[e].y
            long_e = ex - start_x
            found = 0
            for other in range(first, end):  # Road.close_objects_to: near, not the ego, not far behind
                dx, dy = v[other].x - ex, v[other].y - ey
                if other == e or not math.sqrt(dx * dx + dy * dy) < perception:
                    continue
                longitudinal = (v[other].x - start_x) - long_e
                if not see_behind and not -2 * s.vehicles[e].LENGTH < longitudinal:
                    continue
                keys[found], found_rows[found] = abs(longitudinal), other
                found += 1
            order = np.argsort(keys[:found], kind="mergesort")  # stable, as sorted(...) by distance
            taken = min(found, count)
            obs = out[k, i]
            obs[:] = 0.0
            rows[k, i, :] = -1
            rows[k, i, 0] = e
            evx, evy = velocities[e, 0], velocities[e, 1]
            obs[0, 0], obs[0, 1], obs[0, 2], obs[0, 3], obs[0, 4] = 1.0, ex, ey, evx, evy
            for r in range(taken):
                other = found_rows[order[r]]
                rows[k, i, r + 1] = other
                obs[r + 1, 0] = 1.0
                obs[r + 1, 1], obs[r + 1, 2] = v[other].x - ex, v[other].y - ey
                obs[r + 1, 3], obs[r + 1, 4] = velocities[other, 0] - evx, velocities[other, 1] - evy
            for r in range(taken + 1):  # utils.lmap to [-1, 1], then np.clip
                for c in range(4):
                    low, high = ranges[c, 0], ranges[c, 1]
                    obs[r, c + 1] = clip(-1.0 + (obs[r, c + 1] - low) * 2.0 / (high - low), -1.0, 1.0)


def observation(
    state: State, layout: Any, perception_distance: float, see_behind: bool
) -> tuple[np.ndarray, np.ndarray]:
    """highway-env's ``KinematicObservation`` of every agent (features presence, x, y, vx, vy; the ego
    absolute, the others relative; normalised, clipped; sorted by distance along the ego's lane).

    :return: ``(K, N, V, 5)`` float32 features and ``(K, N, V)`` the vehicles observed (ego first, -1 for none)
    """
    ranges = layout.ranges()
    table = np.array([ranges[name] for name in ("x", "y", "vx", "vy")], dtype=np.float64)
    shape = (*state.agents.shape, layout.vehicles_count)
    out = np.empty((*shape, 5))
    rows = np.empty(shape, dtype=np.int64)
    velocities = state.velocities()
    _observe(*state.arrays(), velocities, state.agents, float(perception_distance), bool(see_behind), table, out, rows)
    return out.astype(np.float32), rows


# --- rewards and termination ------------------------------------------------------------------------
@jit
def _rewards(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    cos: np.ndarray,
    agents: np.ndarray,
    weights: np.ndarray,
    speed_range: np.ndarray,
    normalize: bool,
    out: np.ndarray,
) -> None:
    s = scene(vehicles, lanes, starts, False)
    v = vehicles
    lanes_count = s.lanes.shape[0]
    denominator = lanes_count - 1 if lanes_count - 1 > 1 else 1
    for k in range(agents.shape[0]):
        for i in range(agents.shape[1]):
            e = agents[k, i]
            forward_speed = v[e].speed * cos[e]
            scaled = 0 + (forward_speed - speed_range[0]) * 1 / (speed_range[1] - speed_range[0])  # utils.lmap
            on_road = 1.0 if on_lane(s, v[e].lane, v[e].x, v[e].y, 0.0) else 0.0
            reward = 0.0 + weights[0] * (1.0 if v[e].crashed != 0 else 0.0)
            reward = reward + weights[1] * (v[e].target_lane / denominator)
            reward = reward + weights[2] * clip(scaled, 0.0, 1.0)
            reward = reward + weights[3] * on_road
            if normalize:
                best = weights[2] + weights[1]
                reward = 0 + (reward - weights[0]) * 1 / (best - weights[0])
            out[k, i] = reward * on_road


REWARD_TERMS = ("collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward")


def agent_rewards(state: State, config: dict) -> np.ndarray:
    """``(K, N)`` reward of every agent: highway-env's ``HighwayEnv._rewards`` / ``_reward`` of that vehicle.

    ``collision`` (crashed), ``right_lane`` (target lane / (lanes - 1)), ``high_speed`` (forward
    speed mapped from ``reward_speed_range`` to [0, 1], clipped), ``on_road``; weighted by the config,
    normalised to [0, 1] if ``normalize_reward``, times ``on_road``.
    """
    weights = np.array([float(config.get(name, 0)) for name in REWARD_TERMS])
    speed_range = np.array(config["reward_speed_range"], dtype=np.float64)
    out = np.empty(state.agents.shape)
    cos = np.cos(state.vehicles["heading"])
    _rewards(*state.arrays(), cos, state.agents, weights, speed_range, bool(config["normalize_reward"]), out)
    return out


@jit
def _terminated(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    agents: np.ndarray,
    ending: int,
    offroad_terminal: bool,
    out: np.ndarray,
) -> None:
    s = scene(vehicles, lanes, starts, False)
    v = s.vehicles
    for k in range(agents.shape[0]):
        done = False
        for i in range(ending):
            e = agents[k, i]
            off = not on_lane(s, v[e].lane, v[e].x, v[e].y, 0.0)
            done = done or v[e].crashed != 0 or (offroad_terminal and off)
        out[k] = done


def terminated(state: State, config: dict) -> np.ndarray:
    """``(K,)``: does the episode end? Any agent's crash (``termination="any"``), or only the first
    agent's (``"first"``, the authors' ``_is_terminal``); leaving the road too if ``offroad_terminal``."""
    rule = config.get("termination", "any")
    if rule not in TERMINATIONS:
        raise ValueError(f"termination must be one of {list(TERMINATIONS)}, got {rule!r}")
    ending = state.agents.shape[1] if rule == "any" else 1
    out = np.empty(state.agents.shape[0], dtype=np.bool_)
    _terminated(*state.arrays(), state.agents, ending, bool(config["offroad_terminal"]), out)
    return out


# --- action masks -----------------------------------------------------------------------------------
@jit
def _masks(
    vehicles: np.ndarray,
    lanes: np.ndarray,
    starts: np.ndarray,
    agents: np.ndarray,
    n_speeds: int,
    lateral: bool,
    longitudinal: bool,
    out: np.ndarray,
) -> None:
    s = scene(vehicles, lanes, starts, False)
    v = s.vehicles
    lanes_count = s.lanes.shape[0]
    for k in range(agents.shape[0]):
        for i in range(agents.shape[1]):
            e = agents[k, i]
            mask = out[k, i]
            mask[:] = False
            mask[1] = True
            lane = v[e].lane
            if lateral and lane > 0 and is_reachable(s, lane - 1, e):
                mask[0] = True
            if lateral and lane < lanes_count - 1 and is_reachable(s, lane + 1, e):
                mask[2] = True
            if longitudinal and v[e].speed_index < n_speeds - 1:
                mask[3] = True
            if longitudinal and v[e].speed_index > 0:
                mask[4] = True


@jit
def is_reachable(s: Any, lane: int, e: int) -> bool:
    return is_reachable_from(s, lane, s.vehicles[e].x, s.vehicles[e].y)


def action_masks(state: State, n_speeds: int, lateral: bool = True, longitudinal: bool = True) -> np.ndarray:
    """``(K, N, 5)`` bool: ``DiscreteMetaAction.get_available_actions`` of every agent (IDLE always; a side
    lane if it exists and is reachable; FASTER / SLOWER unless at the last / first of ``n_speeds``)."""
    out = np.empty((*state.agents.shape, 5), dtype=np.bool_)
    _masks(*state.arrays(), state.agents, int(n_speeds), bool(lateral), bool(longitudinal), out)
    return out


def agent_infos(state: State) -> tuple[np.ndarray, np.ndarray]:
    """``(K, N)`` speeds and ``(K, N)`` crash flags of the agents (``info["speeds"]``, ``info["crashed"]``)."""
    return state.vehicles["speed"][state.agents], state.vehicles["crashed"][state.agents] != 0
