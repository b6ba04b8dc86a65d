"""The Random baseline (Table 5's first row): uniformly random actions for every agent.

:class:`RandomAgent` has the small part of SB3's model interface the experiments use (``learn``
is a no-op, ``predict``, ``save`` / ``load``), so the runner treats it like any other row.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sb3_mqlc.common.joint_actions import N_ACTIONS

if TYPE_CHECKING:  # typing.Self needs Python 3.11; only the type checker reads it
    from typing_extensions import Self


class ScriptedAgent:
    """What every untrained row shares: no-op ``learn``, the batch shape of ``predict``, JSON
    ``save`` / ``load`` of the constructor arguments (:meth:`_settings`).
    """

    n_agents: int
    num_timesteps: int = 0

    def learn(self, total_timesteps: int = 0, callback: Any = None, **_: Any) -> ScriptedAgent:
        """Nothing to learn; returns self."""
        return self

    def _joint_shape(self, observation: np.ndarray) -> tuple[int, ...]:
        """``(N,)`` for one joint ``(N, V, F)`` observation, ``(B, N)`` for a batch of them."""
        obs = np.asarray(observation)
        return (*(obs.shape[:-3] if obs.ndim >= 3 else ()), self.n_agents)

    def _settings(self) -> dict[str, Any]:
        raise NotImplementedError

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self._settings()))

    @classmethod
    def load(cls, path: str | Path, **_: Any) -> Self:
        return cls(**json.loads(Path(path).read_text()))


class RandomAgent(ScriptedAgent):
    """Uniformly random joint actions, ``(N,)`` from a ``(N, V, F)`` observation (seeded).

    :param n_agents: N, the number of controlled vehicles
    :param n_actions: actions per agent (5)
    :param seed: seed of the action RNG
    """

    def __init__(self, n_agents: int, n_actions: int = N_ACTIONS, seed: int = 0) -> None:
        if n_agents < 1 or n_actions < 1:
            raise ValueError(f"n_agents and n_actions must be >= 1, got {n_agents}, {n_actions}")
        self.n_agents, self.n_actions, self.seed = int(n_agents), int(n_actions), int(seed)
        self.rng = np.random.default_rng(seed)
        self.num_timesteps = 0

    @classmethod
    def from_env(cls, env: Any, seed: int = 0) -> RandomAgent:
        """A RandomAgent for a joint env or VecEnv (``MultiDiscrete([A] * N)`` actions)."""
        nvec = np.asarray(env.action_space.nvec)
        return cls(int(nvec.size), int(nvec[0]), seed)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """Random actions, ``(N,)`` for one joint observation, ``(B, N)`` for a batch."""
        return self.rng.integers(0, self.n_actions, size=self._joint_shape(observation)), None

    def _settings(self) -> dict[str, Any]:
        return {"n_agents": self.n_agents, "n_actions": self.n_actions, "seed": self.seed}
