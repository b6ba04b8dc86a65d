"""QMIX (Rashid et al. 2018): VDN's algorithm with a monotonic mixing network over the global state.

The loss, collection, targets and API are :class:`~sb3_mqlc.vdn.VDN`'s; only the policy's mixer
differs (:class:`~sb3_mqlc.qmix.policies.QMixer`). See ``docs/vdn_qmix.md``.
"""

from __future__ import annotations

from typing import ClassVar

from stable_baselines3.common.policies import BasePolicy

from sb3_mqlc.qmix.policies import MlpPolicy, MultiAgentHighwayPolicy
from sb3_mqlc.vdn.vdn import VDN


class QMIX(VDN):
    """QMIX: :class:`~sb3_mqlc.vdn.VDN` with QMIX's mixer (same parameters; the mixer's size through
    ``policy_kwargs=dict(mixer_kwargs=dict(embed_dim=32, hypernet_embed=64))``)."""

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MultiAgentHighway": MultiAgentHighwayPolicy,
        "MlpPolicy": MlpPolicy,
    }
