"""MultiAgentHighway-v0: spaces, rewards, termination, seeding, configuration errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from highway_env.envs.highway_env import HighwayEnv
from stable_baselines3.common.env_checker import check_env

from sb3_mqlc.envs import SCENARIOS, MultiAgentHighwayEnv
from tests.helpers import TINY


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_check_env_and_spaces(scenario):
    env = MultiAgentHighwayEnv(scenario=scenario, config={"duration": 3})
    n = SCENARIOS[scenario]["controlled_vehicles"]
    check_env(env, warn=True)
    assert env.observation_space.shape == (n, 5, 5)
    assert env.action_space.nvec.tolist() == [5] * n
    obs, info = env.reset(seed=3)
    assert obs.shape == (n, 5, 5) and obs.dtype == np.float32
    assert len(env.unwrapped.road.vehicles) == n + SCENARIOS[scenario]["vehicles_count"]
    _, reward, _, _, info = env.step(np.ones(n, dtype=np.int64))
    assert info["agent_rewards"].shape == (n,) and info["crashed"].shape == (n,)
    assert info["speeds"].shape == (n,) and info["action_mask"].shape == (n, 5)
    assert reward == pytest.approx(info["agent_rewards"].sum())


def stock_reward_of(env: MultiAgentHighwayEnv, vehicle) -> float:
    """highway-env's own HighwayEnv._reward, which scores the first controlled vehicle."""
    saved = env.controlled_vehicles
    env.controlled_vehicles = [vehicle] + [v for v in saved if v is not vehicle]
    try:
        return HighwayEnv._reward(env, None)
    finally:
        env.controlled_vehicles = saved


@pytest.mark.parametrize("simulation", ["compiled", "reference"])
def test_reward_matches_highway_env_formula_at_constructed_state(simulation):
    env = MultiAgentHighwayEnv(scenario="normal", config={"duration": 5, "simulation": simulation})
    env.reset(seed=0)
    fast, crashed, slow = env.controlled_vehicles
    fast.target_lane_index = fast.lane_index[:2] + (5,)  # rightmost of 6 lanes
    fast.speed, fast.heading = 30.0, 0.0
    crashed.target_lane_index = crashed.lane_index[:2] + (0,)
    crashed.speed, crashed.crashed = 20.0, True
    slow.target_lane_index = slow.lane_index[:2] + (2,)
    slow.speed, slow.heading = 25.0, 0.0
    rewards = env.agent_rewards()
    for vehicle, value in zip(env.controlled_vehicles, rewards):
        assert value == pytest.approx(stock_reward_of(env, vehicle), abs=1e-12)
    # hand-computed: lmap(0.1 * lane/5 + 0.4 * speed_term - crash, [-1, 0.5], [0, 1])
    assert rewards[0] == pytest.approx(1.0)
    assert rewards[1] == pytest.approx(0.0)
    assert rewards[2] == pytest.approx((0.1 * 2 / 5 + 0.4 * 0.5 + 1) / 1.5)


def test_crash_of_a_non_first_controlled_vehicle_terminates():
    env = MultiAgentHighwayEnv(scenario="normal", config={"duration": 5})
    env.reset(seed=1)
    second = env.controlled_vehicles[1]
    human = next(v for v in env.road.vehicles if v not in env.controlled_vehicles)
    second.position = human.position.copy()
    second.heading = human.heading
    _, _, terminated, truncated, info = env.step(np.ones(3, dtype=np.int64))
    assert terminated and not truncated
    assert info["crashed"][1] and not info["crashed"][0]


def test_truncates_at_duration(tiny_env):
    tiny_env.reset(seed=5)
    env = tiny_env.unwrapped
    for vehicle in env.road.vehicles:  # nobody can crash: everyone far apart in its own lane
        vehicle.crashed = False
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = tiny_env.step(np.ones(2, dtype=np.int64))
        steps += 1
    assert steps <= TINY["duration"]
    assert truncated or info["crashed"].any()


def rollout(seed: int, actions: np.ndarray):
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    trace = [env.reset(seed=seed)]
    for action in actions:
        step = env.step(action)
        trace.append(step)
        if step[2] or step[3]:
            break
    return trace


def assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            assert_same(a[key], b[key])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
    else:
        np.testing.assert_array_equal(a, b)


