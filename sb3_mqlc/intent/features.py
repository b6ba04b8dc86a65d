"""The intention features ``pred_x, pred_y`` of the observation (the paper's Omega_I).

:class:`IntentionFeatures` holds every agent's :class:`~sb3_mqlc.intent.history.AgentHistory` and
a predictor. At each policy step the env hands it, per agent, the identities and world states of
the vehicles that agent observes (ego first, then the observation's rows in order); it updates
the histories, expresses them in the *predictor frame*, predicts every observed vehicle's
position T_F ahead, and returns the predictions relative to the ego's current position,
normalised with the observation's x and y ranges (and clipped to [-1, 1]); rows of absent
vehicles are 0. It knows nothing of the env.

The predictor frame is the road frame shifted longitudinally so that the ego's current x is 0:
``(x - x_ego(t), y)``. Keeping the road's lateral coordinate (lane centres at 0, 4, 8, ... m on
the straight highway) lets a learned predictor see where lanes are, which an ego-relative y hides
while the ego itself changes lane; constant velocity and the polynomial fit are unaffected by the
shift.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from sb3_mqlc.common.obs_layout import ObservationLayout, normalize
from sb3_mqlc.intent.history import AgentHistories
from sb3_mqlc.intent.predictors import TrajectoryPredictor


@dataclass
class PredictorInputs:
    """What the predictor saw at the last step: ``(N, T_P, V, 2)`` histories [m] in the predictor
    frame, ``(N, V)`` presence, the identities per agent, each agent's frame origin ``(N, 2)``
    (``(x_ego, 0)``, world coordinates) and each ego's world position ``(N, 2)`` [m]."""

    history: np.ndarray
    mask: np.ndarray
    ids: list[list[Hashable]]
    origins: np.ndarray
    ego_positions: np.ndarray


class IntentionFeatures:
    """Trajectory histories of N agents plus a predictor -> ``(N, V, 2)`` normalised predictions.

    :param predictor: any :class:`TrajectoryPredictor` (or ``None`` to only track histories)
    :param layout: the observation layout (V and the x, y ranges)
    :param agents: N
    :param history_length: T_P in policy steps
    :param dt: the policy period [s]
    """

    def __init__(
        self,
        predictor: TrajectoryPredictor | None,
        layout: ObservationLayout,
        agents: int,
        history_length: int = 3,
        dt: float = 1.0,
    ) -> None:
        self.predictor = predictor
        self.layout = layout
        self.histories = AgentHistories(agents, history_length, dt)
        self.last_inputs: PredictorInputs | None = None

    def reset(self) -> None:
        self.histories.clear()
        self.last_inputs = None

    def observe(
        self,
        step: int,
        ids: Sequence[Sequence[Hashable]],
        positions: Sequence[np.ndarray],
        velocities: Sequence[np.ndarray],
    ) -> np.ndarray:
        """Update every agent's history at policy step ``step`` and predict.

        :param ids: per agent, the identities of its observed vehicles, ego first (k_i + 1 <= V)
        :param positions: per agent, their world positions ``(k_i + 1, 2)`` [m]
        :param velocities: per agent, their world velocities ``(k_i + 1, 2)`` [m/s]
        :return: ``(N, V, 2)`` float64 normalised ``pred_x, pred_y``, 0 for absent rows
        """
        n, v = len(self.histories), self.layout.vehicles_count
        if len(ids) != n:
            raise ValueError(f"expected the observed vehicles of {n} agents, got {len(ids)}")
        t_p = self.histories[0].history_length
        history = np.zeros((n, t_p, v, 2))
        mask = np.zeros((n, v), dtype=bool)
        egos = np.zeros((n, 2))
        origins = np.zeros((n, 2))
        for agent, (agent_ids, pos, vel) in enumerate(zip(ids, positions, velocities)):
            if not 1 <= len(agent_ids) <= v:
                raise ValueError(f"agent {agent} observes {len(agent_ids)} vehicles; expected 1..{v} (ego first)")
            memory = self.histories[agent]
            memory.update(step, agent_ids, pos, vel)
            k = len(agent_ids)
            egos[agent] = np.asarray(pos, dtype=np.float64)[0]
            origins[agent, 0] = egos[agent, 0]
            history[agent, :, :k] = memory.history(agent_ids) - origins[agent]
            mask[agent, :k] = True
        self.last_inputs = PredictorInputs(history, mask, [list(a) for a in ids], origins, egos)
        out = np.zeros((n, v, 2))
        if self.predictor is None:
            return out
        pred = self.predictor.predict(history, mask) + (origins - egos)[:, None, :]  # relative to the ego
        ranges = self.layout.ranges()
        out[..., 0] = np.clip(normalize(pred[..., 0], *ranges["x"]), -1.0, 1.0)
        out[..., 1] = np.clip(normalize(pred[..., 1], *ranges["y"]), -1.0, 1.0)
        return out * mask[..., None]
