"""The kinematic observation with intention features (F = 7): env-side glue of ``sb3_mqlc.intent``.

It takes each ego's observed vehicles from the base observation
(:func:`~sb3_mqlc.envs.terms.observation`), hands their identities (:func:`vehicle_key`) and
world states to :class:`~sb3_mqlc.intent.features.IntentionFeatures`, and appends the normalised
predictions as ``pred_x, pred_y``. A new instance is built on every reset (highway-env calls
``define_spaces`` there), so histories never outlive an episode.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.envs import terms
from sb3_mqlc.envs.observation import MultiAgentKinematicsObservation
from sb3_mqlc.intent.features import IntentionFeatures
from sb3_mqlc.intent.predictors import TrajectoryPredictor

if TYPE_CHECKING:
    from highway_env.envs.common.abstract import AbstractEnv
    from highway_env.road.road import Road
    from highway_env.vehicle.kinematics import Vehicle

KEY_ATTRIBUTE = "_sb3_mqlc_key"
"""The attribute holding a vehicle's key (set on first sight, travels with the vehicle when pickled)."""


def vehicle_key(road: Road, vehicle: Vehicle) -> int:
    """A vehicle's identity for the intention histories: stable across pickling, unique on its road.

    ``id(vehicle)`` is not: an unpickled env (a restored checkpoint, a SubprocVecEnv copy) holds new
    objects with new ids, so every history of the episode in progress would be lost and the resumed
    run would differ from the uninterrupted one. Keys are drawn from a counter kept on the road
    (recreated on every reset, pickled with the env) the first time a vehicle is seen, so they are
    unique among the road's vehicles whatever was added or removed.
    """
    key = vehicle.__dict__.get(KEY_ATTRIBUTE)
    if key is None:
        key = road.__dict__.get(KEY_ATTRIBUTE, 0)
        setattr(road, KEY_ATTRIBUTE, key + 1)
        setattr(vehicle, KEY_ATTRIBUTE, key)
    return key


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

    def observe(self, state: terms.State | None = None) -> np.ndarray:
        state = self.env.state() if state is None else state
        base, rows = terms.observation(state, self.layout, self.env.PERCEPTION_DISTANCE, self.see_behind)
        road = self.env.road
        vehicles = getattr(road, "packed", None) or list(road.vehicles)  # the objects of the state's records
        return self.with_intention(state, base[0], rows[0], vehicles)

    def with_intention(
        self,
        state: terms.State,
        base: np.ndarray,
        rows: np.ndarray,
        vehicles: list[Vehicle],
        kinematics: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """``(N, V, 7)``: ``base`` ``(N, V, 5)`` of this env with the predictions of the vehicles each agent
        observes (``rows`` ``(N, V)``: their indices in ``state``, ego first, -1 for none; ``vehicles``:
        the objects of the records, whose :func:`vehicle_key` s key the histories; ``kinematics``:
        ``state.kinematics()`` if already computed)."""
        positions, velocities = state.kinematics() if kinematics is None else kinematics
        ids, pos, vel = [], [], []
        for agent_rows in rows:
            seen = agent_rows[agent_rows >= 0]
            ids.append([vehicle_key(self.env.road, vehicles[c]) for c in seen.tolist()])
            pos.append(positions[seen])
            vel.append(velocities[seen])
        step = int(round(self.env.time * self.env.config["policy_frequency"]))
        pred = self.intention.observe(step, ids, pos, vel)
        return np.concatenate([base, pred.astype(np.float32)], axis=-1)
