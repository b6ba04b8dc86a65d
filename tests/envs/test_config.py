"""The env config's validation layer: every bad value fails at construction, naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sb3_mqlc.envs import MultiAgentHighwayEnv
from sb3_mqlc.envs.config import MAX_VEHICLES_COUNT, placement_extent

SMALL = {"controlled_vehicles": 2, "vehicles_count": 3, "duration": 3}
"""2 AVs + 3 human drivers for 3 s."""

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(
    ("override", "error", "field"),
    [
        # these raised ZeroDivisionError, OverflowError, IndexError, KeyError, AssertionError or nothing
        ({"policy_frequency": 0}, ValueError, "policy_frequency"),
        ({"simulation_frequency": 0}, ValueError, "simulation_frequency"),
        ({"simulation_frequency": 15, "policy_frequency": 4}, ValueError, "multiple of policy_frequency"),
        ({"reward_speed_range": [30, 30]}, ValueError, "reward_speed_range"),
        ({"reward_speed_range": [30, 20]}, ValueError, "reward_speed_range"),
        ({"reward_speed_range": [NAN, 30]}, ValueError, r"reward_speed_range\[0\]"),
        ({"reward_speed_range": 30}, TypeError, "reward_speed_range"),
        ({"initial_speed_range": [-5, 10]}, ValueError, r"initial_speed_range\[0\]"),
        ({"initial_speed_range": [30, 20]}, ValueError, "initial_speed_range"),
        ({"initial_speed_range": [20, INF]}, ValueError, r"initial_speed_range\[1\]"),
        ({"initial_lane_id": 6}, ValueError, "initial_lane_id"),
        ({"vehicles_density": 0}, ValueError, "vehicles_density"),
        ({"ego_spacing": -1}, ValueError, "ego_spacing"),
        ({"duration": NAN}, ValueError, "duration"),
        ({"duration": INF}, ValueError, "duration"),
        ({"duration": "40"}, TypeError, "duration"),
        ({"road_length": INF}, ValueError, "road_length"),
        ({"collision_reward": NAN}, ValueError, "collision_reward"),
        ({"collision_reward": 1.0}, ValueError, "collision_reward must be below"),
        ({"high_speed_reward": INF}, ValueError, "high_speed_reward"),
        ({"aggressive_ratio": NAN}, ValueError, "aggressive_ratio"),
        ({"aggressive_ratio": "half"}, TypeError, "aggressive_ratio"),
        ({"controlled_vehicles": 2.0}, TypeError, "controlled_vehicles"),
        ({"controlled_vehicles": True}, TypeError, "controlled_vehicles"),
        ({"vehicles_count": "15"}, TypeError, "vehicles_count"),
        ({"vehicles_count": 5000}, ValueError, "vehicles_count"),
        ({"lanes_count": 2000}, ValueError, "lanes_count"),
        ({"controlled_vehicles": 1000}, ValueError, "controlled_vehicles"),
        ({"observed_vehicles": 10**6}, ValueError, "observed_vehicles"),
        ({"speed_limit": -10}, ValueError, "speed_limit"),
        ({"normalize_reward": "yes"}, TypeError, "normalize_reward"),
        ({"see_behind": 1}, TypeError, "see_behind"),
        ({"simulation": "turbo"}, ValueError, "simulation"),
        ({"other_vehicles_type": "highway_env.vehicle.behavior.AggressiveVehicle"}, ValueError, "aggressive_ratio"),
        ({"lane_change_reward": 0.5}, ValueError, "lane_change_reward"),
        ({"observation": {"type": "OccupancyGrid"}}, ValueError, "observation"),
        ({"action": {"type": "ContinuousAction"}}, ValueError, "action"),
        (
            {"action": {"type": "MultiAgentAction", "action_config": {"type": "DiscreteMetaAction", "lateral": False}}},
            ValueError,
            "action",
        ),
        ({"vehicles_count": 150, "road_length": 500.0}, ValueError, "road_length"),
        ({"vehicles_count": 30, "lanes_count": 1, "road_length": 1000.0}, ValueError, "cannot hold"),
    ],
)
def test_bad_value_raises_naming_the_field(override, error, field):
    with pytest.raises(error, match=field):
        MultiAgentHighwayEnv("sparse", {**SMALL, **override})


def test_scenario_and_config_types():
    with pytest.raises(TypeError, match="scenario"):
        MultiAgentHighwayEnv(["sparse"])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="config"):
        MultiAgentHighwayEnv("sparse", [("duration", 3)])  # type: ignore[arg-type]


def test_target_speeds_are_checked_and_used():
    action = {"type": "MultiAgentAction", "action_config": {"type": "DiscreteMetaAction", "target_speeds": [10, 5]}}
    with pytest.raises(ValueError, match="increasing"):
        MultiAgentHighwayEnv("sparse", {**SMALL, "action": action})
    action["action_config"]["target_speeds"] = [10.0, 20.0]
    env = MultiAgentHighwayEnv("sparse", {**SMALL, "action": action})
    env.reset(seed=0)
    assert list(env.controlled_vehicles[0].target_speeds) == [10.0, 20.0]


@pytest.mark.parametrize("seed", range(3))
def test_placement_bound_holds_and_accepted_roads_hold_every_vehicle(seed):
    # the tightest accepted road for 2 + 40 vehicles on 2 lanes: every vehicle starts on it
    config = {**SMALL, "vehicles_count": 40, "lanes_count": 2, "initial_speed_range": [30.0, 30.0]}
    extent = placement_extent({**MultiAgentHighwayEnv.default_config(), **config})
    # hand-computed: offset = spacing * (12 + 30) * exp(-5/40 * 2); 3 * ego + 1.1 * (2 * ego + 40 * human)
    shrink = math.exp(-0.25)
    assert extent == pytest.approx(3 * 84 * shrink + 1.1 * (2 * 84 * shrink + 40 * 42 * shrink))
    env = MultiAgentHighwayEnv("sparse", {**config, "road_length": extent})
    env.reset(seed=seed)
    xs = [v.position[0] for v in env.road.vehicles]
    assert max(xs) <= extent and all(v.on_road for v in env.road.vehicles)
    with pytest.raises(ValueError, match="cannot hold"):
        MultiAgentHighwayEnv("sparse", {**config, "road_length": 0.99 * extent})


# --- property-based: any config gives a working env or a clear error -----------------------------

WILD = st.one_of(
    st.integers(-3, 12),
    st.sampled_from([0, 10**6, 2.7, -0.5, NAN, INF, -INF, "3", None, True, [], [1.0], [5.0, 1.0], [0.0, 35.0]]),
    st.floats(-5.0, 60.0, allow_nan=False),
)
KEYS = sorted(set(MultiAgentHighwayEnv.default_config()) - {"observation", "action", "intention"})


def _assert_named(exc: Exception, keys: list[str]) -> None:
    assert any(key in str(exc) for key in keys), f"{exc!r} names none of {keys}"


def _plausible(key: str) -> st.SearchStrategy:
    """Values near the default of ``key`` (mostly valid), so that many examples build an env."""
    default = {**MultiAgentHighwayEnv.default_config(), **SMALL}[key]
    if isinstance(default, bool):
        return st.booleans()
    if isinstance(default, int):
        return st.integers(max(default - 2, 0), default + 3)
    if isinstance(default, float):
        return st.floats(0.5 * default, 1.5 * default) if default > 0 else st.floats(-2.0, 2.0)
    if isinstance(default, list):
        return st.lists(st.floats(0.0, 40.0), min_size=2, max_size=2).map(sorted)
    return st.just(default)


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), seed=st.integers(0, 2**31))
def test_any_config_gives_a_working_env_or_a_clear_error(data, seed):
    keys = data.draw(st.lists(st.sampled_from(KEYS), max_size=3, unique=True), label="keys")
    overrides = {key: data.draw(st.one_of(_plausible(key), _plausible(key), WILD), label=key) for key in keys}
    config = {**SMALL, **overrides}
    try:
        env = MultiAgentHighwayEnv("sparse", config)
    except (TypeError, ValueError) as exc:
        _assert_named(exc, [*overrides, "road_length"])
        return
    assert env.config["vehicles_count"] <= MAX_VEHICLES_COUNT
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    assert all(v.on_road for v in env.controlled_vehicles)  # the road held every vehicle
    rng = np.random.default_rng(seed)
    for _ in range(2):
        obs, reward, terminated, truncated, info = env.step(rng.integers(0, 5, env.config["controlled_vehicles"]))
        assert env.observation_space.contains(obs) and np.isfinite(obs).all()
        assert np.isfinite(reward) and np.isfinite(info["agent_rewards"]).all()
        if terminated or truncated:
            break


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    action=st.one_of(
        st.lists(st.integers(-3, 8), min_size=0, max_size=4).map(np.array),
        st.lists(st.floats(allow_nan=True), min_size=2, max_size=2).map(np.array),
        st.sampled_from([None, "1", 1, 2.0, [1, "2"], [[1, 2]], [1, [2]], np.array([1, 2], dtype=np.uint8)]),
    )
)
def test_any_action_steps_or_raises_a_clear_error(action):
    env = MultiAgentHighwayEnv("sparse", SMALL)
    env.reset(seed=0)
    try:
        arr = np.asarray(action)
    except ValueError:  # ragged lists: NumPy refuses them, so does the env
        arr = None
    try:
        obs, *_ = env.step(action)
    except ValueError as exc:
        assert "action" in str(exc)
        return
    assert arr is not None and arr.shape == (2,) and np.issubdtype(arr.dtype, np.integer)
    assert ((arr >= 0) & (arr < 5)).all() and env.observation_space.contains(obs)
