"""VDN (Sunehag et al. 2018): value decomposition by a sum of the agents' Q values."""

from sb3_mqlc.vdn.policies import MlpPolicy, MultiAgentHighwayPolicy, VDNMixer, VDNPolicy
from sb3_mqlc.vdn.vdn import VDN

__all__ = ["VDN", "MlpPolicy", "MultiAgentHighwayPolicy", "VDNMixer", "VDNPolicy"]
