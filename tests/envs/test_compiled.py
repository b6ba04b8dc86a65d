"""The compiled simulation (sb3_mqlc.envs.compiled) reproduces the reference one (highway-env's own code)
bit for bit, on both of its paths: the policy step in one compiled call (where libm equals NumPy here)
and the staged substep (NumPy's own transcendental calls between the compiled stages)."""

from __future__ import annotations

import abc

import numpy as np
import pytest
from highway_env.road.lane import SineLane, StraightLane
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

from sb3_mqlc.envs import SCENARIOS, MultiAgentHighwayEnv
from sb3_mqlc.envs.behaviors import DRIVER_TYPES
from sb3_mqlc.envs.compiled import CompiledRoad, behavior, checks, kinematics, simulation
from sb3_mqlc.envs.compiled.layout import scene
from sb3_mqlc.envs.compiled.objects import lane_table, pack_vehicles

PATHS = ("one-call", "staged")
"""The two paths of the compiled core (``Simulation.staged``); on an AVX-512 CPU only "staged" is exact."""


@pytest.fixture(params=PATHS)
def path(request, monkeypatch):
    """Run the test on each path (the staged one forced by making libm look inexact)."""
    if request.param == "staged":
        monkeypatch.setattr(simulation, "libm_exact", lambda: False)
    elif not checks.libm_exact():
        pytest.skip("libm differs from NumPy on this CPU: only the staged path is exact here")
    return request.param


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


MODES = ("compiled",)
"""The simulations compared with ``"reference"`` (highway-env's own code) step by step."""


def run_pair(scenario: str, seed: int, config: dict, actions: np.ndarray | None = None) -> int:
    """Step reference and compiled envs with the same actions (default :func:`fixed_actions`); assert
    equality at every policy step; return the number of steps run."""
    ref = MultiAgentHighwayEnv(scenario, config={**config, "simulation": "reference"})
    others = {mode: MultiAgentHighwayEnv(scenario, config={**config, "simulation": mode}) for mode in MODES}
    obs_ref, _ = ref.reset(seed=seed)
    assert type(ref.road) is Road
    assert isinstance(others["compiled"].road, CompiledRoad)
    for mode, env in others.items():
        obs, _ = env.reset(seed=seed)
        assert np.array_equal(obs_ref, obs), mode
        assert_same(snapshot(ref), snapshot(env), f"{mode} reset")
    n = ref.config["controlled_vehicles"]
    steps = int(ref.config["duration"] * ref.config["policy_frequency"])
    actions = fixed_actions(seed, n, steps) if actions is None else actions
    for t, action in enumerate(actions):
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
def test_compiled_matches_reference(scenario, seed, path):
    run_pair(scenario, seed, {"duration": 12})


def test_compiled_matches_reference_edge_cases(path):
    """A speed limit (IDM's target-speed clip), and a short road that everyone drives past."""
    run_pair("normal", 5, {"duration": 15, "speed_limit": 30, "road_length": 600.0})


def test_compiled_matches_reference_all_aggressive(path):
    run_pair("dense", 7, {"duration": 10, "aggressive_ratio": 1.0})


def test_compiled_matches_reference_with_highway_envs_collision_test(monkeypatch):
    """Where the compiled polygon test differs from highway-env's, the pairs go through the objects: same bits."""
    how = {**checks.compiled_primitives(), "collision": "highway-env"}
    monkeypatch.setattr(simulation, "compiled_primitives", lambda: how)
    actions = np.random.default_rng(11).integers(0, 5, (10, 5))  # random lane changes: a crash at step 2
    steps = run_pair("dense", 11, {"duration": 10, "aggressive_ratio": 1.0}, actions)
    assert steps < 10  # the episode ended on a crash: the collision test ran on real contacts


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
def test_compiled_matches_reference_other_configs(scenario, seed, config, path):
    """Reward settings, fewer lanes, see_behind, 3 decisions per second, initial speeds of 5-40 m/s."""
    run_pair(scenario, seed, config)


def test_compiled_matches_reference_with_trajectories_and_intention(path):
    """show_trajectories (vehicle histories) and an intention predictor fed by the trajectories."""
    run_pair("normal", 3, {"duration": 5, "show_trajectories": True, "intention": "constant_velocity"})


