"""QCOMBO (Zhang et al. 2019) as MQLC's baseline: the same losses, no global decision, no graph.

``QCOMBO`` is :class:`~sb3_mqlc.mqlc.MQLC` with ``arbitration="individual"`` (each agent acts on
its individual Q; the global Q is trained and regularises the individual one, but never chooses)
and the ``"MlpPolicy"`` networks (h_ori only, no h_sur / h_env). Intention is an env option and is
off unless the env turns it on. A switch, not a copy: everything else is MQLC.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.type_aliases import GymEnv

from sb3_mqlc.mqlc.mqlc import MQLC
from sb3_mqlc.mqlc.policies import MQLCPolicy


class QCOMBO(MQLC):
    """QCOMBO: MQLC with ``arbitration="individual"`` and the ``"MlpPolicy"`` networks.

    :param policy: ``"MlpPolicy"`` (default) or any MQLC policy
    :param env: the multi-agent env, a VecEnv of them or an env id
    :param arbitration: ``"individual"`` (default; the other modes turn it into an MQLC ablation)
    :param kwargs: every other :class:`~sb3_mqlc.mqlc.MQLC` parameter
    """

    def __init__(
        self,
        policy: str | type[MQLCPolicy] = "MlpPolicy",
        env: GymEnv | str | None = None,
        arbitration: str = "individual",
        **kwargs: Any,
    ) -> None:
        super().__init__(policy, env, arbitration=arbitration, **kwargs)  # type: ignore[arg-type]
