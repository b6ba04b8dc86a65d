"""Per-agent trajectory histories, tracked by vehicle identity.

Each controlled vehicle (agent) remembers the positions of the vehicles *it* has observed over the
last ``T_P`` policy steps, keyed by a vehicle identity (any hashable: the env uses
:func:`~sb3_mqlc.envs.intention_observation.vehicle_key`, which survives pickling).
Agents never share memory, and :meth:`AgentHistories.clear` (called on every env reset) forgets
everything.

Frames and the newcomer rule
----------------------------
A history is ``T_P`` frames, one per policy step, oldest first, the last frame being *now*.
A vehicle's known frames are the contiguous run of steps, ending now, during which the agent
observed it: a vehicle that leaves the observed set is forgotten, and when it comes back it is a
newcomer again. Frames older than its run are filled from the oldest state of the run (for a
newcomer, its current state) by constant-velocity back-extrapolation::

    p[t0 - j] = p[t0] - j * dt * v[t0],   j = 1, 2, ...

where ``t0`` is the oldest observed step, ``v`` the vehicle's velocity [m/s] observed then and
``dt`` the policy period [s]. A newcomer therefore looks like a vehicle that has been driving at its
current velocity (so a constant-velocity predictor extrapolates it exactly as ``p + T_F * v``),
rather than one that has been standing still.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Sequence

import numpy as np


class AgentHistory:
    """The trajectory memory of one agent.

    :param history_length: T_P, the number of frames of a history (>= 1)
    :param dt: the period between frames [s] (the policy period)
    """

    def __init__(self, history_length: int = 3, dt: float = 1.0) -> None:
        if int(history_length) < 1:
            raise ValueError(f"history_length must be an integer >= 1, got {history_length!r}")
        if not float(dt) > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        self.history_length = int(history_length)
        self.dt = float(dt)
        self.clear()

    def clear(self) -> None:
        """Forget every vehicle (a new episode)."""
        self._tracks: dict[Hashable, deque] = {}
        self.step: int | None = None

    def __contains__(self, vehicle_id: Hashable) -> bool:
        return vehicle_id in self._tracks

    def __len__(self) -> int:
        return len(self._tracks)

    def known_frames(self, vehicle_id: Hashable) -> int:
        """How many frames of ``vehicle_id`` were observed (not filled); 0 if unknown."""
        track = self._tracks.get(vehicle_id)
        return 0 if track is None else len(track)

    def update(self, step: int, ids: Sequence[Hashable], positions: np.ndarray, velocities: np.ndarray) -> None:
        """Record what the agent observes at policy step ``step``.

        :param step: the policy step index (0 at reset). The same step again replaces that frame
            (observing twice is harmless); an earlier step starts a new episode; a skipped step
            breaks every run.
        :param ids: identities of the observed vehicles, ``(k,)``
        :param positions: their positions ``(k, 2)`` [m], in a fixed world frame
        :param velocities: their velocities ``(k, 2)`` [m/s]
        """
        step = int(step)
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
        if len(ids) != len(positions) or len(ids) != len(velocities):
            raise ValueError(
                f"ids, positions and velocities disagree: {len(ids)}, {len(positions)}, {len(velocities)} rows"
            )
        if self.step is not None and step < self.step:
            self.clear()
        replace = self.step == step
        contiguous = self.step is not None and step == self.step + 1
        tracks: dict[Hashable, deque] = {}
        for vid, pos, vel in zip(ids, positions, velocities):
            track = self._tracks.get(vid)
            if track is not None and replace:
                track.pop()
            elif track is not None and not contiguous:
                track = None
            if track is None:
                track = deque(maxlen=self.history_length)
            track.append((pos.copy(), vel.copy()))
            tracks[vid] = track
        self._tracks = tracks
        self.step = step

    def history(self, ids: Sequence[Hashable]) -> np.ndarray:
        """``(T_P, k, 2)`` positions [m] of ``ids`` (all observed at the last update), oldest first."""
        out = np.zeros((self.history_length, len(ids), 2))
        for col, vid in enumerate(ids):
            track = self._tracks.get(vid)
            if track is None:
                raise KeyError(f"vehicle {vid!r} was not observed at step {self.step}")
            known = len(track)
            for row, (pos, _) in enumerate(track):
                out[self.history_length - known + row, col] = pos
            oldest_pos, oldest_vel = track[0]
            for j in range(1, self.history_length - known + 1):
                out[self.history_length - known - j, col] = oldest_pos - j * self.dt * oldest_vel
        return out


class AgentHistories:
    """One :class:`AgentHistory` per agent (no memory shared between agents).

    :param agents: N, the number of agents
    :param history_length: T_P
    :param dt: the policy period [s]
    """

    def __init__(self, agents: int, history_length: int = 3, dt: float = 1.0) -> None:
        self.agents = [AgentHistory(history_length, dt) for _ in range(int(agents))]

    def __getitem__(self, agent: int) -> AgentHistory:
        return self.agents[agent]

    def __len__(self) -> int:
        return len(self.agents)

    def clear(self) -> None:
        for agent in self.agents:
            agent.clear()