def test_simulation_option():
    assert MultiAgentHighwayEnv.default_config()["simulation"] == "compiled"
    with pytest.raises(ValueError, match="simulation"):
        MultiAgentHighwayEnv("sparse", config={"simulation": "warp"})
    for mode, road_class in (("compiled", CompiledRoad), ("reference", Road)):
        env = MultiAgentHighwayEnv("sparse", config={"duration": 2, "simulation": mode})
        env.reset(seed=0)
        assert type(env.road) is road_class and env.simulation == mode
        assert all(type(v) is MDPVehicle for v in env.controlled_vehicles)  # highway-env's own classes
        humans = [v for v in env.road.vehicles if v not in env.controlled_vehicles]
        assert all(type(v) in DRIVER_TYPES.values() for v in humans)
        bases = {c for v in humans for c in type(v).__mro__} - set(DRIVER_TYPES.values()) - {object, abc.ABC}
        assert all(c.__module__.startswith("highway_env.") for c in bases)  # plain highway-env subclasses


def test_retired_fast_simulation_runs_compiled_with_a_warning():
    """Older results' commands said simulation="fast" (bit-identical to "compiled"): they still run, and say so."""
    with pytest.warns(FutureWarning, match="'fast' is retired; 'compiled' gives the same numbers"):
        env = MultiAgentHighwayEnv("sparse", config={"duration": 2, "simulation": "fast"})
    assert env.config["simulation"] == "compiled"


def test_compiled_falls_back_to_reference_with_a_warning(monkeypatch):
    """Where a primitive differs from NumPy's, "compiled" runs highway-env's own code and says so."""
    from sb3_mqlc.envs import multi_agent_highway

    monkeypatch.setattr(multi_agent_highway, "compiled_available", lambda: (False, "test: sin differs"))
    monkeypatch.setattr(multi_agent_highway, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match="falls back to 'reference': test: sin differs"):
        env = MultiAgentHighwayEnv("sparse", config={"duration": 2})
    env.reset(seed=0)
    assert type(env.road) is Road and env.simulation == "reference"


def test_reference_mode_runs_no_compiled_simulation(monkeypatch):
    """With simulation="reference" the vehicles move by highway-env's code only (the terms read packed arrays)."""

    def boom(*args, **kwargs):
        raise AssertionError("compiled simulation used in reference mode")

    monkeypatch.setattr(simulation.Simulation, "simulate", boom)
    env = MultiAgentHighwayEnv("normal", config={"duration": 3, "simulation": "reference"})
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([1, 0, 2]))
    compiled = MultiAgentHighwayEnv("normal", config={"duration": 3})
    compiled.reset(seed=0)
    with pytest.raises(AssertionError, match="compiled simulation used"):
        compiled.step(np.array([1, 0, 2]))


def random_scene(seed: int, count: int = 30) -> tuple[Road, object]:
    """A road of ``count`` IDM vehicles at random places (on and between lanes) and its compiled scene."""
    rng = np.random.default_rng(seed)
    road = Road(
        RoadNetwork.straight_road_network(6, length=500.0, speed_limit=None), np_random=np.random.RandomState(seed)
    )
    for _ in range(count):
        x = float(rng.uniform(-10, 520))
        y = float(rng.choice([rng.uniform(-3, 23), 4.0 * rng.integers(0, 6), 2.0 + 4.0 * rng.integers(0, 5)]))
        road.vehicles.append(IDMVehicle(road, [x, y], float(rng.normal(0, 0.1)), float(rng.uniform(0, 40))))
    starts = np.array([0, count], dtype=np.int64)
    return road, scene(pack_vehicles(road.vehicles), lane_table(road)[1], starts, False)


@pytest.mark.parametrize("seed", range(5))
def test_neighbour_vehicles_match_stock(seed):
    road, s = random_scene(seed)
    for n, v in enumerate(road.vehicles):
        for lane in range(6):
            front, rear = road.neighbour_vehicles(v, ("0", "1", lane))
            expected = tuple(-1 if u is None else road.vehicles.index(u) for u in (front, rear))
            assert behavior.neighbour_vehicles(s, n, lane) == expected


