"""The kinematic observation with intention features (F = 7): env-side glue of ``sb3_mqlc.intent``.

It picks each ego's observed vehicles exactly as the base observation does
(:func:`~sb3_mqlc.envs.observation.neighbour_rows`), hands their identities (``id(vehicle)``) and
world states to :class:`~sb3_mqlc.intent.features.IntentionFeatures`, and appends the normalised
predictions as ``pred_x, pred_y``. A new instance is built on every reset (highway-env calls
``define_spaces`` there), so histories never outlive an episode.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.envs.observation import MultiAgentKinematicsObservation, neighbour_rows, vehicle_states
from sb3_mqlc.intent.features import IntentionFeatures
from sb3_mqlc.intent.predictors import TrajectoryPredictor

if TYPE_CHECKING:
    from highway_env.envs.common.abstract import AbstractEnv


class IntentionKinematicsObservation(MultiAgentKinematicsObservation):
    """``(N, V, 7)``: the base features plus ``pred_x, pred_y`` from ``predictor`` (``None``: zeros).

    :param history_length: T_P in policy steps
    """

    def __init__(
        self,
        env: AbstractEnv,
        layout: ObservationLayout,
        predictor: TrajectoryPredictor | None,
        see_behind: bool = False,
        history_length: int = 3,
    ) -> None:
        if not layout.intention:
            raise ValueError("IntentionKinematicsObservation needs a layout with intention=True")
        super().__init__(env, layout, see_behind)
        agents = len(env.controlled_vehicles) or env.config["controlled_vehicles"]
        self.intention = IntentionFeatures(
            predictor, layout, agents, history_length, dt=1.0 / env.config["policy_frequency"]
        )

    def observe(self) -> np.ndarray:
        base = super().observe()
        vehicles = self.env.road.vehicles
        positions, velocities = vehicle_states(vehicles)
        index = {id(v): i for i, v in enumerate(vehicles)}
        ids, pos, vel = [], [], []
        for ego in self.env.controlled_vehicles:
            ego_index = index[id(ego)]
            rows = neighbour_rows(
                ego_index, ego, positions, self.env.PERCEPTION_DISTANCE, self.layout.vehicles_count - 1, self.see_behind
            )
            rows = np.concatenate([[ego_index], rows]).astype(int)
            ids.append([id(vehicles[r]) for r in rows])
            pos.append(positions[rows])
            vel.append(velocities[rows])
        step = int(round(self.env.time * self.env.config["policy_frequency"]))
        pred = self.intention.observe(step, ids, pos, vel)
        return np.concatenate([base, pred.astype(np.float32)], axis=-1)
