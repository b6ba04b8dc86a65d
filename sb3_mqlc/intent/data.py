"""Trajectory data for training and evaluating predictors: :class:`TrajectoryDataset`.

Every policy step t of every agent gives one sample: the ``(T_P, V, 2)`` history the env's
intention observation builds at t (in the predictor frame of :mod:`sb3_mqlc.intent.features`:
x relative to the ego's x at t, the road's y; the newcomer rule of
:mod:`sb3_mqlc.intent.history` included, so training sees exactly what the env feeds the
predictor), the ``(V,)`` presence mask, and the ``(V, 2)`` positions of the same vehicles at t + 1
(T_F = 1 policy step = 1 s), in the same frame. The last step of an episode has its target too.
:func:`sb3_mqlc.envs.trajectories.collect` records them from ``MultiAgentHighway-v0`` (imports
flow common <- intent <- envs: nothing here knows the env).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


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
