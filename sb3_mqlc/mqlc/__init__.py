"""MQLC (Mix Q-learning for Lane Changing) and its QCOMBO baseline."""

from sb3_mqlc.mqlc.arbitration import ARBITRATION_MODES, ArbitrationResult, arbitrate
from sb3_mqlc.mqlc.mqlc import MQLC
from sb3_mqlc.mqlc.policies import MlpPolicy, MQLCPolicy, MQLCQNetwork, MultiAgentHighwayPolicy
from sb3_mqlc.mqlc.qcombo import QCOMBO

__all__ = [
    "ARBITRATION_MODES",
    "MQLC",
    "QCOMBO",
    "ArbitrationResult",
    "MQLCPolicy",
    "MQLCQNetwork",
    "MlpPolicy",
    "MultiAgentHighwayPolicy",
    "arbitrate",
]