@pytest.mark.parametrize("seed", range(5))
def test_collision_filter_never_skips_a_stock_collision(seed):
    """Pairs the filter calls apart are ones highway-env's ``_is_colliding`` finds neither intersecting nor about to."""
    rng = np.random.default_rng(seed)
    road = Road(RoadNetwork.straight_road_network(6, length=500.0))
    dt = 1 / 15
    skipped = 0
    for _ in range(400):
        a = IDMVehicle(road, [100.0, 4.0], float(rng.normal(0, 0.3)), float(rng.uniform(0, 40)))
        offset = rng.uniform([-9, -6], [9, 6])
        b = IDMVehicle(road, a.position + offset, float(rng.normal(0, 0.3)), float(rng.uniform(0, 40)))
        s = scene(pack_vehicles([a, b]), lane_table(road)[1], np.array([0, 2], dtype=np.int64), False)
        if kinematics.surely_apart(s, 0, 1, dt):
            skipped += 1
            intersecting, will_intersect, _ = a._is_colliding(b, dt)  # the pre-check, then the polygon test
            assert not intersecting and not will_intersect
    assert skipped > 50


def test_unsupported_roads_are_refused_naming_the_lane():
    network = RoadNetwork()
    network.add_lane("a", "b", SineLane([0, 0], [100, 0], amplitude=2, pulsation=0.1, phase=0))
    with pytest.raises(ValueError, match="straight lanes along \\+x, lane \\('a', 'b', 0\\)"):
        CompiledRoad(network)
    rotated = RoadNetwork()
    rotated.add_lane("a", "b", StraightLane([0, 0], [100, 100]))
    with pytest.raises(ValueError, match="straight lanes along"):
        CompiledRoad(rotated)


def test_unsupported_vehicles_are_refused_naming_the_class():
    road = Road(RoadNetwork.straight_road_network(2, length=100.0))
    from highway_env.vehicle.kinematics import Vehicle

    with pytest.raises(ValueError, match="got vehicle 0 of class Vehicle; use simulation='reference'"):
        pack_vehicles([Vehicle(road, [0.0, 0.0])])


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
    how = checks.compiled_primitives()
    assert how["collision"] in ("compiled", "highway-env")  # highway-env's own code where they differ
    scenes = checks.collision_scenes(600, 99)
    matches = [checks.compiled_collision_matches(a, b, 1 / 15, how["dot"] == "fma") for a, b in scenes]
    assert sum(a.crashed for a, _ in scenes) > 120 and sum(a.impact is not None for a, _ in scenes) > 120
    if how["collision"] == "compiled":
        assert all(matches)


@pytest.mark.parametrize("speed_limit", [None, 25.0])
@pytest.mark.parametrize("speed,lane_id", [(None, None), (22.5, None), (None, 2), (27.0, 4)])
def test_random_placement_is_create_random(speed_limit, speed, lane_id):
    """The compiled env's placement draws what ``Vehicle.create_random`` draws and puts vehicles where it does."""
    from highway_env.vehicle.kinematics import Vehicle

    from sb3_mqlc.envs.placement import random_placement

    roads = [
        Road(
            RoadNetwork.straight_road_network(6, length=1000.0, speed_limit=speed_limit),
            np_random=np.random.default_rng(3),
        )  # fmt: skip
        for _ in range(2)
    ]
    farthest = None
    for k in range(12):
        stock = Vehicle.create_random(roads[0], speed=speed, lane_id=lane_id, spacing=1 / (1 + k % 3))
        roads[0].vehicles.append(stock)
        position, heading, placed_speed = random_placement(roads[1], speed, lane_id, 1 / (1 + k % 3), farthest)
        roads[1].vehicles.append(Vehicle(roads[1], position, heading, placed_speed))
        farthest = max(float(position[0]), farthest) if farthest is not None else float(position[0])
        assert np.array_equal(stock.position, position) and stock.heading == heading and stock.speed == placed_speed
    assert roads[0].np_random.random() == roads[1].np_random.random()  # the same draws, in the same order
