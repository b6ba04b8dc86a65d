"""Checks of a ``MultiAgentHighway-v0`` config: types, finiteness, ranges and cross-field rules.

:func:`validate_env_config` is called by ``MultiAgentHighwayEnv.validate_config`` before anything
is built, so a bad value fails at construction with a ``TypeError`` / ``ValueError`` naming the
field, the value and what is allowed, instead of a ``ZeroDivisionError`` or an agent placed off
the road later. The checkers are :mod:`sb3_mqlc.common.validation`'s.

Cross-field rules:

- ``simulation_frequency`` is a multiple of ``policy_frequency`` (whole simulation steps per action);
- ``reward_speed_range`` is ``[low, high]`` with ``low < high``; with ``normalize_reward``,
  ``collision_reward`` is below ``high_speed_reward + right_lane_reward`` (the normalisation range);
- ``initial_lane_id`` is ``None`` or a lane of the road;
- the road holds every vehicle at its initial position (:func:`placement_extent`);
- counts stay below bounds that keep construction and a step fast (``MAX_*``).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from sb3_mqlc.common.validation import check_bool, check_choice, check_float, check_int, check_pair
from sb3_mqlc.intent.weights import validate_intention

SIMULATIONS = ("compiled", "reference")
"""``config["simulation"]``: the compiled core (:mod:`sb3_mqlc.envs.compiled`, bit-identical to
highway-env) or highway-env's own code (docs/performance.md)."""

RETIRED_SIMULATIONS = {"fast": "compiled"}
"""Retired ``simulation`` values and the one that gives their numbers (``"fast"``, the pure-Python
paths, was bit-identical to ``"compiled"``): the commands of older results keep working, with a warning."""


def retire_simulation(config: dict[str, Any]) -> dict[str, Any]:
    """``config`` with a retired ``simulation`` value replaced (a ``FutureWarning`` says so)."""
    name = config.get("simulation")
    if not isinstance(name, str) or name not in RETIRED_SIMULATIONS:
        return config
    new = RETIRED_SIMULATIONS[name]
    warnings.warn(
        f"config['simulation'] = {name!r} is retired; {new!r} gives the same numbers and runs instead",
        FutureWarning,
        stacklevel=3,
    )
    return {**config, "simulation": new}


MAX_CONTROLLED_VEHICLES = 30
MAX_VEHICLES_COUNT = 200
MAX_LANES_COUNT = 20
MAX_OBSERVED_VEHICLES = 50
MAX_SIMULATION_FREQUENCY = 100
MAX_DURATION = 3600.0
MAX_ROAD_LENGTH = 1e6
"""Upper bounds that keep construction and a step fast (the scenarios of the paper use at most 5
AVs, 30 human drivers and 6 lanes; thousands of vehicles or lanes make construction hang)."""

DEFAULT_OTHER_VEHICLES_TYPE = "highway_env.vehicle.behavior.IDMVehicle"
"""highway-env's ``other_vehicles_type``: unused here (the drivers are ``aggressive_ratio``'s mix)."""


def placement_extent(config: dict[str, Any]) -> float:
    """Upper bound [m] of the longitudinal position of the last vehicle placed at reset.

    highway-env's ``Vehicle.create_random`` places each vehicle ``offset * U(0.9, 1.1)`` ahead of
    the furthest one (the first at ``3 * offset``), with ``offset = spacing * (12 + speed) *
    exp(-5 / 40 * lanes)``; the bound takes the largest initial speed and the factor 1.1.
    """
    shrink = math.exp(-5 / 40 * config["lanes_count"])
    speed = float(config["initial_speed_range"][1])
    ego = float(config["ego_spacing"]) * (12 + speed) * shrink
    human = (12 + speed) * shrink / float(config["vehicles_density"])
    return 3 * ego + 1.1 * (config["controlled_vehicles"] * ego + config["vehicles_count"] * human)


