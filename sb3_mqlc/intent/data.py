"""Trajectory data from ``MultiAgentHighway-v0`` for training and evaluating predictors.

Every policy step t of every agent gives one sample: the ``(T_P, V, 2)`` history the env's
intention observation builds at t (in the predictor frame of :mod:`sb3_mqlc.intent.features`:
x relative to the ego's x at t, the road's y; the newcomer rule of
:mod:`sb3_mqlc.intent.history` included, so training sees exactly what the env feeds the
predictor), the ``(V,)`` presence mask, and the ``(V, 2)`` positions of the same vehicles at t + 1
(T_F = 1 policy step = 1 s), in the same frame. The last step of an episode has its target too.

Driving policy of the controlled vehicles (``policy="random_idle"``): at each step each AV keeps
IDLE with probability ``idle_prob`` (default 0.5), otherwise takes an action drawn uniformly from
its available ones (``info["action_mask"]``), from ``numpy.random.default_rng(seed)`` of the
episode; ``policy="random"`` is ``idle_prob=0``. Human drivers are the env's B-GAP mix. Episode
``i`` of a collection with base seed ``s`` is ``env.reset(seed=s + i)``. This module imports the
env lazily (imports flow common <- intent <- envs).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

POLICIES = ("random_idle", "random")


@dataclass
class TrajectoryDataset:
    """Samples ``history (S, T_P, V, 2)`` [m], ``mask (S, V)``, ``target (S, V, 2)`` [m], with the
    episode seed, step and agent of each, plus ``meta`` (scenario, policy, seeds, ...)."""

    history: np.ndarray
    mask: np.ndarray
    target: np.ndarray
    episode: np.ndarray
    step: np.ndarray
    agent: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.history)

    @property
    def episodes(self) -> np.ndarray:
        return np.unique(self.episode)

    def subset(self, index: np.ndarray) -> TrajectoryDataset:
        return TrajectoryDataset(
            self.history[index],
            self.mask[index],
            self.target[index],
            self.episode[index],
            self.step[index],
            self.agent[index],
            dict(self.meta),
        )

    def split_episodes(self, fraction: float, seed: int = 0) -> tuple[TrajectoryDataset, TrajectoryDataset]:
        """(rest, held-out) with about ``fraction`` of the episodes held out (at least one)."""
        episodes = self.episodes
        rng = np.random.default_rng(seed)
        held = rng.choice(episodes, size=max(1, int(round(fraction * len(episodes)))), replace=False)
        inside = np.isin(self.episode, held)
        return self.subset(~inside), self.subset(inside)

    @classmethod
    def concatenate(cls, parts: list[TrajectoryDataset]) -> TrajectoryDataset:
        """One dataset of ``parts``; episodes are renumbered ``part * 10**6 + episode`` to stay distinct."""
        if not parts:
            raise ValueError("no datasets to concatenate")
        cat = np.concatenate
        episode = cat([p.episode.astype(np.int64) + i * 10**6 for i, p in enumerate(parts)])
        meta = {"parts": [p.meta for p in parts]}
        return cls(
            cat([p.history for p in parts]),
            cat([p.mask for p in parts]),
            cat([p.target for p in parts]),
            episode,
            cat([p.step for p in parts]),
            cat([p.agent for p in parts]),
            meta,
        )

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(
            path,
            history=self.history,
            mask=self.mask,
            target=self.target,
            episode=self.episode,
            step=self.step,
            agent=self.agent,
            meta=np.array(json.dumps(self.meta)),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> TrajectoryDataset:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"trajectory data file {str(path)!r} does not exist")
        try:
            with np.load(path, allow_pickle=False) as f:
                return cls(
                    f["history"],
                    f["mask"],
                    f["target"],
                    f["episode"],
                    f["step"],
                    f["agent"],
                    json.loads(str(f["meta"])),
                )
        except (KeyError, ValueError, OSError) as exc:
            raise ValueError(f"{str(path)!r} is not an sb3_mqlc trajectory data file: {exc}") from exc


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
    from sb3_mqlc.envs.intention_observation import vehicle_key  # lazy: intent must not need envs
    from sb3_mqlc.envs.multi_agent_highway import MultiAgentHighwayEnv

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
