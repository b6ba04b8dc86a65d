"""Kinematic observation of every controlled vehicle, from the arrays (:func:`sb3_mqlc.envs.terms.observation`).

The same numbers as highway-env's pandas :class:`KinematicObservation` with its defaults (features
presence, x, y, vx, vy; ``absolute=False``; ``normalize=True``; ``clip=True``; ``order="sorted"``;
``see_behind=False``), for each controlled vehicle, stacked into one ``(N, V, F)`` array. The
layout is defined in :mod:`sb3_mqlc.common.obs_layout`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces
from highway_env.envs.common.observation import ObservationType

from sb3_mqlc.common.obs_layout import ObservationLayout
from sb3_mqlc.envs import terms

if TYPE_CHECKING:
    from highway_env.envs.common.abstract import AbstractEnv


class MultiAgentKinematicsObservation(ObservationType):
    """``(N, V, F)`` float32 observation of every controlled vehicle, normalised and clipped.

    :param env: the multi-agent highway env
    :param layout: feature order and ranges
    :param see_behind: include vehicles more than two lengths behind
    """

    def __init__(self, env: AbstractEnv, layout: ObservationLayout, see_behind: bool = False) -> None:
        super().__init__(env)
        self.layout = layout
        self.see_behind = see_behind

    def space(self) -> spaces.Box:
        n = len(self.env.controlled_vehicles) or self.env.config["controlled_vehicles"]
        shape = (n, self.layout.vehicles_count, self.layout.features_count)
        return spaces.Box(low=-1.0, high=1.0, shape=shape, dtype=np.float32)

    def observe(self, state: terms.State | None = None) -> np.ndarray:
        """The observation of ``state`` (default: the env's current state, read from its vehicles)."""
        state = self.env.state() if state is None else state
        return self.observe_batch(state)[0]

    def observe_batch(self, state: terms.State) -> np.ndarray:
        """``(K, N, V, F)`` of the K envs of ``state`` (the batched env calls this)."""
        return terms.observation(state, self.layout, self.env.PERCEPTION_DISTANCE, self.see_behind)[0]
