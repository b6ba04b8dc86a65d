"""A batched SB3 VecEnv: K ``MultiAgentHighway-v0`` envs in one set of arrays, one compiled core.

Each env keeps its own :class:`~sb3_mqlc.envs.multi_agent_highway.MultiAgentHighwayEnv` for
highway-env's placement at reset (Python) and for looking at it (``get_attr``, ``env_method``,
``render`` sync its vehicle objects first). Between resets, the vehicles of all K envs live in
the arrays of one :class:`~sb3_mqlc.envs.compiled.Simulation`, and every substep of every env runs
in the same compiled calls: per-call overhead is paid once per batch, not once per env. Every
term (observation, rewards, termination, masks) comes from :mod:`sb3_mqlc.envs.terms`, as the
single env's do. No processes, no pickling.

It follows :class:`~stable_baselines3.common.vec_env.DummyVecEnv` of K single envs exactly: env
``k`` is seeded ``seed + k`` at the first reset (:meth:`seed`), ends its episode on a crash
(``config["termination"]``) or the time limit, and is then reset (auto-reset) with
``terminal_observation`` and ``TimeLimit.truncated`` in its info; observations (with intention
too), rewards, dones and infos are the same numbers (``tests/envs/test_batched.py``), and like a
``Monitor`` it puts ``info["episode"]`` (return, length, time) into the info of each episode's last step.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from highway_env.envs.common.action import DiscreteMetaAction, MultiAgentAction
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from sb3_mqlc.common.joint_actions import N_ACTIONS
from sb3_mqlc.envs import terms
from sb3_mqlc.envs.compiled import Simulation, compiled_available
from sb3_mqlc.envs.compiled.layout import allocate
from sb3_mqlc.envs.compiled.objects import sync_vehicles
from sb3_mqlc.envs.multi_agent_highway import MultiAgentHighwayEnv


class BatchedHighwayVecEnv(VecEnv):
    """K joint ``MultiAgentHighway-v0`` envs stepped together by the compiled core.

    :param scenario: ``"sparse"``, ``"normal"`` or ``"dense"``
    :param n_envs: K
    :param config: env config overrides (as for :class:`MultiAgentHighwayEnv`); ``simulation``
        must be ``"compiled"`` (the default), ``show_trajectories`` and ``manual_control`` off
        (``ValueError``: use ``DummyVecEnv``); ``termination`` and ``intention`` are honoured as by
        the single env
    :param seed: env ``k`` is reset with ``seed + k`` at the first :meth:`reset` (``None``: unseeded)
    """

    def __init__(self, scenario: str = "normal", n_envs: int = 1, config: dict | None = None, seed: int | None = None):
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
        config = dict(config or {})
        ok, reason = compiled_available()
        if not ok:
            raise RuntimeError(f"BatchedHighwayVecEnv needs the compiled simulation, unavailable here: {reason}")
        self.envs = [MultiAgentHighwayEnv(scenario, config=config) for _ in range(int(n_envs))]
        env = self.envs[0]
        for key, allowed in (("simulation", "compiled"), ("show_trajectories", False), ("manual_control", False)):
            if env.config[key] != allowed:
                raise ValueError(
                    f"BatchedHighwayVecEnv needs config[{key!r}] = {allowed!r}, got {env.config[key]!r}; "
                    "use vec_env_cls=DummyVecEnv for this config"
                )
        agents = env.action_type.agents_action_types
        if type(env.action_type) is not MultiAgentAction or any(type(a) is not DiscreteMetaAction for a in agents):
            raise TypeError(f"BatchedHighwayVecEnv needs MultiAgentAction of DiscreteMetaAction, got {env.action_type}")
        self._stale: set[int] = set()
        super().__init__(int(n_envs), env.observation_space, env.action_space)
        self.n_agents = env.config["controlled_vehicles"]
        self.frames = int(env.config["simulation_frequency"] // env.config["policy_frequency"])
        self.dt = 1 / env.config["simulation_frequency"]
        self.m = env.config["controlled_vehicles"] + env.config["vehicles_count"]
        self._seeds = [None if seed is None else seed + k for k in range(self.num_envs)]
        if seed is not None:  # as make_vec_env
            for k, sub in enumerate(self.envs):
                sub.action_space.seed(seed + k)
        self._actions: np.ndarray | None = None
        self._built = False
        self._episode_rewards: list[list[float]] = [[] for _ in range(self.num_envs)]
        self._episode_start = [time.time()] * self.num_envs

    # --- batch arrays ------------------------------------------------------------------------------
    def _build(self) -> None:
        k, m = self.num_envs, self.m
        starts = np.arange(k + 1, dtype=np.int64) * m
        self.vehicles: list[Any] = [None] * (k * m)
        self.simulation = Simulation(allocate(k * m), self.envs[0].road.lanes, starts, self.vehicles)
        self.agents = np.zeros((k, self.n_agents), dtype=np.int64)
        self.codes = np.zeros((k, self.n_agents, 0), dtype=np.int64)  # each env's agent_tables(), set at reset
        self.target_speeds = np.zeros((k, self.n_agents, 0))
        self._built = True

    @property
    def state(self) -> terms.State:
        """The arrays of all K envs (:class:`~sb3_mqlc.envs.terms.State`)."""
        s = self.simulation
        return terms.State(s.vehicles, s.lanes, s.starts, self.agents)

    def _load(self, k: int) -> None:
        """Copy env ``k``'s freshly reset vehicles into its rows of the batch."""
        road = self.envs[k].road
        if len(road.packed) != self.m:
            raise ValueError(f"env {k} has {len(road.packed)} vehicles after reset, expected {self.m}")
        rows = slice(k * self.m, (k + 1) * self.m)
        records = self.simulation.vehicles
        records[rows] = road.records
        records["env"][rows] = k
        self.vehicles[rows] = road.packed
        self.agents[k] = road.agents[0] + k * self.m
        codes, speeds = self.envs[k].agent_tables()
        if self.codes.shape[1:] != codes.shape or self.target_speeds.shape[1:] != speeds.shape:
            self.codes = np.zeros((self.num_envs, *codes.shape), dtype=np.int64)
            self.target_speeds = np.zeros((self.num_envs, *speeds.shape))
        self.codes[k], self.target_speeds[k] = codes, speeds
        self._stale.discard(k)

    def _sync(self, indices: Sequence[int]) -> None:
        """Write the batch state of envs ``indices`` back into their vehicle objects."""
        records = self.simulation.vehicles
        for k in indices:
            if k in self._stale:
                rows = slice(k * self.m, (k + 1) * self.m)
                sync_vehicles(self.vehicles[rows], records[rows], self.envs[k].road.lane_list)
                self._stale.discard(k)

    # --- VecEnv API ------------------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        if not self._built:
            self._build()
        shape = (self.num_envs, *self.envs[0].observation_space.shape)
        obs = np.zeros(shape, dtype=self.observation_space.dtype)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        for k, env in enumerate(self.envs):
            options = {"options": self._options[k]} if self._options[k] else {}
            obs[k], self.reset_infos[k] = env.reset(seed=self._seeds[k], **options)
            self._load(k)
            self._episode_rewards[k], self._episode_start[k] = [], time.time()
        self.simulation.parameters_changed()  # the drivers' IDM exponents are drawn at reset
        self._seeds = [None] * self.num_envs
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        shape = (self.num_envs, self.n_agents)
        if actions.shape != shape or not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(f"actions must be {shape} integers in [0, {N_ACTIONS}), got shape {actions.shape}")
        if actions.size and (actions.min() < 0 or actions.max() >= N_ACTIONS):
            raise ValueError(f"action values must lie in [0, {N_ACTIONS}), got {actions.tolist()}")
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions, self._actions = self._actions, None
        codes = np.take_along_axis(self.codes, actions[..., None], axis=2)[..., 0]  # each agent's code table
        self.simulation.meta_actions(self.agents, codes, self.target_speeds)
        self.simulation.simulate(self.frames, self.dt)
        self._stale.update(range(self.num_envs))
        env0 = self.envs[0]
        for env in self.envs:
            env.time += 1 / env0.config["policy_frequency"]
            env.steps += self.frames
        state = self.state
        obs = self._observe(state)
        agent_rewards = terms.agent_rewards(state, env0.config)
        terminated = terms.terminated(state, env0.config)
        masks = terms.action_masks(state, self.target_speeds.shape[2], *self._mask_axes())
        speeds, crashed = terms.agent_infos(state)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = []
        for k, env in enumerate(self.envs):
            truncated = env._is_truncated()
            info = {
                "speeds": speeds[k].copy(),
                "crashed": crashed[k].copy(),
                "action_mask": masks[k],
                "action": tuple(int(a) for a in actions[k]),
                "agent_rewards": agent_rewards[k],
            }
            dones[k] = bool(terminated[k]) or truncated
            info["TimeLimit.truncated"] = bool(truncated and not terminated[k])
            infos.append(info)
        rewards = np.array([float(r.sum()) for r in agent_rewards])  # MultiAgentHighwayEnv._reward
        for k, reward in enumerate(rewards.tolist()):
            self._episode_rewards[k].append(reward)
        reset = np.flatnonzero(dones).tolist()
        for k in reset:
            infos[k]["terminal_observation"] = obs[k].copy()
            infos[k]["episode"] = self._episode_info(k)  # as SB3's Monitor records it
            obs[k], self.reset_infos[k] = self.envs[k].reset()  # as DummyVecEnv: no seed, no options
            self._load(k)
            self._episode_rewards[k], self._episode_start[k] = [], time.time()
        if reset:
            self.simulation.parameters_changed()
        return obs, rewards.astype(np.float32), dones, infos

    def _mask_axes(self) -> tuple[bool, bool]:
        agent = self.envs[0].action_type.agents_action_types[0]
        return agent.lateral, agent.longitudinal

    def _observe(self, state: terms.State) -> np.ndarray:
        observation_type = self.envs[0].observation_type
        if self.envs[0].config["intention"] is None:
            return observation_type.observe_batch(state)
        base, rows = terms.observation(state, observation_type.layout, self.envs[0].PERCEPTION_DISTANCE,
                                       observation_type.see_behind)  # fmt: skip
        kinematics = state.kinematics()
        return np.stack([env.observation_type.with_intention(state, base[k], rows[k], self.vehicles, kinematics)
                         for k, env in enumerate(self.envs)])  # fmt: skip

    def _episode_info(self, k: int) -> dict[str, float | int]:
        rewards = self._episode_rewards[k]
        return {"r": round(sum(rewards), 6), "l": len(rewards), "t": round(time.time() - self._episode_start[k], 6)}

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        self._sync(range(self.num_envs))
        return [env.render() for env in self.envs]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        self._sync(range(self.num_envs))
        return super().render(mode)

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of each env (its vehicle objects synced with the batch first)."""
        targets = self._indices(indices)
        self._sync(targets)
        return [getattr(self.envs[k], attr_name) for k in targets]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for k in self._indices(indices):
            setattr(self.envs[k], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list:
        """Call a method of each env (its vehicle objects synced first); do not step or reset them this way."""
        targets = self._indices(indices)
        self._sync(targets)
        return [getattr(self.envs[k], method_name)(*method_args, **method_kwargs) for k in targets]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """``True`` for SB3's ``Monitor`` (this VecEnv records its ``info["episode"]``), else ``False``."""
        return [wrapper_class is Monitor for _ in self._indices(indices)]


def warm_up() -> bool:
    """Compile (or load from Numba's on-disk cache) every kernel once; ``False`` where the core is unavailable.

    ``scripts/setup.sh`` calls it so that the first env of a fresh install does not pay the compile.
    """
    if not compiled_available()[0]:
        return False
    venv = BatchedHighwayVecEnv("sparse", 1, config={"duration": 2}, seed=0)
    venv.reset()
    venv.step(np.ones((1, venv.n_agents), dtype=np.int64))
    return True