def test_same_seed_same_actions_identical_episode():
    actions = np.random.default_rng(0).integers(0, 5, size=(TINY["duration"], 2))
    first, second = rollout(7, actions), rollout(7, actions)
    assert_same(first, second)
    other = rollout(8, actions)
    assert not np.array_equal(first[0][0], other[0][0])


@pytest.mark.parametrize("simulation", ["compiled", "reference"])
def test_numpy_observation_equals_highway_env_kinematics_for_every_agent(simulation):
    env = MultiAgentHighwayEnv(scenario="normal", config={"duration": 12, "simulation": simulation})
    rng = np.random.default_rng(1)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        done = False
        while True:
            stock = env.stock_observation()
            assert len(stock) == 3
            for agent, reference in enumerate(stock):
                np.testing.assert_allclose(obs[agent], reference, atol=1e-6)
            if done:
                break
            obs, _, terminated, truncated, _ = env.step(rng.integers(0, 5, size=3))
            done = terminated or truncated


def test_perception_distance_limits_observed_vehicles():
    env = MultiAgentHighwayEnv(scenario="sparse", config={"perception_distance": 1.0, "duration": 3})
    obs, _ = env.reset(seed=0)
    assert np.all(obs[:, 0, 0] == 1) and np.all(obs[:, 1:, 0] == 0)


@pytest.mark.parametrize("simulation", ["compiled", "reference"])
def test_action_mask_matches_available_actions(simulation):
    """info["action_mask"] is highway-env's own get_available_actions, step by step (lanes and speed indices)."""
    env = MultiAgentHighwayEnv(scenario="sparse", config={"duration": 12, "simulation": simulation})
    _, info = env.reset(seed=0)
    rng = np.random.default_rng(4)
    seen = np.zeros(5, dtype=bool)
    for _ in range(12):
        expected = np.zeros_like(info["action_mask"])
        for i, agent_action in enumerate(env.action_type.agents_action_types):
            expected[i, agent_action.get_available_actions()] = True
        np.testing.assert_array_equal(info["action_mask"], expected)
        seen |= ~expected.all(axis=0)
        _, _, terminated, truncated, info = env.step(rng.choice([0, 2, 3, 3, 4], size=2))
        if terminated or truncated:
            break
    assert seen[[0, 2]].any() and seen[[3, 4]].any()  # a lane and a speed action were unavailable at times


def test_bad_action_is_rejected(tiny_env):
    tiny_env.reset(seed=0)
    with pytest.raises(ValueError, match="MultiDiscrete"):
        tiny_env.step(np.array([1, 1, 1]))
    with pytest.raises(ValueError, match=r"\[0, 5\)"):
        tiny_env.step(np.array([1, 7]))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"scenario": "crowded"}, "scenario"),
        ({"config": {"controlled_vehicles": 0}}, "controlled_vehicles"),
        ({"config": {"vehicles_count": -1}}, "vehicles_count"),
        ({"config": {"aggressive_ratio": 1.5}}, "aggressive_ratio"),
        ({"config": {"aggressive_ratio": -0.1}}, "aggressive_ratio"),
        ({"config": {"lanes_count": 0}}, "lanes_count"),
        ({"config": {"observed_vehicles": 0}}, "observed_vehicles"),
        ({"config": {"vehicle_count": 3}}, "vehicle_count"),
        ({"config": {"perception_distance": 0}}, "perception_distance"),
    ],
)
def test_bad_configuration_raises_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        gym.make("MultiAgentHighway-v0", **kwargs)


def test_other_counts_through_config():
    env = gym.make(
        "MultiAgentHighway-v0",
        scenario="sparse",
        config={"controlled_vehicles": 4, "vehicles_count": 6, "lanes_count": 3, "duration": 2},
    )
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4, 5, 5)
    assert len(env.unwrapped.road.vehicles) == 10
    assert env.unwrapped.road.network.graph["0"]["1"].__len__() == 3


def test_render_rgb_array_headless():
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config={"duration": 2}, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0


@pytest.mark.parametrize("mode", [3, "foo", ""])
def test_an_unknown_render_mode_is_refused_naming_the_modes(mode):
    # it used to fail later with an AttributeError or an empty AssertionError from highway-env
    with pytest.raises(ValueError, match=r"render_mode must be None or one of \['human', 'rgb_array'\]"):
        MultiAgentHighwayEnv("sparse", render_mode=mode)
