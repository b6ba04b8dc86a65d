"""sb3_mqlc: MQLC (Mix Q-learning for Lane Changing) for Stable-Baselines3."""

from pathlib import Path

from sb3_mqlc.envs import ENV_ID, MultiAgentHighwayEnv, register_envs

__version__ = (Path(__file__).parent / "version.txt").read_text().strip()

register_envs()

__all__ = ["ENV_ID", "MultiAgentHighwayEnv", "__version__"]
