"""The fast (sb3_mqlc.envs.fast_sim) and compiled (sb3_mqlc.envs.compiled_sim) simulations reproduce the
reference one (highway-env's own code) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from highway_env import utils
from highway_env.road.lane import SineLane, StraightLane
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

from sb3_mqlc.envs import SCENARIOS, MultiAgentHighwayEnv, fast_sim
from sb3_mqlc.envs.behaviors import DRIVER_TYPES
from sb3_mqlc.envs.compiled_sim import CompiledRoad
from sb3_mqlc.envs.fast_sim import (
    PRIMITIVES,
    FastIDMMixin,
    FastIDMVehicle,
    FastMDPVehicle,
    FastRoad,
    _surely_apart,
    _swept_box,
    fast_variant,
)


def snapshot(env: MultiAgentHighwayEnv) -> dict:
    vehicles = env.unwrapped.road.vehicles
    return {
        "position": np.array([v.position for v in vehicles]),
        "heading": np.array([v.heading for v in vehicles], dtype=np.float64),
        "speed": np.array([v.speed for v in vehicles], dtype=np.float64),
        "lane": np.array([v.lane_index[2] for v in vehicles]),
        "target_lane": np.array([v.target_lane_index[2] for v in vehicles]),
        "crashed": np.array([v.crashed for v in vehicles]),
        "timer": np.array([getattr(v, "timer", 0.0) for v in vehicles], dtype=np.float64),
        "target_speed": np.array([v.target_speed for v in vehicles], dtype=np.float64),
        "impact": np.array([[0.0, 0.0, 0.0] if v.impact is None else [1.0, *v.impact] for v in vehicles]),
    }


def assert_same(ref: dict, fast: dict, where: str) -> None:
    for key in ref:
        assert np.array_equal(ref[key], fast[key]), f"{key} differs at {where}"


def fixed_actions(seed: int, n: int, steps: int) -> np.ndarray:
    """Mostly IDLE, with lane changes and speed changes, so episodes run a while."""
    rng = np.random.default_rng(1000 + seed)
    return np.where(rng.random((steps, n)) < 0.85, 1, rng.integers(0, 5, (steps, n)))


MODES = ("fast", "compiled")
"""The simulations compared with ``"reference"`` (highway-env's own code) step by step."""


def run_pair(scenario: str, seed: int, config: dict) -> int:
    """Step reference, fast and compiled envs with the same actions; assert equality at every policy step."""
    ref = MultiAgentHighwayEnv(scenario, config={**config, "simulation": "reference"})
    others = {mode: MultiAgentHighwayEnv(scenario, config={**config, "simulation": mode}) for mode in MODES}
    obs_ref, _ = ref.reset(seed=seed)
    assert type(ref.road) is Road
    for mode, road_class in (("fast", FastRoad), ("compiled", CompiledRoad)):
        assert mode not in others or isinstance(others[mode].road, road_class)
    for mode, env in others.items():
        obs, _ = env.reset(seed=seed)
        assert np.array_equal(obs_ref, obs), mode
        assert_same(snapshot(ref), snapshot(env), f"{mode} reset")
    n = ref.config["controlled_vehicles"]
    steps = int(ref.config["duration"] * ref.config["policy_frequency"])
    for t, action in enumerate(fixed_actions(seed, n, steps)):
        o_r, r_r, term_r, trunc_r, info_r = ref.step(action)
        for mode, env in others.items():
            o_f, r_f, term_f, trunc_f, info_f = env.step(action)
            where = f"{mode}: {scenario} seed {seed} step {t + 1}"
            assert_same(snapshot(ref), snapshot(env), where)
            assert np.array_equal(o_r, o_f), f"observation differs at {where}"
            assert r_r == r_f and np.array_equal(info_r["agent_rewards"], info_f["agent_rewards"]), where
            assert (term_r, trunc_r) == (term_f, trunc_f), where
            for key in ("crashed", "speeds", "action_mask"):
                assert np.array_equal(info_r[key], info_f[key]), f"info[{key!r}] differs at {where}"
        if term_r or trunc_r:
            return t + 1
    return steps


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_matches_reference(scenario, seed):
    run_pair(scenario, seed, {"duration": 12})


def test_fast_matches_reference_edge_cases():
    """A speed limit (IDM's target-speed clip), and a short road that everyone drives past."""
    run_pair("normal", 5, {"duration": 15, "speed_limit": 30, "road_length": 600.0})


def test_fast_matches_reference_all_aggressive():
    run_pair("dense", 7, {"duration": 10, "aggressive_ratio": 1.0})


@pytest.mark.parametrize(
    "scenario,seed,config",
    [
        (
            "normal",
            21,
            {"duration": 8, "normalize_reward": False, "collision_reward": -2, "right_lane_reward": 0.3,
             "reward_speed_range": [15, 35], "offroad_terminal": True},
        ),
        (
            "sparse",
            22,
            {"duration": 10, "lanes_count": 3, "observed_vehicles": 3, "perception_distance": 60.0,
             "see_behind": True, "policy_frequency": 3},
        ),
        ("sparse", 23, {"duration": 6, "initial_speed_range": [5.0, 40.0], "speed_limit": 20}),
    ],
)  # fmt: skip
def test_fast_matches_reference_other_configs(scenario, seed, config):
    """Reward settings, fewer lanes, see_behind, 3 decisions per second, initial speeds of 5-40 m/s."""
    run_pair(scenario, seed, config)


def test_fast_matches_reference_with_trajectories_and_intention():
    """show_trajectories (vehicle histories) and an intention predictor fed by the trajectories."""
    run_pair("normal", 3, {"duration": 5, "show_trajectories": True, "intention": "constant_velocity"})


def test_simulation_option():
    assert MultiAgentHighwayEnv.default_config()["simulation"] == "compiled"
    with pytest.raises(ValueError, match="simulation"):
        MultiAgentHighwayEnv("sparse", config={"simulation": "warp"})
    env = MultiAgentHighwayEnv("sparse", config={"duration": 2})
    env.reset(seed=0)
    assert isinstance(env.road, CompiledRoad)  # highway-env's own vehicle classes, simulated on arrays
    assert all(type(v) is MDPVehicle for v in env.controlled_vehicles)
    assert all(type(v) in DRIVER_TYPES.values() for v in env.road.vehicles if v not in env.controlled_vehicles)
    fast = MultiAgentHighwayEnv("sparse", config={"duration": 2, "simulation": "fast"})
    fast.reset(seed=0)
    assert all(type(v) is FastMDPVehicle for v in fast.controlled_vehicles)
    humans = [v for v in fast.road.vehicles if v not in fast.controlled_vehicles]
    assert all(type(v) in DRIVER_TYPES.values() for v in humans)
    ref = MultiAgentHighwayEnv("sparse", config={"duration": 2, "simulation": "reference"})
    ref.reset(seed=0)
    assert all(type(v) is MDPVehicle for v in ref.controlled_vehicles)
    assert all(type(v) in DRIVER_TYPES.values() for v in ref.road.vehicles if v not in ref.controlled_vehicles)


def test_compiled_falls_back_to_fast_with_a_warning(monkeypatch):
    """Where Numba is missing or a primitive differs, "compiled" runs the fast path and says so."""
    from sb3_mqlc.envs import compiled_sim, multi_agent_highway

    monkeypatch.setattr(multi_agent_highway, "compiled_available", lambda: (False, "test: no numba"))
    monkeypatch.setattr(compiled_sim, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match="falls back to 'fast': test: no numba"):
        env = MultiAgentHighwayEnv("sparse", config={"duration": 2})
    env.reset(seed=0)
    assert isinstance(env.road, FastRoad) and env.simulation == "fast"


def test_fast_variants():
    for cls in DRIVER_TYPES.values():
        assert issubclass(cls, FastIDMMixin) and fast_variant(cls) is cls
    assert fast_variant(IDMVehicle) is FastIDMVehicle and fast_variant(MDPVehicle) is FastMDPVehicle
    assert set(PRIMITIVES) >= {"sin", "cos", "tan", "arctan", "arcsin", "power", "square", "dot"}


def test_reference_mode_runs_stock_code(monkeypatch):
    """With simulation="reference" none of the fast code paths is entered."""

    def boom(*args, **kwargs):
        raise AssertionError("fast code path used in reference mode")

    for name in ("_steer", "_is_reachable"):
        monkeypatch.setattr(fast_sim.FastControlledMixin, name, boom)
    monkeypatch.setattr(fast_sim, "_surely_apart", boom)
    monkeypatch.setattr(fast_sim, "_wrap_to_pi", boom)
    monkeypatch.setattr(fast_sim, "_pow", boom)
    monkeypatch.setattr(fast_sim, "_square", boom)
    env = MultiAgentHighwayEnv("normal", config={"duration": 3, "simulation": "reference"})
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([1, 0, 2]))
    with pytest.raises(AssertionError, match="fast code path"):
        fast_env = MultiAgentHighwayEnv("normal", config={"duration": 3, "simulation": "fast"})
        fast_env.reset(seed=0)
        fast_env.step(np.array([1, 0, 2]))


