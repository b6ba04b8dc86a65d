"""AgentVecEnv (parameter sharing) and JointActionWrapper (centralised)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3 import DQN

from sb3_mqlc.common.joint_actions import joint_index, joint_tuple
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.envs.wrappers import AgentVecEnv, JointActionWrapper
from tests.helpers import TINY


def test_agent_vec_env_shapes_rewards_and_simultaneous_ends():
    joint = make_joint_vec_env("sparse", n_envs=2, seed=0, config=dict(TINY))
    venv = AgentVecEnv(joint)
    assert venv.num_envs == 4 and venv.n_agents == 2
    assert venv.observation_space.shape == (5, 5) and venv.action_space == spaces.Discrete(5)
    obs = venv.reset()
    assert obs.shape == (4, 5, 5)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(3 * TINY["duration"]):
        actions = rng.integers(0, 5, size=4)
        obs, rewards, dones, infos = venv.step(actions)
        assert obs.shape == (4, 5, 5) and rewards.shape == (4,) and dones.shape == (4,)
        for k in range(2):
            slot = slice(2 * k, 2 * k + 2)
            np.testing.assert_allclose(rewards[slot], infos[2 * k]["agent_rewards"], rtol=1e-6)
            assert dones[2 * k] == dones[2 * k + 1]
            if dones[2 * k]:
                ended += 1
                for i in range(2):
                    info = infos[2 * k + i]
                    assert info["terminal_observation"].shape == (5, 5)
                    assert "TimeLimit.truncated" in info
                assert "episode" in infos[2 * k] and "episode" not in infos[2 * k + 1]
    assert ended >= 2


def test_agent_vec_env_slot_observations_are_each_agents_view():
    joint = make_joint_vec_env("sparse", n_envs=1, seed=3, config=dict(TINY))
    reference = joint.reset()
    venv = AgentVecEnv(make_joint_vec_env("sparse", n_envs=1, seed=3, config=dict(TINY)))
    obs = venv.reset()
    np.testing.assert_array_equal(obs, reference[0])


def test_agent_vec_env_rejects_non_joint_envs():
    from stable_baselines3.common.env_util import make_vec_env

    with pytest.raises(TypeError, match="MultiDiscrete"):
        AgentVecEnv(make_vec_env("CartPole-v1", n_envs=1))


def test_sb3_dqn_learns_through_agent_vec_env():
    venv = AgentVecEnv(make_joint_vec_env("sparse", n_envs=1, seed=0, config=dict(TINY)))
    model = DQN(
        "MlpPolicy", venv, learning_starts=20, buffer_size=500, batch_size=8, policy_kwargs={"net_arch": [16]}, seed=0
    )
    model.learn(total_timesteps=60)
    assert model.num_timesteps >= 60
    actions, _ = model.predict(venv.reset(), deterministic=True)
    assert actions.shape == (2,)


@pytest.mark.parametrize("n_agents", [1, 2, 3, 4, 5])
def test_joint_action_wrapper_index_round_trip(n_agents):
    env = JointActionWrapper(
        gym.make(
            "MultiAgentHighway-v0",
            scenario="sparse",
            config={"controlled_vehicles": n_agents, "vehicles_count": 1, "duration": 2},
        )
    )
    assert env.action_space == spaces.Discrete(5**n_agents)
    for index in range(5**n_agents):
        actions = joint_tuple(index, n_agents)
        assert actions.shape == (n_agents,) and all(0 <= a < 5 for a in actions)
        assert joint_index(actions) == index
    assert joint_tuple(1, n_agents)[0] == 1  # agent 0 is the least significant digit
    env.reset(seed=0)
    with pytest.raises(ValueError, match="joint action"):
        env.step(5**n_agents)


def test_joint_action_wrapper_spaces_and_step():
    env = JointActionWrapper(gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY)))
    assert env.action_space == spaces.Discrete(25)
    assert env.observation_space.shape == (2 * 5 * 5,)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (50,)
    obs, reward, *_, info = env.step(int(joint_index(np.array([3, 1]))))
    assert obs.shape == (50,)
    assert info["action"] == (3, 1)


def test_agent_vec_env_forwards_attributes_per_slot():
    venv = AgentVecEnv(make_joint_vec_env("sparse", n_envs=2, seed=0, config=dict(TINY)))
    venv.reset()
    assert venv.get_attr("scenario") == ["sparse"] * 4
    masks = venv.env_method("action_mask", indices=[1, 2])
    assert len(masks) == 2 and masks[0].shape == (2, 5)
    from gymnasium.wrappers import OrderEnforcing
    from stable_baselines3.common.monitor import Monitor

    assert venv.env_is_wrapped(OrderEnforcing) == [True] * 4  # forwarded to the joint envs
    assert venv.env_is_wrapped(Monitor) == [False] * 4  # a slot has no Monitor of its own


# --- SB3's evaluation tools on AgentVecEnv (timeouts: a regression fails instead of hanging CI) ---


def _tiny_dqn(venv: AgentVecEnv) -> DQN:
    return DQN("MlpPolicy", venv, policy_kwargs=dict(net_arch=[8]), learning_starts=0, buffer_size=200, seed=0)


@pytest.mark.timeout(120)
def test_evaluate_policy_returns_on_agent_vec_env_with_each_slot_episode_once():
    from stable_baselines3.common.evaluation import evaluate_policy

    venv = AgentVecEnv(make_joint_vec_env("sparse", n_envs=1, seed=5, config={**TINY, "duration": 3}))
    model = _tiny_dqn(venv)
    with pytest.warns(UserWarning, match="Monitor"):
        returns, lengths = evaluate_policy(model, venv, n_eval_episodes=4, return_episode_rewards=True)
    # 2 slots, 2 episodes each: 2 joint episodes, each slot's episode counted once with its own return
    assert len(returns) == 4 and len(lengths) == 4
    assert all(1 <= n <= 3 for n in lengths)
    joint = make_joint_vec_env("sparse", n_envs=1, seed=0, config={**TINY, "duration": 3})  # DQN(seed=0) seeds venv
    obs, expected, done = joint.reset(), np.zeros(2), False
    while not done:  # replay the first joint episode: slot i scores agent i's sum of r_i
        actions = model.predict(obs.reshape(2, 5, 5), deterministic=True)[0].reshape(1, 2)
        obs, _, dones, infos = joint.step(actions)
        expected += infos[0]["agent_rewards"]
        done = dones[0]
    np.testing.assert_allclose(sorted(returns[:2]), sorted(expected), rtol=1e-5)


@pytest.mark.timeout(120)
@pytest.mark.filterwarnings("ignore:Training and eval env")  # VecMonitor around the eval env only
def test_eval_callback_and_vec_monitor_on_agent_vec_env_return(tmp_path):
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor

    config = {**TINY, "duration": 3}
    venv = AgentVecEnv(make_joint_vec_env("sparse", n_envs=1, seed=0, config=config))
    eval_env = VecMonitor(AgentVecEnv(make_joint_vec_env("sparse", n_envs=1, seed=9, config=config)))
    callback = EvalCallback(eval_env, n_eval_episodes=2, eval_freq=4, log_path=str(tmp_path), verbose=0)
    model = _tiny_dqn(venv)
    model.learn(total_timesteps=16, callback=callback)
    results = np.load(tmp_path / "evaluations.npz")
    assert results["results"].shape == (2, 2)  # 8 env.step calls: two evaluations of 2 slot episodes each
    assert results["ep_lengths"].max() <= 3
    assert len(model.ep_info_buffer) >= 1  # the joint Monitor's entry, once per joint episode
    assert all(entry["l"] <= 3 for entry in model.ep_info_buffer)


def test_agent_vec_env_scales_agent_rewards_as_vec_normalize_scales_r():
    from stable_baselines3.common.vec_env import VecNormalize

    joint = VecNormalize(make_joint_vec_env("sparse", n_envs=1, seed=2, config=dict(TINY)), norm_obs=False)
    venv = AgentVecEnv(joint)
    venv.reset()
    for _ in range(4):
        _, rewards, _, infos = venv.step(np.array([1, 1]))
        scale = np.sqrt(joint.ret_rms.var + joint.epsilon)
        # the map VecNormalize applies to R (the same running statistics, scale and clip)
        np.testing.assert_allclose(rewards, np.clip(infos[0]["agent_rewards"] / scale, -10, 10), rtol=1e-5)
        assert not np.allclose(rewards, infos[0]["agent_rewards"])  # not the raw r_i
