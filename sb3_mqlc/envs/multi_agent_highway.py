"""``MultiAgentHighway-v0``: N controlled vehicles on a highway of B-GAP human drivers.

A subclass of highway-env's :class:`HighwayEnv` that scores and terminates on every controlled
vehicle (stock highway-v0 looks only at the first) and returns one ``Box(N, V, F)`` observation
(stock returns a ``Tuple``, which SB3 rejects). See ``docs/env.md``.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from gymnasium import spaces
from highway_env import utils
from highway_env.envs.common.action import DiscreteMetaAction, MultiAgentAction
from highway_env.envs.highway_env import HighwayEnv
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.kinematics import Vehicle

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.common.validation import check_choice
from sb3_mqlc.envs import terms
from sb3_mqlc.envs.behaviors import driver_mix
from sb3_mqlc.envs.compiled import CompiledRoad, action_codes, compiled_available
from sb3_mqlc.envs.compiled.objects import lane_table, pack_vehicles
from sb3_mqlc.envs.config import SIMULATIONS, check_joint_action, validate_env_config  # noqa: F401  (SIMULATIONS re-exported)
from sb3_mqlc.envs.intention_observation import IntentionKinematicsObservation
from sb3_mqlc.envs.observation import MultiAgentKinematicsObservation
from sb3_mqlc.envs.placement import random_placement
from sb3_mqlc.envs.presets import PRESETS, resolve_config
from sb3_mqlc.envs.terms import TERMINATIONS, State
from sb3_mqlc.intent.weights import resolve_predictor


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
                "simulation": "compiled",  # "compiled" (sb3_mqlc.envs.compiled) | "reference" (highway-env's code)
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
        road_class = {"compiled": CompiledRoad, "reference": Road}[self.simulation]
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
        per_controlled = utils.near_split(self.config["vehicles_count"], num_bins=self.config["controlled_vehicles"])
        self.controlled_vehicles = []
        self._farthest_x: float | None = None
        for others in per_controlled:
            speed = self._initial_speed()
            vehicle = self._place(
                vehicle_class, speed, self.config["initial_lane_id"], self.config["ego_spacing"], True
            )
            self.controlled_vehicles.append(vehicle)
            self._add(vehicle)
            for _ in range(others):
                driver = drivers.pop()
                human = self._place(driver, self._initial_speed(), None, 1 / self.config["vehicles_density"])
                human.randomize_behavior()
                self._add(human)

    def _place(
        self, vehicle_class: Any, speed: float, lane_id: int | None, spacing: float, agent: bool = False
    ) -> Vehicle:
        """A vehicle placed as ``Vehicle.create_random`` places it (highway-env's own code in ``reference``,
        the same numbers without its O(n) scan otherwise: :mod:`sb3_mqlc.envs.placement`)."""
        if not isinstance(self.road, CompiledRoad):
            if agent:  # highway-v0's way: placed as a Vehicle, then built as the agent's class
                placed = Vehicle.create_random(self.road, speed=speed, lane_id=lane_id, spacing=spacing)
                return vehicle_class(self.road, placed.position, placed.heading, placed.speed)
            return vehicle_class.create_random(self.road, speed=speed, lane_id=lane_id, spacing=spacing)
        position, heading, speed = random_placement(self.road, speed, lane_id, spacing, self._farthest_x)
        return vehicle_class(self.road, position, heading, speed)

    def _add(self, vehicle: Vehicle) -> None:
        self.road.vehicles.append(vehicle)
        x = float(vehicle.position[0])
        self._farthest_x = x if self._farthest_x is None or x > self._farthest_x else self._farthest_x

    @property
    def simulation(self) -> str:
        """The simulation that runs: ``config["simulation"]``, or ``"reference"`` where the compiled core
        is not exact on this machine (a primitive differing from NumPy's; a warning says so)."""
        mode = self.config["simulation"]
        if mode == "compiled":
            ok, reason = compiled_available()
            if not ok:
                warn_fallback(reason)
                return "reference"
        return mode

    def _initial_speed(self) -> float:
        return float(self.np_random.uniform(*self.config["initial_speed_range"]))

    # --- reset and step -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        obs, info = super().reset(seed=seed, options=options)
        info["action"] = None  # highway-env puts an unseeded random sample here
        return obs, info

    def _reset(self) -> None:
        super()._reset()
        if isinstance(self.road, CompiledRoad):
            self.road.pack(self.controlled_vehicles)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """highway-env's ``AbstractEnv.step`` on the validated joint action, every term read from one
        :class:`~sb3_mqlc.envs.terms.State` (the compiled core's arrays, or the objects packed once)."""
        joint = self._joint_action(action)
        if self.road is None or self.vehicle is None:
            raise NotImplementedError("The road and vehicle must be initialized in the environment implementation")
        self.time += 1 / self.config["policy_frequency"]
        self._simulate(joint)
        state = self._state(refresh=False)  # the arrays were just synced with the objects
        obs = self.observation_type.observe(state)
        rewards = terms.agent_rewards(state, self.config)[0]
        terminated = bool(terms.terminated(state, self.config)[0])
        truncated = self._is_truncated()
        info = self._state_info(state, joint, rewards)
        if self.render_mode == "human":
            self.render()
        return obs, float(rewards.sum()), terminated, truncated, info

    def _simulate(self, action: Any = None) -> None:
        """``AbstractEnv._simulate``: meta-actions at the first frame of a policy step, then the substeps."""
        if not isinstance(self.road, CompiledRoad):
            return super()._simulate(action)
        self.road.refresh()  # the objects may have been read or edited since the last step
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
            self._meta_actions(action)
        self.road.simulate(frames - first, dt, after_frame if rendering else None)
        self.steps += frames
        self.enable_auto_render = False

    def _meta_actions(self, action: Any) -> None:
        agents = getattr(self.action_type, "agents_action_types", [])
        if type(self.action_type) is MultiAgentAction and all(type(a) is DiscreteMetaAction for a in agents):
            codes, speeds = self.agent_tables()
            self.road.meta_actions(codes[np.arange(len(agents)), np.asarray(action)], speeds)
        else:  # other action types: highway-env's own act on the objects, then reread them
            self.road.sync()
            self.action_type.act(action)
            self.road.refresh()

    def agent_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N, A)``: the meta-action code (``compiled.META_ACTION_CODES``) of each agent's action index;
        ``(N, S)``: each agent's target speeds. Built once per action type (at reset)."""
        if getattr(self, "_agent_tables_of", (None,))[0] is not self.action_type:
            sizes = {v.target_speeds.size for v in self.controlled_vehicles}
            if len(sizes) != 1:
                raise ValueError(f"the agents' target_speeds must have one size, got sizes {sorted(sizes)}")
            codes = np.stack([action_codes(agent.actions) for agent in self.action_type.agents_action_types])
            speeds = np.stack([np.asarray(v.target_speeds, dtype=np.float64) for v in self.controlled_vehicles])
            self._agent_tables_of = (self.action_type, codes, speeds)
        return self._agent_tables_of[1], self._agent_tables_of[2]

    def _joint_action(self, action: Any) -> tuple[int, ...]:
        return check_joint_action(action, self.config["controlled_vehicles"], N_ACTIONS)

    # --- the env terms (sb3_mqlc.envs.terms) -------------------------------------------------------
    def state(self) -> State:
        """The current state of the road as arrays (:class:`~sb3_mqlc.envs.terms.State`, one env), read
        from the vehicle objects (edits to them count)."""
        return self._state(refresh=True)

    def _state(self, refresh: bool) -> State:
        road = self.road
        if isinstance(road, CompiledRoad):
            if refresh:
                road.refresh()
            return State(road.records, road.lanes, road.simulation.starts, road.agents)
        vehicles = list(road.vehicles)  # reference: the objects packed into records, once per call
        records = pack_vehicles(vehicles, simulated=False)
        position = {id(v): n for n, v in enumerate(vehicles)}
        agents = np.array([[position[id(v)] for v in self.controlled_vehicles]], dtype=np.int64).reshape(1, -1)
        return State(records, lane_table(road)[1], np.array([0, len(vehicles)], dtype=np.int64), agents)

    def agent_rewards(self) -> np.ndarray:
        """``(N,)`` reward r_i of every controlled vehicle (:func:`~sb3_mqlc.envs.terms.agent_rewards`);
        the step reward is their sum."""
        return terms.agent_rewards(self.state(), self.config)[0]

    def _reward(self, action: Any) -> float:
        """The step reward: the sum of the agents' rewards."""
        return float(self.agent_rewards().sum())

    def _is_terminated(self) -> bool:
        """The episode ends when any controlled vehicle crashes (or leaves the road, if configured).

        With ``termination="first"`` only the first controlled vehicle counts, as in the authors' code
        (its ``_is_terminal`` tests ``self.vehicle.crashed``); crashed AVs then stay on the road, stopping.
        """
        return bool(terms.terminated(self.state(), self.config)[0])

    def action_mask(self) -> np.ndarray:
        """``(N, 5)`` bool: which meta-actions are available to each controlled vehicle now."""
        return self._action_mask(self.state())

    def _action_mask(self, state: State) -> np.ndarray:
        agents = self.action_type.agents_action_types
        if all(type(a) is DiscreteMetaAction for a in agents):
            n_speeds = self.agent_tables()[1].shape[1]
            return terms.action_masks(state, n_speeds, agents[0].lateral, agents[0].longitudinal)[0]
        mask = np.zeros((len(self.controlled_vehicles), N_ACTIONS), dtype=bool)
        for i, agent_action in enumerate(agents):
            mask[i, agent_action.get_available_actions()] = True
        return mask

    def _state_info(self, state: State, action: Any, rewards: np.ndarray | None) -> dict:
        speeds, crashed = terms.agent_infos(state)
        info = {"speeds": speeds[0].astype(np.float64), "crashed": crashed[0], "action_mask": self._action_mask(state),
                "action": action}  # fmt: skip
        if rewards is not None:
            info["agent_rewards"] = rewards
        return info

    def _info(self, obs: np.ndarray, action: Any = None) -> dict:
        """The info of a reset (highway-env's ``reset`` calls it; a step builds its own, with the rewards)."""
        return self._state_info(self.state(), action, None)


def warn_fallback(reason: str) -> None:
    """Say once per reason that ``simulation="compiled"`` runs highway-env's own code instead."""
    if reason not in _WARNED:
        _WARNED.add(reason)
        warnings.warn(f"simulation='compiled' falls back to 'reference': {reason}", RuntimeWarning, stacklevel=3)


_WARNED: set[str] = set()