def random_scene(seed: int, count: int = 30) -> FastRoad:
    rng = np.random.default_rng(seed)
    road = FastRoad(
        RoadNetwork.straight_road_network(6, length=500.0, speed_limit=None), np_random=np.random.RandomState(seed)
    )
    for _ in range(count):
        x = float(rng.uniform(-10, 520))
        y = float(rng.choice([rng.uniform(-3, 23), 4.0 * rng.integers(0, 6), 2.0 + 4.0 * rng.integers(0, 5)]))
        heading = float(rng.normal(0, 0.1))
        v = fast_variant(IDMVehicle)(road, [x, y], heading, float(rng.uniform(0, 40)))
        road.vehicles.append(v)
    return road


@pytest.mark.parametrize("seed", range(5))
def test_neighbour_vehicles_match_stock(seed):
    road = random_scene(seed)
    road._members = road._lane_members()
    lanes = [(road.network.graph["0"]["1"], i) for i in range(6)]
    for v in road.vehicles:
        for _, i in lanes:
            index = ("0", "1", i)
            assert road.neighbour_vehicles(v, index) == Road.neighbour_vehicles(road, v, index)
        assert road.neighbour_vehicles(v) == Road.neighbour_vehicles(road, v)


@pytest.mark.parametrize("seed", range(5))
def test_collision_filter_never_skips_a_stock_collision(seed):
    """Pairs the filter calls apart are ones the stock SAT test finds neither intersecting nor about to."""
    rng = np.random.default_rng(seed)
    road = Road(RoadNetwork.straight_road_network(6, length=500.0))
    dt = 1 / 15
    skipped = 0
    for _ in range(400):
        a = IDMVehicle(road, [100.0, 4.0], float(rng.normal(0, 0.3)), float(rng.uniform(0, 40)))
        offset = rng.uniform([-9, -6], [9, 6])
        b = IDMVehicle(road, a.position + offset, float(rng.normal(0, 0.3)), float(rng.uniform(0, 40)))
        if _surely_apart(_swept_box(a, dt), _swept_box(b, dt)):
            skipped += 1
            intersecting, will_intersect, _ = utils.are_polygons_intersecting(
                a.polygon(), b.polygon(), a.velocity * dt, b.velocity * dt
            )
            assert not intersecting and not will_intersect
    assert skipped > 50