def check_joint_action(action: Any, n_agents: int, n_actions: int) -> tuple[int, ...]:
    """``action`` as N integers in ``[0, n_actions)``; ``ValueError`` naming the action otherwise.

    :param action: one integer per controlled vehicle (a NumPy array, a list or a tuple)
    :param n_agents: N
    :param n_actions: actions per agent
    """
    try:
        arr = np.asarray(action)
    except ValueError:  # ragged nesting
        arr = np.empty(0)
    if arr.shape != (n_agents,) or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(
            f"action must be {n_agents} integers in [0, {n_actions}) (MultiDiscrete([{n_actions}]*{n_agents})), "
            f"got {action!r}"
        )
    if arr.min() < 0 or arr.max() >= n_actions:
        raise ValueError(f"action values must lie in [0, {n_actions}), got {arr.tolist()}")
    return tuple(int(a) for a in arr)


def validate_env_config(config: dict[str, Any], defaults: dict[str, Any]) -> None:
    """Raise ``TypeError`` / ``ValueError`` naming the first bad field of ``config``.

    :param config: the user's overrides (scenario values included)
    :param defaults: the env's ``default_config()``, which fixes the known keys
    """
    if not isinstance(config, dict):
        raise TypeError(f"config must be a dict of overrides, got {config!r} ({type(config).__name__})")
    unknown = sorted(str(key) for key in set(config) - set(defaults))
    if unknown:
        raise ValueError(f"unknown config key(s) {unknown}; known keys: {sorted(defaults)}")
    full = {**defaults, **config}
    _check_counts(full)
    _check_numbers(full)
    _check_flags(full)
    _check_fixed(full, defaults)
    _check_cross_fields(full)
    validate_intention(full["intention"])
    check_choice("simulation", full["simulation"], SIMULATIONS)


def _check_counts(full: dict[str, Any]) -> None:
    check_int("controlled_vehicles", full["controlled_vehicles"], 1, MAX_CONTROLLED_VEHICLES)
    check_int("vehicles_count", full["vehicles_count"], 0, MAX_VEHICLES_COUNT)
    check_int("lanes_count", full["lanes_count"], 1, MAX_LANES_COUNT)
    check_int("observed_vehicles", full["observed_vehicles"], 1, MAX_OBSERVED_VEHICLES)
    check_int("simulation_frequency", full["simulation_frequency"], 1, MAX_SIMULATION_FREQUENCY)
    check_int("policy_frequency", full["policy_frequency"], 1, MAX_SIMULATION_FREQUENCY)
    check_int("screen_width", full["screen_width"], 1, 10_000)
    check_int("screen_height", full["screen_height"], 1, 10_000)
    if full["initial_lane_id"] is not None:
        check_int("initial_lane_id", full["initial_lane_id"], 0, full["lanes_count"] - 1)


def _check_numbers(full: dict[str, Any]) -> None:
    for name in ("aggressive_ratio", "very_aggressive_share"):
        check_float(name, full[name], 0.0, 1.0)
    check_float("perception_distance", full["perception_distance"], 0.0, MAX_ROAD_LENGTH, min_open=True)
    check_float("duration", full["duration"], 0.0, MAX_DURATION, min_open=True)
    check_float("road_length", full["road_length"], 0.0, MAX_ROAD_LENGTH, min_open=True)
    check_float("ego_spacing", full["ego_spacing"], 0.0, 100.0, min_open=True)
    check_float("vehicles_density", full["vehicles_density"], 0.0, 100.0, min_open=True)
    check_float("scaling", full["scaling"], 0.0, min_open=True)
    for name in ("collision_reward", "right_lane_reward", "high_speed_reward"):
        check_float(name, full[name])
    check_pair("initial_speed_range", full["initial_speed_range"], 0.0, Vehicle.MAX_SPEED)
    check_pair("reward_speed_range", full["reward_speed_range"], strict=True)
    check_pair("centering_position", full["centering_position"])
    if full["speed_limit"] is not None:
        check_float("speed_limit", full["speed_limit"], 0.0, Vehicle.MAX_SPEED, min_open=True)


