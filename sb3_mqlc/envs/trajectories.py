"""Trajectories of ``MultiAgentHighway-v0`` recorded for the intention predictors (:func:`collect`).

Every policy step t of every agent gives one sample of a :class:`~sb3_mqlc.intent.data.TrajectoryDataset`
(its docstring has the frame and the shapes).

Driving policy of the controlled vehicles (``policy="random_idle"``): at each step each AV keeps
IDLE with probability ``idle_prob`` (default 0.5), otherwise takes an action drawn uniformly from
its available ones (``info["action_mask"]``), from ``numpy.random.default_rng(seed)`` of the
episode; ``policy="random"`` is ``idle_prob=0``. Human drivers are the env's B-GAP mix. Episode
``i`` of a collection with base seed ``s`` is ``env.reset(seed=s + i)``.
"""

from __future__ import annotations

import numpy as np

from sb3_mqlc.envs.intention_observation import vehicle_key
from sb3_mqlc.envs.multi_agent_highway import MultiAgentHighwayEnv
from sb3_mqlc.intent.data import TrajectoryDataset

POLICIES = ("random_idle", "random")


def driving_action(rng: np.random.Generator, action_mask: np.ndarray, idle_prob: float) -> np.ndarray:
    """The collection policy: per AV, IDLE (1) with probability ``idle_prob``, else a uniform available action."""
    actions = np.empty(len(action_mask), dtype=np.int64)
    for i, available in enumerate(action_mask):
        choices = np.flatnonzero(available)
        actions[i] = 1 if rng.random() < idle_prob or len(choices) == 0 else rng.choice(choices)
    return actions


def collect(
    scenario: str = "normal",
    episodes: int = 10,
    seed: int = 0,
    policy: str = "random_idle",
    idle_prob: float = 0.5,
    config: dict | None = None,
    progress: bool = False,
) -> TrajectoryDataset:
    """Run ``episodes`` episodes (seeds ``seed .. seed + episodes - 1``) and record every agent-step.

    :param scenario: env scenario
    :param config: extra env config (``intention`` is set here)
    :param progress: show a progress bar over episodes
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown driving policy {policy!r}; choose one of {list(POLICIES)}")
    if int(episodes) < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes!r}")
    if policy == "random":
        idle_prob = 0.0
    if not 0.0 <= float(idle_prob) <= 1.0:
        raise ValueError(f"idle_prob must lie in [0, 1], got {idle_prob!r}")
    env = MultiAgentHighwayEnv(scenario, config={**(config or {}), "intention": "constant_velocity"})
    columns: dict[str, list] = {k: [] for k in ("history", "mask", "target", "episode", "step", "agent")}
    iterator = range(int(episodes))
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(iterator, desc=f"collect {scenario}", unit="episode")
    steps = 0
    for i in iterator:
        episode_seed = int(seed) + i
        rng = np.random.default_rng(episode_seed)
        _, info = env.reset(seed=episode_seed)
        done, t = False, 0
        while not done:
            inputs = env.observation_type.intention.last_inputs
            _, _, terminated, truncated, info = env.step(driving_action(rng, info["action_mask"], idle_prob))
            done = terminated or truncated
            now = {vehicle_key(env.road, v): np.asarray(v.position, dtype=np.float64) for v in env.road.vehicles}
            for agent, ids in enumerate(inputs.ids):
                target = np.zeros((inputs.mask.shape[1], 2))
                target[: len(ids)] = np.stack([now[vid] for vid in ids]) - inputs.origins[agent]
                columns["history"].append(inputs.history[agent])
                columns["mask"].append(inputs.mask[agent])
                columns["target"].append(target)
                columns["episode"].append(episode_seed)
                columns["step"].append(t)
                columns["agent"].append(agent)
            t += 1
        steps += t
    env.close()
    meta = {
        "scenario": scenario,
        "episodes": int(episodes),
        "seeds": [int(seed), int(seed) + int(episodes) - 1],
        "policy": policy,
        "idle_prob": float(idle_prob),
        "env_steps": steps,
        "config": config or {},
        "history_length": int(columns["history"][0].shape[0]),
        "horizon_steps": 1,
    }
    return TrajectoryDataset(
        np.stack(columns["history"]).astype(np.float32),
        np.stack(columns["mask"]),
        np.stack(columns["target"]).astype(np.float32),
        np.array(columns["episode"], dtype=np.int64),
        np.array(columns["step"], dtype=np.int64),
        np.array(columns["agent"], dtype=np.int64),
        meta,
    )
