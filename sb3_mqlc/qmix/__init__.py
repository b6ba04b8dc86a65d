"""QMIX (Rashid et al. 2018): monotonic value factorisation with a state-conditioned mixer."""

from sb3_mqlc.qmix.policies import MlpPolicy, MultiAgentHighwayPolicy, QMixer, QMIXPolicy
from sb3_mqlc.qmix.qmix import QMIX

__all__ = ["QMIX", "MlpPolicy", "MultiAgentHighwayPolicy", "QMIXPolicy", "QMixer"]
