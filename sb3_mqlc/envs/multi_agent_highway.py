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
from highway_env.envs.common.action import DiscreteMetaAction, MultiAgentAction
from highway_env.envs.highway_env import HighwayEnv
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.common.validation import check_choice
from sb3_mqlc.envs.behaviors import driver_mix
from sb3_mqlc.envs.compiled_sim import CompiledRoad, compiled_available, warn_fallback
from sb3_mqlc.envs.config import SIMULATIONS, check_joint_action, validate_env_config  # noqa: F401  (SIMULATIONS re-exported)
from sb3_mqlc.envs.fast_sim import FastRoad, fast_variant, fast_vehicle_factory
from sb3_mqlc.envs.intention_observation import IntentionKinematicsObservation
from sb3_mqlc.envs.observation import MultiAgentKinematicsObservation
from sb3_mqlc.envs.presets import PRESETS, resolve_config
from sb3_mqlc.intent.weights import resolve_predictor

TERMINATIONS = ("any", "first")
"""``config["termination"]``: any AV's crash ends the episode, or only the first AV's (the authors' code)."""


class MultiAgentHighwayEnv(HighwayEnv):
    """Multi-agent highway with per-agent rewards and an any-crash end.

    :param scenario: ``"sparse"``, ``"normal"`` or ``"dense"`` (Table 4 of the paper)
    :param config: overrides of :meth:`default_config`; unknown keys raise ``ValueError``;
        ``"preset"`` (``"default"``, ``"paper"``, ``"paper-literal"``: :mod:`sb3_mqlc.envs.presets`)
        is expanded first
    :param render_mode: ``None`` or ``"rgb_array"`` (headless) or ``"human"``
    """

    render_modes = ("human", "rgb_array")
    metadata = {"render_modes": list(render_modes), "render_fps": 2}

    def __init__(self, scenario: str = "normal", config: dict | None = None, render_mode: str | None = None) -> None:
        if not isinstance(scenario, str):
            raise TypeError(f"scenario must be a string (sparse, normal or dense), got {scenario!r}")
        if config is not None and not isinstance(config, dict):
            raise TypeError(f"config must be a dict of overrides or None, got {config!r} ({type(config).__name__})")
        if render_mode is not None and render_mode not in self.render_modes:
            raise ValueError(f"render_mode must be None or one of {list(self.render_modes)}, got {render_mode!r}")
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
                "simulation": "compiled",  # "compiled" (compiled_sim) | "fast" (fast_sim) | "reference" (stock)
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
        """Raise ``TypeError`` / ``ValueError`` naming the first bad field of ``config`` and what is
        allowed (:func:`sb3_mqlc.envs.config.validate_env_config`)."""
        validate_env_config(config, cls.default_config())
        full = {**cls.default_config(), **config}
        check_choice("termination", full["termination"], TERMINATIONS)
        check_choice("preset", full["preset"], PRESETS)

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
        road_class = {"compiled": CompiledRoad, "fast": FastRoad, "reference": Road}[self.simulation]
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
        if self.simulation == "fast":  # same classes on bit-identical fast code paths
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

    @property
    def simulation(self) -> str:
        """The simulation that runs: ``config["simulation"]``, or ``"fast"`` where the compiled core
        is unavailable on this machine (Numba missing or a primitive differing; a warning says so)."""
        mode = self.config["simulation"]
        if mode == "compiled":
            ok, reason = compiled_available()
            if not ok:
                warn_fallback(reason)
                return "fast"
        return mode

    def _initial_speed(self) -> float:
        return float(self.np_random.uniform(*self.config["initial_speed_range"]))

    # --- reset and step -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        obs, info = super().reset(seed=seed, options=options)
        info["action"] = None  # highway-env puts an unseeded random sample here
        self._hand_out()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """highway-env's ``AbstractEnv.step`` on the validated joint action (hooks below)."""
        result = super().step(self._joint_action(action))
        self._hand_out()
        return result

    def _hand_out(self) -> None:
        """The vehicle objects may be read or edited now: the compiled core rereads them at the next step."""
        if isinstance(self.road, CompiledRoad):
            self.road.fresh = False

    @property
    def _arrays_fresh(self) -> bool:
        return isinstance(self.road, CompiledRoad) and self.road.fresh

    def _reset(self) -> None:
        super()._reset()
        self._agent_rewards: np.ndarray | None = None
        if isinstance(self.road, CompiledRoad):
            self.road.pack(self.controlled_vehicles)

    def _simulate(self, action: Any = None) -> None:
        """``AbstractEnv._simulate``: meta-actions at the first frame of a policy step, then the substeps."""
        if not isinstance(self.road, CompiledRoad):
            return super()._simulate(action)
        if not self.road.fresh:
            self.road.refresh()
        frames = int(self.config["simulation_frequency"] // self.config["policy_frequency"])
        dt = 1 / self.config["simulation_frequency"]
        rendering = self.viewer is not None and bool(getattr(self, "enable_auto_render", False))

        def after_frame(frame: int) -> None:
            if frame < frames - 1:  # the last frame is rendered through env.render() as usual
                self._automatic_rendering()

        first = (-self.steps) % frames  # frames until the next policy-step boundary
        if first:
            self.road.simulate(first, dt, after_frame if rendering else None)
        if action is not None and not self.config["manual_control"]:
            agents = getattr(self.action_type, "agents_action_types", [])
            if type(self.action_type) is MultiAgentAction and all(type(a) is DiscreteMetaAction for a in agents):
                self.road.meta_actions([agent.actions[int(a)] for agent, a in zip(agents, action)])
            else:
                self.action_type.act(action)
                self.road.pull_targets()
        self.road.simulate(frames - first, dt, after_frame if rendering else None)
        self.steps += frames
        self.enable_auto_render = False

    def _joint_action(self, action: Any) -> tuple[int, ...]:
        return check_joint_action(action, self.config["controlled_vehicles"], N_ACTIONS)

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
        if self._arrays_fresh:
            return self.road.rewards(self.config)[0][0]
        return np.array([self.vehicle_reward(v) for v in self.controlled_vehicles], dtype=np.float64)

    def _reward(self, action: Any) -> float:
        """The step reward: the sum of the agents' rewards (kept for ``info["agent_rewards"]``)."""
        rewards = self._agent_rewards = self.agent_rewards()
        return float(rewards.sum())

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
        agents = self.action_type.agents_action_types
        if self._arrays_fresh and all(type(a) is DiscreteMetaAction for a in agents):
            return self.road.masks(agents[0].lateral, agents[0].longitudinal)[0]
        mask = np.zeros((len(self.controlled_vehicles), N_ACTIONS), dtype=bool)
        for i, agent_action in enumerate(self.action_type.agents_action_types):
            mask[i, agent_action.get_available_actions()] = True
        return mask

    def _info(self, obs: np.ndarray, action: Any = None) -> dict:
        info = {
            "speeds": np.array([v.speed for v in self.controlled_vehicles], dtype=np.float64),
            "crashed": np.array([v.crashed for v in self.controlled_vehicles], dtype=bool),
            "action_mask": self.action_mask(),
            "action": action,
        }
        if getattr(self, "_agent_rewards", None) is not None:  # after _reward, as in intersection_env
            info["agent_rewards"], self._agent_rewards = self._agent_rewards, None
        return info
