"""``MultiAgentHighway-v0``: N controlled vehicles on a highway of B-GAP human drivers.

A subclass of highway-env's :class:`HighwayEnv` that scores and terminates on every controlled
vehicle (stock highway-v0 looks only at the first) and returns one ``Box(N, V, F)`` observation
(stock returns a ``Tuple``, which SB3 rejects). See ``docs/env.md``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from highway_env import utils
from highway_env.envs.highway_env import HighwayEnv
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.envs.behaviors import driver_mix
from sb3_mqlc.envs.fast_sim import FastRoad, fast_variant, fast_vehicle_factory
from sb3_mqlc.envs.intention_observation import IntentionKinematicsObservation
from sb3_mqlc.envs.observation import MultiAgentKinematicsObservation
from sb3_mqlc.envs.presets import PRESETS, resolve_config
from sb3_mqlc.intent.weights import resolve_predictor, validate_intention

N_ACTIONS = 5
"""DiscreteMetaAction: 0 LANE_LEFT, 1 IDLE, 2 LANE_RIGHT, 3 FASTER, 4 SLOWER."""

TERMINATIONS = ("any", "first")
"""``config["termination"]``: any AV's crash ends the episode, or only the first AV's (the authors' code)."""

SIMULATIONS = ("fast", "reference")
"""``config["simulation"]``: bit-identical fast code paths, or highway-env's own (docs/performance.md)."""


class MultiAgentHighwayEnv(HighwayEnv):
    """Multi-agent highway with per-agent rewards and an any-crash end.

    :param scenario: ``"sparse"``, ``"normal"`` or ``"dense"`` (Table 4 of the paper)
    :param config: overrides of :meth:`default_config`; unknown keys raise ``ValueError``;
        ``"preset"`` (``"default"``, ``"paper"``, ``"paper-literal"``: :mod:`sb3_mqlc.envs.presets`)
        is expanded first
    :param render_mode: ``None`` or ``"rgb_array"`` (headless) or ``"human"``
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(self, scenario: str = "normal", config: dict | None = None, render_mode: str | None = None) -> None:
        merged = resolve_config(scenario, config)
        self.validate_config(merged)
        self.scenario = scenario
        super().__init__(config=merged, render_mode=render_mode)

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "preset": "default",  # sb3_mqlc.envs.presets: "default" | "paper" | "paper-literal"
                "controlled_vehicles": 3,
                "vehicles_count": 15,
                "lanes_count": 6,
                "observed_vehicles": 5,
                "perception_distance": 180.0,
                "see_behind": False,
                "intention": None,  # None | "gcn_gru" | "lstm" | "constant_velocity" | "polynomial" | path
                "aggressive_ratio": 0.5,
                "very_aggressive_share": 0.5,
                "initial_speed_range": [20.0, 30.0],
                "speed_limit": None,
                "simulation": "fast",  # "fast" (sb3_mqlc.envs.fast_sim) | "reference" (stock code paths)
                "termination": "any",  # "any" AV's crash ends the episode | "first": only AV 0's (authors' code)
                "road_length": 10000.0,
                "duration": 40,
                "simulation_frequency": 15,
                "policy_frequency": 1,
                "action": {
                    "type": "MultiAgentAction",
                    "action_config": {"type": "DiscreteMetaAction"},
                },
                "observation": {
                    "type": "MultiAgentObservation",
                    "observation_config": {"type": "Kinematics", "vehicles_count": 5},
                },
            }
        )
        return config

    @classmethod
    def validate_config(cls, config: dict) -> None:
        """Raise ``ValueError`` naming the first bad field of ``config`` and what is allowed."""
        unknown = sorted(set(config) - set(cls.default_config()))
        if unknown:
            raise ValueError(f"unknown config key(s) {unknown}; known keys: {sorted(cls.default_config())}")
        full = {**cls.default_config(), **config}
        _require_int(full, "controlled_vehicles", 1)
        _require_int(full, "vehicles_count", 0)
        _require_int(full, "lanes_count", 1)
        _require_int(full, "observed_vehicles", 1)
        for name in ("aggressive_ratio", "very_aggressive_share"):
            if not 0.0 <= float(full[name]) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {full[name]!r}")
        for name in ("perception_distance", "duration", "road_length"):
            if not float(full[name]) > 0:
                raise ValueError(f"{name} must be > 0, got {full[name]!r}")
        low, high = full["initial_speed_range"]
        if not low <= high:
            raise ValueError(f"initial_speed_range must be [low, high] with low <= high, got {[low, high]}")
        if full["simulation_frequency"] % full["policy_frequency"]:
            raise ValueError(
                "simulation_frequency must be a multiple of policy_frequency, got "
                f"{full['simulation_frequency']} and {full['policy_frequency']}"
            )
        validate_intention(full["intention"])
        if full["termination"] not in TERMINATIONS:
            raise ValueError(f"termination must be one of {list(TERMINATIONS)}, got {full['termination']!r}")
        if full["preset"] not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {full['preset']!r}")
        if full["simulation"] not in SIMULATIONS:
            raise ValueError(f"simulation must be one of {list(SIMULATIONS)}, got {full['simulation']!r}")

    def configure(self, config: dict) -> None:
        super().configure(config)
        self.config["observation"]["observation_config"]["vehicles_count"] = self.config["observed_vehicles"]
        self.PERCEPTION_DISTANCE = float(self.config["perception_distance"])

    @property
    def layout(self) -> ObservationLayout:
        """The observation layout (feature order, normalisation ranges) of this env."""
        return ObservationLayout(
            self.config["observed_vehicles"], self.config["lanes_count"], intention=self.config["intention"] is not None
        )

    def define_spaces(self) -> None:
        super().define_spaces()
        self.stock_observation_type = self.observation_type  # type: ignore[has-type]  # set by highway-env
        if self.config["intention"] is None:
            self.observation_type = MultiAgentKinematicsObservation(self, self.layout, self.config["see_behind"])
        else:  # pred_x, pred_y from a trajectory predictor (sb3_mqlc.intent, docs/intention.md)
            predictor = resolve_predictor(
                self.config["intention"], self.config["observed_vehicles"], dt=1.0 / self.config["policy_frequency"]
            )
            self.observation_type = IntentionKinematicsObservation(
                self, self.layout, predictor, self.config["see_behind"]
            )
        self.observation_space = self.observation_type.space()
        self.action_space = spaces.MultiDiscrete([N_ACTIONS] * self.config["controlled_vehicles"])

    def stock_observation(self) -> tuple[np.ndarray, ...]:
        """highway-env's own pandas ``KinematicObservation`` of every controlled vehicle (reference)."""
        return self.stock_observation_type.observe()

    # --- scene -------------------------------------------------------------------------------
    def _create_road(self) -> None:
        network = RoadNetwork.straight_road_network(
            self.config["lanes_count"], length=self.config["road_length"], speed_limit=self.config["speed_limit"]
        )
        road_class = FastRoad if self.config["simulation"] == "fast" else Road
        self.road = road_class(
            network=network, np_random=self.np_random, record_history=self.config["show_trajectories"]
        )

    def _create_vehicles(self) -> None:
        """Stock highway-v0 placement; random initial speeds; a shuffled B-GAP driver mix."""
        drivers = driver_mix(
            self.config["vehicles_count"], self.config["aggressive_ratio"], self.config["very_aggressive_share"]
        )
        drivers = [drivers[i] for i in self.np_random.permutation(len(drivers))]
        vehicle_class = self.action_type.vehicle_class
        if self.config["simulation"] == "fast":  # same classes on bit-identical fast code paths
            drivers = [fast_variant(d) for d in drivers]
            vehicle_class = fast_vehicle_factory(vehicle_class)
        per_controlled = utils.near_split(self.config["vehicles_count"], num_bins=self.config["controlled_vehicles"])
        self.controlled_vehicles = []
        for others in per_controlled:
            placed = Vehicle.create_random(
                self.road,
                speed=self._initial_speed(),
                lane_id=self.config["initial_lane_id"],
                spacing=self.config["ego_spacing"],
            )
            vehicle = vehicle_class(self.road, placed.position, placed.heading, placed.speed)
            self.controlled_vehicles.append(vehicle)
            self.road.vehicles.append(vehicle)
            for _ in range(others):
                driver = drivers.pop()
                human = driver.create_random(
                    self.road, speed=self._initial_speed(), spacing=1 / self.config["vehicles_density"]
                )
                human.randomize_behavior()
                self.road.vehicles.append(human)

    def _initial_speed(self) -> float:
        return float(self.np_random.uniform(*self.config["initial_speed_range"]))

    # --- reset and step -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        obs, info = super().reset(seed=seed, options=options)
        info["action"] = None  # highway-env puts an unseeded random sample here
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        joint = self._joint_action(action)
        self.time += 1 / self.config["policy_frequency"]
        self._simulate(joint)
        obs = self.observation_type.observe()
        agent_rewards = self.agent_rewards()
        terminated = self._is_terminated()
        truncated = self._is_truncated()
        info = self._info(obs, joint)
        info["agent_rewards"] = agent_rewards
        if self.render_mode == "human":
            self.render()
        return obs, float(agent_rewards.sum()), terminated, truncated, info

    def _joint_action(self, action: Any) -> tuple[int, ...]:
        n = self.config["controlled_vehicles"]
        arr = np.asarray(action)
        if arr.shape != (n,) or not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(
                f"action must be {n} integers in [0, {N_ACTIONS}) (MultiDiscrete([5]*{n})), got {action!r}"
            )
        if arr.min() < 0 or arr.max() >= N_ACTIONS:
            raise ValueError(f"action values must lie in [0, {N_ACTIONS}), got {arr.tolist()}")
        return tuple(int(a) for a in arr)

    # --- reward, termination, info ---------------------------------------------------------------
    def vehicle_reward(self, vehicle: Vehicle) -> float:
        """highway-env's normalised reward of ``vehicle`` (HighwayEnv._reward, for any vehicle)."""
        lanes = self.road.network.all_side_lanes(vehicle.lane_index)
        lane = vehicle.target_lane_index[2] if isinstance(vehicle, ControlledVehicle) else vehicle.lane_index[2]
        forward_speed = vehicle.speed * np.cos(vehicle.heading)
        scaled_speed = utils.lmap(forward_speed, self.config["reward_speed_range"], [0, 1])
        terms = {
            "collision_reward": float(vehicle.crashed),
            "right_lane_reward": lane / max(len(lanes) - 1, 1),
            "high_speed_reward": np.clip(scaled_speed, 0, 1),
            "on_road_reward": float(vehicle.on_road),
        }
        reward = sum(self.config.get(name, 0) * value for name, value in terms.items())
        if self.config["normalize_reward"]:
            best = self.config["high_speed_reward"] + self.config["right_lane_reward"]
            reward = utils.lmap(reward, [self.config["collision_reward"], best], [0, 1])
        return float(reward * terms["on_road_reward"])

    def agent_rewards(self) -> np.ndarray:
        """``(N,)`` reward r_i of every controlled vehicle; the step reward is their sum."""
        return np.array([self.vehicle_reward(v) for v in self.controlled_vehicles], dtype=np.float64)

    def _is_terminated(self) -> bool:
        """The episode ends when any controlled vehicle crashes (or leaves the road, if configured).

        With ``termination="first"`` only the first controlled vehicle counts, as in the authors' code
        (its ``_is_terminal`` tests ``self.vehicle.crashed``); crashed AVs then stay on the road, stopping.
        """
        ending = self.controlled_vehicles if self.config["termination"] == "any" else self.controlled_vehicles[:1]
        offroad = self.config["offroad_terminal"] and any(not v.on_road for v in ending)
        return bool(any(v.crashed for v in ending) or offroad)

    def action_mask(self) -> np.ndarray:
        """``(N, 5)`` bool: which meta-actions are available to each controlled vehicle now."""
        mask = np.zeros((len(self.controlled_vehicles), N_ACTIONS), dtype=bool)
        for i, agent_action in enumerate(self.action_type.agents_action_types):
            mask[i, agent_action.get_available_actions()] = True
        return mask

    def _info(self, obs: np.ndarray, action: Any = None) -> dict:
        return {
            "speeds": np.array([v.speed for v in self.controlled_vehicles], dtype=np.float64),
            "crashed": np.array([v.crashed for v in self.controlled_vehicles], dtype=bool),
            "action_mask": self.action_mask(),
            "action": action,
        }


def _require_int(config: dict, name: str, minimum: int) -> None:
    value = config[name]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
