"""The multi-agent highway environment, its human drivers and its SB3 adapters."""

from sb3_mqlc.envs.behaviors import DRIVER_TYPES, AggressiveVehicle, ConservativeVehicle, VeryAggressiveVehicle
from sb3_mqlc.envs.multi_agent_highway import MultiAgentHighwayEnv
from sb3_mqlc.envs.scenarios import SCENARIOS

ENV_ID = "MultiAgentHighway-v0"


def register_envs() -> None:
    """Register ``MultiAgentHighway-v0`` with gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point="sb3_mqlc.envs.multi_agent_highway:MultiAgentHighwayEnv")


__all__ = [
    "DRIVER_TYPES",
    "ENV_ID",
    "SCENARIOS",
    "AggressiveVehicle",
    "ConservativeVehicle",
    "MultiAgentHighwayEnv",
    "VeryAggressiveVehicle",
    "register_envs",
]
