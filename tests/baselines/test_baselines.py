"""Each Table 5 baseline constructs, learns a few steps and acts on the joint env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_mqlc.baselines import (
    D3QN,
    ArgmaxActionVecEnv,
    ArgmaxDDPG,
    DoubleDQN,
    DuelingDQNPolicy,
    DuelingQNetwork,
    JointActionVecEnv,
    RandomAgent,
    double_q_target,
    vector_to_action,
)
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.envs.wrappers import AgentVecEnv
from sb3_mqlc.experiments.algos import ALGOS, get_algo
from sb3_mqlc.experiments.metrics import evaluate
from tests.helpers import TINY

SMALL = {"learning_starts": 10, "batch_size": 8, "buffer_size": 500}


def _venv(n_envs: int = 1):
    return make_joint_vec_env("sparse", n_envs=n_envs, seed=0, config=dict(TINY))


@pytest.mark.parametrize("name", ["dqn", "double-dqn", "d3qn", "ddpg", "ddpg-mbe"])
def test_each_baseline_learns_a_few_steps_and_evaluates(name, tmp_path):
    spec = get_algo(name)
    model = spec.build(_venv(), 0, dict(SMALL))
    model.learn(total_timesteps=spec.timesteps(30, 2))
    assert model.num_timesteps >= spec.timesteps(30, 2)
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    episodes = evaluate(model, env, seeds=[5])
    assert 1 <= episodes[0].length <= 8
    model.save(tmp_path / "m.zip")
    loaded = spec.model_class.load(tmp_path / "m.zip", device="cpu")
    obs, _ = env.reset(seed=3)
    from sb3_mqlc.experiments.metrics import as_policy

    assert np.array_equal(as_policy(model)(obs), as_policy(loaded)(obs))
    assert as_policy(loaded)(obs).shape == (2,)


def test_random_agent_is_seeded_and_shaped(tmp_path):
    agent = RandomAgent(n_agents=3, seed=1)
    obs = np.zeros((3, 5, 5), dtype=np.float32)
    a = [agent.predict(obs)[0] for _ in range(4)]
    b = [RandomAgent(3, seed=1).predict(obs)[0]]
    assert a[0].shape == (3,) and np.array_equal(a[0], b[0])
    assert agent.predict(np.zeros((2, 3, 5, 5)))[0].shape == (2, 3)
    agent.save(tmp_path / "r.json")
    assert RandomAgent.load(tmp_path / "r.json").n_agents == 3
    assert get_algo("random").trainable is False


def test_double_q_target_uses_online_argmax_and_target_value():
    online = th.tensor([[1.0, 5.0, 2.0], [9.0, 0.0, 1.0]])
    target = th.tensor([[10.0, -1.0, 30.0], [4.0, 8.0, 7.0]])
    assert double_q_target(online, target).flatten().tolist() == [-1.0, 4.0]


def test_dueling_network_is_bgap_architecture_and_mean_advantage_zero():
    venv = JointActionVecEnv(_venv())
    model = D3QN("DuelingMlpPolicy", venv, learning_starts=10, buffer_size=100)
    q = model.q_net
    assert isinstance(q, DuelingQNetwork) and isinstance(model.q_net_target, DuelingQNetwork)
    linears = [m.out_features for m in q.q_net if isinstance(m, th.nn.Linear)]
    assert linears == [256, 128]
    assert [m.out_features for m in q.value_head if isinstance(m, th.nn.Linear)] == [128, 1]
    assert [m.out_features for m in q.advantage_head if isinstance(m, th.nn.Linear)] == [128, 25]
    obs = th.zeros((4, venv.observation_space.shape[0]))
    hidden = q.q_net(obs)
    values = q(obs)
    assert th.allclose(values.mean(dim=1, keepdim=True), q.value_head(hidden), atol=1e-5)


def test_dueling_policy_save_load_keeps_a_non_default_dueling_arch(tmp_path):
    # regression: the SB3 hook is _get_constructor_parameters; under another name dueling_arch was
    # not saved and DuelingDQNPolicy.load rebuilt B-GAP's sizes (state_dict size mismatch)
    arch = {"base": [16, 8], "value": [4], "advantage": [6]}
    model = D3QN("DuelingMlpPolicy", JointActionVecEnv(_venv()), buffer_size=100, policy_kwargs={"dueling_arch": arch})
    model.policy.save(tmp_path / "policy.pt")
    loaded = DuelingDQNPolicy.load(tmp_path / "policy.pt", device="cpu")
    assert loaded.q_net.dueling_arch == arch
    obs = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, size=(3, 50)), dtype=th.float32)
    with th.no_grad():
        assert th.equal(loaded.q_net(obs), model.policy.q_net(obs))


def test_joint_action_vec_env_decodes_the_joint_index():
    venv = JointActionVecEnv(_venv())
    assert venv.action_space.n == 25 and venv.observation_space.shape == (2 * 5 * 5,)
    assert venv.decode(np.array([0, 7, 24])).tolist() == [[0, 0], [2, 1], [4, 4]]
    obs = venv.reset()
    assert obs.shape == (1, 50)
    obs, rewards, dones, infos = venv.step(np.array([7]))
    assert obs.shape == (1, 50) and rewards.shape == (1,)


def test_ddpg_adapter_maps_vectors_to_their_argmax():
    vectors = np.array(
        [
            [0.9, -1, 0, 0, 0],
            [0, 0.2, 0.1, 0, 0],
            [-1, -1, 0.5, -1, -1],
            [0, 0, 0, 1, 0],
            [-0.5, -0.5, -0.5, -0.5, -0.1],
        ]
    )
    assert vector_to_action(vectors).tolist() == [0, 1, 2, 3, 4]

    class Recorder(AgentVecEnv):
        def step_async(self, actions):
            self.seen = np.asarray(actions).copy()
            super().step_async(actions)

    inner = Recorder(_venv())
    venv = ArgmaxActionVecEnv(inner)
    assert venv.action_space.shape == (5,)
    venv.reset()
    venv.step(vectors[[3, 4]])
    assert inner.seen.tolist() == [3, 4]


def test_ddpg_predict_joint_action_is_the_argmax_of_predict():
    model = get_algo("ddpg").build(_venv(), 0, dict(SMALL))
    assert isinstance(model, ArgmaxDDPG)
    obs = np.random.default_rng(0).uniform(-1, 1, size=(2, 5, 5)).astype(np.float32)
    vectors, _ = model.predict(obs, deterministic=True)
    assert np.array_equal(model.predict_joint_action(obs), vectors.argmax(axis=-1))


def test_double_dqn_is_a_dqn_subclass_on_agent_slots():
    model = get_algo("double-dqn").build(_venv(), 0, dict(SMALL))
    assert isinstance(model, DoubleDQN) and isinstance(model.get_env(), AgentVecEnv)


def test_registry_has_every_table_row():
    for name in (
        "random",
        "ddpg",
        "ddpg-mbe",
        "dqn",
        "double-dqn",
        "d3qn",
        "qcombo",
        "mqlc",
        "mqlc-no-intention",
        "mqlc-no-graph",
        "mqlc-no-global",
        "mqlc-no-priority",
    ):
        assert name in ALGOS
    with pytest.raises(ValueError, match="unknown algorithm"):
        get_algo("nope")


@pytest.mark.parametrize("name", ["qcombo", "mqlc-no-intention", "mqlc-no-priority"])
def test_mqlc_family_builds_learns_and_evaluates(name):
    spec = get_algo(name)
    assert spec.model_class.__name__ in ("MQLC", "QCOMBO") and not spec.agent_steps_per_joint_step
    model = spec.build(_venv(), 0, dict(SMALL))
    model.learn(total_timesteps=spec.timesteps(20, 2))
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=dict(TINY))
    episodes = evaluate(model, env, seeds=[5])
    assert 1 <= episodes[0].length <= 8


def test_mqlc_rows_set_their_switches():
    assert get_algo("mqlc").env_config == {"intention": "gcn_gru"}
    assert get_algo("qcombo").env_config == {} and get_algo("mqlc-no-intention").env_config == {}
    assert get_algo("mqlc-lstm").make_env_config({"duration": 4}) == {"duration": 4, "intention": "lstm"}
    model = get_algo("mqlc-no-global").build(_venv(), 0, dict(SMALL))
    assert model.arbitration == "individual"
    model = get_algo("mqlc-no-graph").build(_venv(), 0, {**SMALL, "arbitration": "global"})
    assert model.arbitration == "global"


def test_ddpg_mbe_expanded_target_with_zero_horizon_is_ddpg_target():
    model = get_algo("ddpg-mbe").build(_venv(), 0, {**SMALL, "mve_horizon": 0})
    obs = th.as_tensor(np.random.default_rng(1).uniform(-1, 1, size=(4, 5, 5)), dtype=th.float32)
    with th.no_grad():
        expected = model.critic_target(obs, model.actor_target(obs))[0]
        assert th.allclose(model.expanded_target(obs), expected)
        model.mve_horizon = 2
        assert model.expanded_target(obs).shape == (4, 1)


@pytest.mark.parametrize("name", ["make_dqn", "make_double_dqn", "make_d3qn", "make_ddpg"])
@pytest.mark.parametrize(
    ("override", "error", "field"),
    [
        ({"learning_rate": float("nan")}, ValueError, "learning_rate"),
        ({"learning_rate": -1e-3}, ValueError, "learning_rate"),
        ({"gamma": float("inf")}, ValueError, "gamma"),
        ({"batch_size": 2.5}, TypeError, "batch_size"),
        ({"seed": -3}, ValueError, "seed"),
    ],
)
def test_baseline_settings_are_validated(name, override, error, field):
    import sb3_mqlc.baselines as baselines

    make = getattr(baselines, name)
    with pytest.raises(error, match=field):
        make(_venv(), **{"seed": 0, **override})


def test_negative_budgets_are_refused():
    from sb3_mqlc import MQLC
    from sb3_mqlc.baselines.dqn import learn_joint_steps, make_dqn

    with pytest.raises(ValueError, match="joint_steps"):
        learn_joint_steps(make_dqn(_venv(), **SMALL), -5)
    with pytest.raises(ValueError, match="total_timesteps"):
        MQLC("MlpPolicy", _venv(), **SMALL).learn(-5)