def _check_flags(full: dict[str, Any]) -> None:
    for name in (
        "see_behind",
        "normalize_reward",
        "offroad_terminal",
        "show_trajectories",
        "render_agent",
        "manual_control",
        "real_time_rendering",
        "neighbour_vehicles_connected_lanes",
    ):
        check_bool(name, full[name])
    if full["offscreen_rendering"] is not None:
        check_bool("offscreen_rendering", full["offscreen_rendering"])


def _check_fixed(full: dict[str, Any], defaults: dict[str, Any]) -> None:
    """Keys this env defines itself: another value would be ignored or break the spaces."""
    observation = full["observation"]
    expected = defaults["observation"]
    if not isinstance(observation, dict) or observation.get("type") != expected["type"]:
        raise ValueError(
            f"observation must stay {expected} (the env builds its own Box(N, V, F)); use observed_vehicles, "
            f"see_behind, perception_distance and intention instead, got {observation!r}"
        )
    action = full["action"]
    if (
        not isinstance(action, dict)
        or action.get("type") != "MultiAgentAction"
        or not isinstance(action.get("action_config"), dict)
        or action["action_config"].get("type") != "DiscreteMetaAction"
        or set(action["action_config"]) - {"type", "target_speeds"}
    ):
        raise ValueError(
            f"action must be {defaults['action']} (MultiDiscrete([5] * N)), optionally with "
            f"action_config['target_speeds'], got {action!r}"
        )
    if "target_speeds" in action["action_config"]:
        _check_target_speeds(action["action_config"]["target_speeds"])
    if full["other_vehicles_type"] != DEFAULT_OTHER_VEHICLES_TYPE:
        raise ValueError(
            f"other_vehicles_type is not used by MultiAgentHighway (its drivers are B-GAP's mix): set "
            f"aggressive_ratio and very_aggressive_share instead, got {full['other_vehicles_type']!r}"
        )
    if full["lane_change_reward"] != 0:
        raise ValueError(
            "lane_change_reward is not part of the reward (as in highway-env's highway-v0); only 0 is "
            f"allowed, got {full['lane_change_reward']!r}"
        )


def _check_target_speeds(speeds: Any) -> None:
    if isinstance(speeds, (str, bytes)) or not hasattr(speeds, "__len__") or len(speeds) == 0:
        raise TypeError(f"action_config['target_speeds'] must be a non-empty list of speeds, got {speeds!r}")
    values = [check_float(f"target_speeds[{i}]", v, 0.0, Vehicle.MAX_SPEED) for i, v in enumerate(speeds)]
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ValueError(f"action_config['target_speeds'] must be increasing, got {list(speeds)!r}")


def _check_cross_fields(full: dict[str, Any]) -> None:
    if full["simulation_frequency"] % full["policy_frequency"]:
        raise ValueError(
            "simulation_frequency must be a multiple of policy_frequency, got "
            f"{full['simulation_frequency']} and {full['policy_frequency']}"
        )
    best = float(full["high_speed_reward"]) + float(full["right_lane_reward"])
    if full["normalize_reward"] and not float(full["collision_reward"]) < best:
        raise ValueError(
            "with normalize_reward, collision_reward must be below high_speed_reward + right_lane_reward "
            f"(the reward is mapped from [collision_reward, that sum] to [0, 1]), got {full['collision_reward']!r} "
            f"and {best!r}"
        )
    extent = placement_extent(full)
    if extent > full["road_length"]:
        raise ValueError(
            f"road_length={full['road_length']!r} m cannot hold {full['controlled_vehicles']} controlled and "
            f"{full['vehicles_count']} other vehicles: their initial positions reach up to {extent:.0f} m "
            "(fewer vehicles, a longer road, more lanes, a higher vehicles_density or a smaller ego_spacing fit)"
        )
