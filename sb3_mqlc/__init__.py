"""sb3_mqlc: MQLC (Mix Q-learning for Lane Changing) for Stable-Baselines3."""

from pathlib import Path

from sb3_mqlc.envs import ENV_ID, MultiAgentHighwayEnv, register_envs
from sb3_mqlc.mqlc import MQLC, QCOMBO, MQLCPolicy, MultiAgentHighwayPolicy
from sb3_mqlc.qmix import QMIX
from sb3_mqlc.vdn import VDN

__version__ = (Path(__file__).parent / "version.txt").read_text().strip()

register_envs()

__all__ = [
    "ENV_ID",
    "MQLC",
    "QCOMBO",
    "QMIX",
    "VDN",
    "MQLCPolicy",
    "MultiAgentHighwayPolicy",
    "MultiAgentHighwayEnv",
    "__version__",
]
