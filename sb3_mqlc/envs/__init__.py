"""The multi-agent highway environment, its human drivers and its SB3 adapters."""

from sb3_mqlc.envs.behaviors import (
    DRIVER_TYPES,
    AggressiveVehicle,
    ConservativeVehicle,
    VeryAggressiveVehicle,
)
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
    "make_joint_vec_env",
    "register_envs",
]


def make_joint_vec_env(
    scenario: str = "normal",
    n_envs: int = 1,
    seed: int | None = 0,
    config: dict | None = None,
    vec_env_cls: type | str | None = None,
):
    """A Monitor-wrapped VecEnv of ``n_envs`` joint MultiAgentHighway envs, env k seeded ``seed + k``.

    :param vec_env_cls: ``DummyVecEnv`` (default), ``SubprocVecEnv``, or ``"batched"`` /
        :class:`~sb3_mqlc.envs.batched.BatchedHighwayVecEnv` (all envs in one compiled core)
    """
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_mqlc.envs.batched import BatchedHighwayVecEnv

    if vec_env_cls == "batched" or vec_env_cls is BatchedHighwayVecEnv:
        venv = BatchedHighwayVecEnv(scenario, n_envs, config=config, seed=seed)
        return venv
    if isinstance(vec_env_cls, str):
        raise ValueError(f"vec_env_cls must be a VecEnv class or 'batched', got {vec_env_cls!r}")
    register_envs()
    return make_vec_env(
        f"sb3_mqlc:{ENV_ID}",
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=vec_env_cls,  # workers import sb3_mqlc
        env_kwargs={"scenario": scenario, "config": config},
    )
