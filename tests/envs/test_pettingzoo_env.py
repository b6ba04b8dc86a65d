"""The PettingZoo view: PettingZoo's own API and seed tests, and agreement with the joint env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import sb3_mqlc  # noqa: E402,F401  (registers the env)
from sb3_mqlc.envs.pettingzoo_env import MultiAgentHighwayParallelEnv, parallel_env  # noqa: E402

TINY = {"controlled_vehicles": 3, "vehicles_count": 4, "duration": 5}


def test_parallel_api_test_passes():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # the API test only warns about some defects
        parallel_api_test(parallel_env("sparse", TINY), num_cycles=10)


def test_parallel_seed_test_passes():
    parallel_seed_test(lambda: parallel_env("sparse", TINY), num_cycles=10)


def test_agents_spaces_and_state():
    env = parallel_env("sparse", TINY)
    obs, infos = env.reset(seed=3)
    assert env.possible_agents == ["av_0", "av_1", "av_2"] == env.agents
    assert env.observation_space("av_1").shape == (5, 5) and env.action_space("av_1").n == 5
    assert env.state().shape == (3, 5, 5) == env.state_space.shape
    for i, agent in enumerate(env.agents):
        np.testing.assert_array_equal(obs[agent], env.state()[i])
        assert infos[agent]["action_mask"].dtype == np.int8 and infos[agent]["action_mask"].shape == (5,)


def test_steps_equal_the_joint_env_and_end_together():
    joint = gym.make("MultiAgentHighway-v0", scenario="sparse", config=TINY)
    env = parallel_env("sparse", TINY)
    joint_obs, joint_info = joint.reset(seed=5)
    obs, infos = env.reset(seed=5)
    rng = np.random.default_rng(0)
    ended = False
    while not ended:
        action = rng.integers(0, 5, size=3)
        joint_obs, reward, terminated, truncated, joint_info = joint.step(action)
        obs, rewards, terms, truncs, infos = env.step({f"av_{i}": int(a) for i, a in enumerate(action)})
        np.testing.assert_array_equal(env.state(), joint_obs)
        assert [rewards[f"av_{i}"] for i in range(3)] == pytest.approx(joint_info["agent_rewards"])
        assert sum(rewards.values()) == pytest.approx(reward)
        for i in range(3):
            np.testing.assert_array_equal(infos[f"av_{i}"]["action_mask"], joint_info["action_mask"][i])
        assert set(terms.values()) == {terminated} and set(truncs.values()) == {truncated and not terminated}
        ended = terminated or truncated
    assert env.agents == []
    with pytest.raises(ValueError, match="reset"):
        env.step({})


def test_crash_terminates_every_agent():
    # agents that keep changing lanes into traffic crash within a few episodes
    env = parallel_env("sparse", {"controlled_vehicles": 2, "vehicles_count": 8, "duration": 40})
    for seed in range(20):
        env.reset(seed=seed)
        while env.agents:
            _, _, terms, truncs, infos = env.step({"av_0": 0, "av_1": 2})
            if any(terms.values()):
                assert all(terms.values()) and not any(truncs.values())
                assert any(info["crashed"] for info in infos.values())
                return
    pytest.fail("no crash in 20 episodes")


def test_bad_actions_raise():
    env = parallel_env("sparse", TINY)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing \\['av_2'\\]"):
        env.step({"av_0": 1, "av_1": 1})
    with pytest.raises(ValueError, match="unknown \\['av_9'\\]"):
        env.step({"av_0": 1, "av_1": 1, "av_2": 1, "av_9": 1})
    with pytest.raises(TypeError, match="MultiDiscrete"):
        MultiAgentHighwayParallelEnv(env=gym.make("CartPole-v1"))


def test_torchrl_collects_a_rollout_equal_to_the_parallel_env():
    """A real MARL library consumes the view: TorchRL's PettingZooWrapper, state and mask included."""
    pytest.importorskip("torchrl")
    import torch as th
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    config = {"controlled_vehicles": 2, "vehicles_count": 3, "duration": 4}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "tested with pettingzoo 1.24.3"
        env = PettingZooWrapper(env=parallel_env("sparse", config), return_state=True, categorical_actions=True)
    assert env.group_map == {"av": ["av_0", "av_1"]}
    th.manual_seed(0)  # TorchRL's random policy draws from torch's global RNG
    td = env.rollout(10, auto_reset=False, tensordict=env.reset(seed=7))
    steps = td.batch_size[0]
    assert 1 <= steps <= 4 and bool(td["next", "done"][-1]) and not bool(td["next", "done"][:-1].any())
    assert td["next", "av", "observation"].shape == (steps, 2, 5, 5) == td["next", "state"].shape
    assert td["av", "action_mask"].dtype == th.bool and td["av", "action_mask"].shape == (steps, 2, 5)
    replay = parallel_env("sparse", config)
    replay.reset(seed=7)
    for t in range(steps):
        actions = td["av", "action"][t]
        assert bool(td["av", "action_mask"][t].gather(1, actions[:, None]).all())  # masked sampling
        obs, rewards, terms, truncs, _ = replay.step({f"av_{i}": int(actions[i]) for i in range(2)})
        np.testing.assert_allclose(td["next", "state"][t].numpy(), replay.state())
        reward = td["next", "av", "reward"][t, :, 0].numpy()
        np.testing.assert_allclose(reward, [rewards["av_0"], rewards["av_1"]], rtol=1e-6)
        assert td["next", "av", "terminated"][t, :, 0].tolist() == [terms["av_0"], terms["av_1"]]
        assert td["next", "av", "truncated"][t, :, 0].tolist() == [truncs["av_0"], truncs["av_1"]]
    assert replay.agents == []  # the view ended where TorchRL's rollout ended


@pytest.mark.parametrize("bad", [2.7, -0.5, np.float32(3.9), True, "3", 10**20, float("inf"), 5, -1, [1], None])
def test_an_action_that_is_not_an_integer_in_range_is_refused_naming_the_agent(bad):
    # int() used to truncate 2.7, -0.5, np.float32(3.9), True and "3" into actions, and to raise
    # OverflowError for 10**20 or inf
    env = parallel_env("sparse", TINY)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"the action of av_1 must be an integer in \[0, 5\)"):
        env.step({"av_0": 1, "av_1": bad, "av_2": 1})
    env.step({"av_0": np.int8(1), "av_1": np.array(4), "av_2": 0})  # any integer kind in range steps


@settings(max_examples=40, deadline=None)
@given(st.one_of(st.floats(allow_nan=True), st.integers(), st.booleans(), st.text(max_size=3)))
def test_the_view_accepts_exactly_the_integers_of_the_action_space(value):
    env = parallel_env("sparse", TINY)
    env.reset(seed=0)
    ok = isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 5
    if ok:
        env.step({"av_0": 1, "av_1": value, "av_2": 1})
    else:
        with pytest.raises(ValueError, match="the action of av_1"):
            env.step({"av_0": 1, "av_1": value, "av_2": 1})