def test_unsupported_roads_fall_back():
    network = RoadNetwork()
    network.add_lane("a", "b", SineLane([0, 0], [100, 0], amplitude=2, pulsation=0.1, phase=0))
    assert FastRoad(network).fast_lanes is None and not FastRoad(network).fast
    rotated = RoadNetwork()
    rotated.add_lane("a", "b", StraightLane([0, 0], [100, 100]))
    road = FastRoad(rotated)
    assert not road.fast
    v = FastMDPVehicle(road, [10.0, 10.0], 0.7, 20.0)  # runs the stock code paths
    road.vehicles.append(v)
    road.act()
    road.step(1 / 15)
    assert np.isfinite(v.position).all()


def test_subproc_vec_env_rollout():
    """Rollouts across processes: the workers build the env from ``sb3_mqlc:MultiAgentHighway-v0``."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from sb3_mqlc.envs import make_joint_vec_env

    venv = make_joint_vec_env("sparse", n_envs=2, seed=0, config={"duration": 3}, vec_env_cls=SubprocVecEnv)
    try:
        obs = venv.reset()
        assert obs.shape == (2, 2, 5, 5)
        for _ in range(4):
            obs, rewards, dones, infos = venv.step(np.ones((2, 2), dtype=np.int64))
        assert obs.shape == (2, 2, 5, 5) and rewards.shape == (2,) and len(infos) == 2
    finally:
        venv.close()


def test_compiled_rendering_shows_the_current_vehicles():
    """rgb_array frames of the compiled env equal the reference env's (the vehicle objects are synced)."""
    frames = []
    for mode in ("reference", "compiled"):
        env = MultiAgentHighwayEnv("sparse", config={"duration": 3, "simulation": mode}, render_mode="rgb_array")
        env.reset(seed=4)
        env.render()  # opens the viewer: later steps render their intermediate frames too
        for action in ([1, 1], [0, 3], [2, 4]):
            env.step(np.array(action))
        frames.append(env.render())
        env.close()
    assert frames[0].shape[-1] == 3 and frames[0].std() > 0
    assert np.array_equal(frames[0], frames[1])


def test_compiled_collision_test_is_highway_envs():
    """The compiled polygon test gives highway-env's crashes and impacts exactly, on close random pairs."""
    from sb3_mqlc.envs import compiled_sim

    how = compiled_sim.compiled_primitives()
    assert how["collision"] in ("numba", "highway-env")  # highway-env's own code where they differ
    scenes = compiled_sim._collision_scenes(600, 99)
    matches = [compiled_sim.compiled_collision_matches(a, b, 1 / 15, how["dot"] == "fma") for a, b in scenes]
    assert sum(a.crashed for a, _ in scenes) > 120 and sum(a.impact is not None for a, _ in scenes) > 120
    if how["collision"] == "numba":
        assert all(matches)
