"""MQLC with SB3's wrappers, TensorBoard and a reloaded model's exploration."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecMonitor, VecNormalize

from sb3_mqlc import MQLC, QCOMBO
from tests.helpers import SMALL_NETS, TINY, make_tiny_env


def small(policy: str = "MlpPolicy", **kwargs) -> dict:
    return dict(policy_kwargs=SMALL_NETS[policy], learning_starts=20, buffer_size=500, **kwargs)


def joint_venv(n_envs: int = 1, wrapper_class: type[gym.Wrapper] | None = None) -> DummyVecEnv:
    return make_vec_env(
        "MultiAgentHighway-v0",
        n_envs=n_envs,
        seed=0,
        wrapper_class=wrapper_class,
        env_kwargs=dict(scenario="sparse", config=dict(TINY)),
    )


@pytest.mark.parametrize("algo", [MQLC, QCOMBO])
def test_vec_normalize_of_observations_is_refused_with_what_to_use(algo):
    with pytest.raises(ValueError, match=r"norm_obs=True.*norm_obs=False"):
        algo("MlpPolicy", VecNormalize(joint_venv(), norm_obs=True), **small())


def test_vec_normalize_refused_when_set_or_loaded(tmp_path):
    model = MQLC("MlpPolicy", joint_venv(), **small())
    with pytest.raises(ValueError, match="norm_obs=True"):
        model.set_env(VecNormalize(joint_venv(), norm_obs=True))
    model.save(tmp_path / "m")
    with pytest.raises(ValueError, match="norm_obs=True"):
        MQLC.load(tmp_path / "m", env=VecNormalize(joint_venv(), norm_obs=True))


def test_vec_normalize_of_rewards_scales_agent_rewards_as_global_reward():
    venv = VecNormalize(joint_venv(), norm_obs=False, norm_reward=True)
    model = MQLC("MlpPolicy", venv, seed=0, **small())
    model.learn(40)
    data = model.replay_buffer.sample(16, env=venv)
    raw = th.as_tensor(model.replay_buffer.agent_rewards[: model.replay_buffer.size(), 0])
    scale = float(np.sqrt(venv.ret_rms.var + venv.epsilon))
    assert scale != pytest.approx(1.0)
    # every sampled r_i is a stored raw r_i through R's map (divide by the return std, clip at 10)
    expected = th.clamp(raw / scale, -10, 10)
    for row in data.agent_rewards:
        assert th.isclose(expected, row.unsqueeze(0), rtol=1e-5).all(dim=1).any()
    # the stored R is raw too and comes back through the same map
    raw_r = model.replay_buffer.rewards[: model.replay_buffer.size(), 0]
    np.testing.assert_allclose(raw_r, raw.numpy().sum(axis=1), rtol=1e-5)


def test_vec_frame_stack_is_refused():
    with pytest.raises(ValueError, match="VecFrameStack"):
        MQLC("MlpPolicy", VecFrameStack(joint_venv(), n_stack=2, channels_order="last"), **small())


@pytest.mark.parametrize("wrapper", [gym.wrappers.NormalizeObservation, gym.wrappers.NormalizeReward])
def test_gymnasium_normalisers_inside_the_env_are_refused(wrapper):
    with pytest.raises(ValueError, match=wrapper.__name__):
        MQLC("MlpPolicy", joint_venv(wrapper_class=wrapper), **small())


def test_vec_monitor_counts_each_joint_episode_once():
    venv = VecMonitor(DummyVecEnv([make_tiny_env]))
    model = MQLC("MlpPolicy", venv, seed=0, **small())
    model.learn(30)
    lengths = [entry["l"] for entry in model.ep_info_buffer]
    assert lengths and sum(lengths) <= model.num_timesteps and all(1 <= n <= TINY["duration"] for n in lengths)


def test_tensorboard_event_file_has_the_three_losses_and_the_priority_fraction(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = MQLC("MlpPolicy", make_tiny_env(), seed=0, tensorboard_log=str(tmp_path), **small())
    model.learn(60, log_interval=1)
    runs = list(tmp_path.glob("MQLC_*"))
    assert len(runs) == 1
    events = EventAccumulator(str(runs[0]))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    for tag in ("train/loss_ind", "train/loss_glo", "train/loss_reg", "rollout/high_priority_fraction"):
        assert tag in tags
        values = [scalar.value for scalar in events.Scalars(tag)]
        assert values and np.isfinite(values).all()
    fractions = [scalar.value for scalar in events.Scalars("rollout/high_priority_fraction")]
    assert all(0.0 <= f <= 1.0 for f in fractions)


@pytest.mark.parametrize("exploration", ["epsilon", "boltzmann"])
def test_loaded_model_explores_at_the_saved_rate(tmp_path, exploration):
    rates = dict(exploration_initial_eps=1.0, exploration_final_eps=1.0)
    if exploration == "boltzmann":
        rates = dict(boltzmann_initial_temperature=50.0, boltzmann_final_temperature=50.0)
    model = MQLC("MlpPolicy", make_tiny_env(), seed=0, exploration=exploration, **rates, **small())
    model.learn(25)
    model.save(tmp_path / "m")
    loaded = MQLC.load(tmp_path / "m", device="cpu")
    assert loaded.exploration_rate == model.exploration_rate
    assert (loaded.policy.exploration_rate, loaded.policy.temperature) == (
        model.policy.exploration_rate,
        model.policy.temperature,
    )
    env = make_tiny_env()
    obs = np.stack([env.reset(seed=s)[0] for s in range(40)])
    greedy = loaded.predict(obs, deterministic=True)[0]
    explored = loaded.predict(obs, deterministic=False)[0]
    assert (explored != greedy).any()  # before learning or loading again, a greedy copy would be equal
