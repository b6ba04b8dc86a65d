"""MQLC / QCOMBO: losses, learning runs, SB3 integration, save/load, errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import SubprocVecEnv

from sb3_mqlc import MQLC, QCOMBO
from sb3_mqlc.common.buffers import JointReplayBufferSamples
from tests.helpers import SMALL_NETS, TINY, SpacesEnv, joint_box, make_tiny_env


def small(policy: str = "MultiAgentHighway", **kwargs) -> dict:
    return dict(policy_kwargs=SMALL_NETS[policy], learning_starts=20, buffer_size=500, **kwargs)


def fixed_batch(n_agents: int = 2) -> JointReplayBufferSamples:
    gen = th.Generator().manual_seed(0)
    obs = th.rand(2, n_agents, 5, 5, generator=gen) * 2 - 1
    obs[..., 0] = 1.0
    next_obs = th.rand(2, n_agents, 5, 5, generator=gen) * 2 - 1
    next_obs[..., 0] = 1.0
    agent_rewards = th.tensor([[0.5, 0.7], [0.2, -1.0]])
    return JointReplayBufferSamples(
        observations=obs,
        actions=th.tensor([[1, 2], [4, 0]]),
        next_observations=next_obs,
        dones=th.tensor([[0.0], [1.0]]),
        rewards=agent_rewards.sum(1, keepdim=True),
        agent_rewards=agent_rewards,
    )


def set_constant_head(net, bias) -> None:
    """Make a Q network output ``bias`` for every observation."""
    with th.no_grad():
        net.q_net[-1].weight.zero_()
        net.q_net[-1].bias.copy_(th.as_tensor(bias))


def test_losses_equal_hand_computed_values(tiny_env):
    model = MQLC("MultiAgentHighway", tiny_env, **small())
    set_constant_head(model.individual_q, [0.0, 0.1, 0.2, 0.3, 0.4])
    set_constant_head(model.individual_q_target, [1.0, 0.0, 0.0, 0.0, 0.0])  # greedy next action (0, 0)
    set_constant_head(model.global_q, th.arange(25) * 0.01)
    target_glo = th.zeros(25)
    target_glo[0] = 2.0
    set_constant_head(model.global_q_target, target_glo)
    losses = model.compute_losses(fixed_batch())
    # L_ind: targets r + 0.8 * 1.0 (env 0) and r (env 1, terminal); Q at a = (1,2), (4,0)
    l_ind = ((1.3 - 0.1) ** 2 + (1.5 - 0.2) ** 2 + (0.2 - 0.4) ** 2 + (-1.0 - 0.0) ** 2) / 4
    # L_glo: joint indices 1 + 5*2 = 11 and 4; targets 1.2 + 0.8 * Q̂(s', (0,0)) = 2.8 and -0.8
    l_glo = ((2.8 - 0.11) ** 2 + (-0.8 - 0.04) ** 2) / 2
    # L_reg: Q_omega(s, a) - (Q_theta(o_1, a_1) + Q_theta(o_2, a_2)), k_i = 1
    l_reg = ((0.11 - 0.3) ** 2 + (0.04 - 0.4) ** 2) / 2
    assert losses["loss_ind"].item() == pytest.approx(l_ind, rel=1e-5)
    assert losses["loss_glo"].item() == pytest.approx(l_glo, rel=1e-5)
    assert losses["loss_reg"].item() == pytest.approx(l_reg, rel=1e-5)
    assert losses["loss"].item() == pytest.approx(l_glo + l_ind + 0.3 * l_reg, rel=1e-5)


def test_losses_match_a_loop_reference_with_real_networks(tiny_env):
    model = MQLC("MlpPolicy", tiny_env, agent_weights=[0.5, 2.0], **small("MlpPolicy"))
    batch = fixed_batch()
    losses = model.compute_losses(batch)
    ind, ind_t, glo, glo_t = model.individual_q, model.individual_q_target, model.global_q, model.global_q_target
    with th.no_grad():
        li, lg, lr = [], [], []
        for b in range(2):
            d = float(batch.dones[b, 0])
            q_taken, greedy_next = [], []
            for i in range(2):
                q = ind(batch.observations[b, i][None])[0]
                q_next = ind_t(batch.next_observations[b, i][None])[0]
                a_i = int(batch.actions[b, i])
                li.append((float(batch.agent_rewards[b, i]) + 0.8 * (1 - d) * float(q_next.max()) - float(q[a_i])) ** 2)
                q_taken.append(float(q[a_i]))
                greedy_next.append(int(q_next.argmax()))
            j = int(batch.actions[b, 0]) + 5 * int(batch.actions[b, 1])
            j_next = greedy_next[0] + 5 * greedy_next[1]
            q_glo = float(glo(batch.observations[b][None])[0, j])
            y = float(batch.rewards[b, 0]) + 0.8 * (1 - d) * float(glo_t(batch.next_observations[b][None])[0, j_next])
            lg.append((y - q_glo) ** 2)
            lr.append((q_glo - (0.5 * q_taken[0] + 2.0 * q_taken[1])) ** 2)
    assert losses["loss_ind"].item() == pytest.approx(np.mean(li), rel=1e-4)
    assert losses["loss_glo"].item() == pytest.approx(np.mean(lg), rel=1e-4)
    assert losses["loss_reg"].item() == pytest.approx(np.mean(lr), rel=1e-4)


def test_regulariser_gradient_reaches_both_networks(tiny_env):
    model = MQLC("MultiAgentHighway", tiny_env, **small())
    model.compute_losses(fixed_batch())["loss_reg"].backward()
    for net in (model.individual_q, model.global_q):
        grads = [p.grad for p in net.parameters() if p.grad is not None]
        assert grads and sum(float(g.abs().sum()) for g in grads) > 0
    for net in (model.individual_q_target, model.global_q_target):
        assert all(p.grad is None for p in net.parameters())


@pytest.mark.parametrize("arbitration", ["priority", "individual", "global"])
@pytest.mark.parametrize("policy", ["MultiAgentHighway", "MlpPolicy"])
def test_learn_each_mode_and_policy(tiny_env, policy, arbitration):
    model = MQLC(policy, tiny_env, arbitration=arbitration, target_update_interval=10, seed=0, **small(policy))
    model.learn(60)
    logged = model.logger.name_to_value
    for key in (
        "train/loss_ind",
        "train/loss_glo",
        "train/loss_reg",
        "train/n_updates",
        "rollout/urgency_mean",
        "rollout/high_priority_fraction",
        "rollout/exploration_rate",
    ):
        assert key in logged, key
    assert np.isfinite(logged["train/loss"]) and model._n_updates > 0
    obs, _ = tiny_env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and tiny_env.action_space.contains(action)


def test_boltzmann_exploration_and_schedules(tiny_env):
    model = MQLC(
        "MlpPolicy",
        tiny_env,
        exploration="boltzmann",
        learning_rate=lambda p: 1e-3 * p,
        global_learning_rate=lambda p: 1e-2 * p,
        **small("MlpPolicy"),
    )
    model.learn(50)
    assert model.policy.temperature is not None and model.policy.exploration_rate == 0.0
    assert model.policy.global_optimizer.param_groups[0]["lr"] < 1e-2
    assert model.policy.optimizer.param_groups[0]["lr"] < 1e-3


def test_qcombo_is_individual_arbitration_without_graph(tiny_env):
    model = QCOMBO(env=tiny_env, **small("MlpPolicy"))
    assert model.arbitration == "individual" and model.policy.arbitration == "individual"
    assert type(model.individual_q.features_extractor).__name__ == "HOriExtractor"
    model.learn(30)


def test_defaults_from_table_3():
    env = SpacesEnv(joint_box(3), spaces.MultiDiscrete([5, 5, 5]))
    model = MQLC("MultiAgentHighway", env, device="cpu")
    assert (model.buffer_size, model.batch_size, model.gamma, model.reg_coef) == (15_000, 32, 0.8, 0.3)
    assert model.policy.optimizer.param_groups[0]["lr"] == 5e-4
    assert model.policy.global_optimizer.param_groups[0]["lr"] == 5e-3
    assert (model.speed_variance_weight, model.urgency_threshold, model.top_n) == (2.0, 1.0, 2)
    assert model.global_q.q_net[-1].out_features == 125 and model.individual_q.q_net[-1].in_features == 520


def test_urgency_kwargs_alpha_is_kept_and_a_conflict_is_an_error():
    # regression: the top-level default (2.0) used to override urgency_kwargs' alpha silently
    env = SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5]))
    model = MQLC("MlpPolicy", env, urgency_kwargs={"speed_variance_weight": 3.0}, **small("MlpPolicy"))
    assert model.speed_variance_weight == 3.0 and model.policy.urgency_config.speed_variance_weight == 3.0
    assert MQLC("MlpPolicy", env, speed_variance_weight=0.5, **small("MlpPolicy")).speed_variance_weight == 0.5
    with pytest.raises(ValueError, match="speed_variance_weight=5.0 but urgency_kwargs has speed_variance_weight=3.0"):
        MQLC("MlpPolicy", env, speed_variance_weight=5.0, urgency_kwargs={"speed_variance_weight": 3.0})


def test_policy_owns_arbitration_settings_and_the_algorithm_aliases_them(tiny_env, tmp_path):
    model = MQLC("MlpPolicy", tiny_env, arbitration="global", top_n=3, urgency_threshold=0.5, **small("MlpPolicy"))
    assert (model.policy.arbitration, model.policy.top_n, model.policy.urgency_threshold) == ("global", 3, 0.5)
    model.top_n, model.urgency_threshold = 1, 2.0
    assert (model.policy.top_n, model.policy.urgency_threshold) == (1, 2.0)
    with pytest.raises(ValueError, match=r"top_n must be an integer in \[1, 5\], got 9"):
        model.top_n = 9
    with pytest.raises(ValueError, match="arbitration must be one of"):
        model.set_arbitration("vote")
    model.set_arbitration("individual")
    model.save(tmp_path / "m")
    loaded = MQLC.load(tmp_path / "m", device="cpu")
    assert (loaded.arbitration, loaded.top_n, loaded.urgency_threshold) == ("individual", 1, 2.0)


def test_models_saved_with_algorithm_owned_settings_load_them_into_the_policy():
    from sb3_mqlc.mqlc.mqlc import _adopt_legacy_arbitration_settings

    # what MQLC.load put in the algorithm's __dict__ from a zip saved before the policy owned them
    attributes = {"arbitration": "global", "top_n": 3, "urgency_threshold": 0.7, "speed_variance_weight": 1.5}
    attributes["urgency_kwargs"], attributes["gamma"] = {"density_radius": 10.0}, 0.8
    policy_kwargs = {"net_arch": [8]}
    _adopt_legacy_arbitration_settings(attributes, policy_kwargs)
    assert attributes == {"gamma": 0.8}
    assert policy_kwargs == {
        "net_arch": [8],
        "arbitration": "global",
        "top_n": 3,
        "urgency_threshold": 0.7,
        "urgency_kwargs": {"density_radius": 10.0, "speed_variance_weight": 1.5},
    }


def test_env_id_string():
    model = MQLC("MlpPolicy", "MultiAgentHighway-v0", device="cpu", **small("MlpPolicy"))
    assert model.n_agents == 3 and model.env.num_envs == 1


def test_subproc_vec_env_two_envs():
    # "module:id" makes gymnasium import sb3_mqlc (which registers the id) in the worker processes
    venv = make_vec_env(
        "sb3_mqlc:MultiAgentHighway-v0",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        env_kwargs=dict(scenario="sparse", config=TINY),
    )
    try:
        model = MQLC("MlpPolicy", venv, **small("MlpPolicy"))
        model.learn(60)
        assert model.num_timesteps >= 60 and model.replay_buffer.agent_rewards.shape[1:] == (2, 2)
        actions, _ = model.predict(venv.reset(), deterministic=True)
        assert actions.shape == (2, 2)
    finally:
        venv.close()


def test_callbacks_progress_bar_evaluate_policy(tiny_env, tmp_path):
    model = MQLC("MlpPolicy", tiny_env, **small("MlpPolicy"))
    model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    eval_cb = EvalCallback(Monitor(make_tiny_env()), eval_freq=40, n_eval_episodes=1, log_path=str(tmp_path / "eval"))
    ckpt_cb = CheckpointCallback(save_freq=40, save_path=str(tmp_path / "ckpt"))
    model.learn(80, callback=[eval_cb, ckpt_cb], progress_bar=True)
    assert list((tmp_path / "ckpt").glob("*.zip")) and (tmp_path / "eval" / "evaluations.npz").exists()
    mean, _ = evaluate_policy(model, Monitor(make_tiny_env()), n_eval_episodes=2)
    assert np.isfinite(mean)


def test_save_load_identical_predict_and_optimizers(tiny_env, tmp_path):
    model = MQLC("MultiAgentHighway", tiny_env, seed=0, **small())
    model.learn(40)
    model.save(tmp_path / "m")
    model.save_replay_buffer(tmp_path / "buf")
    loaded = MQLC.load(tmp_path / "m", env=tiny_env, device="cpu")
    obs = np.stack([tiny_env.reset(seed=s)[0] for s in range(5)])
    assert np.array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    for name in ("optimizer", "global_optimizer"):
        saved, restored = getattr(model.policy, name).state_dict(), getattr(loaded.policy, name).state_dict()
        assert saved["param_groups"][0]["lr"] == restored["param_groups"][0]["lr"]
        assert th.equal(saved["state"][0]["exp_avg"], restored["state"][0]["exp_avg"])
    for a, b in zip(model.global_q_target.parameters(), loaded.global_q_target.parameters()):
        assert th.equal(a, b)
    loaded.load_replay_buffer(tmp_path / "buf")
    assert np.array_equal(loaded.replay_buffer.agent_rewards, model.replay_buffer.agent_rewards)
    loaded.learn(20, reset_num_timesteps=False)
    loaded.set_arbitration("global")
    assert loaded.policy.arbitration == "global"


def test_load_with_other_agent_count_says_both(tiny_env, tmp_path):
    model = MQLC("MlpPolicy", tiny_env, **small("MlpPolicy"))
    model.save(tmp_path / "m")
    with pytest.raises(ValueError, match=r"2 agents.*3 agents"):
        MQLC.load(tmp_path / "m", env=make_tiny_env(controlled_vehicles=3, vehicles_count=3))


def test_same_seed_same_parameters(tiny_env):
    params = []
    for _ in range(2):
        model = MQLC("MultiAgentHighway", make_tiny_env(), seed=7, **small())
        model.learn(50)
        params.append([p.detach().clone() for p in model.policy.parameters()])
    assert all(th.equal(a, b) for a, b in zip(*params))


def test_space_errors():
    with pytest.raises(TypeError, match="MultiDiscrete"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(1), spaces.Discrete(5)))
    with pytest.raises(ValueError, match="same number of actions"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 3])))
    with pytest.raises(ValueError, match="global Q head"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(7), spaces.MultiDiscrete([5] * 7)))
    with pytest.raises(ValueError, match="global Q head"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(3), spaces.MultiDiscrete([5] * 3)), max_joint_actions=100)
    with pytest.raises(ValueError, match="arbitration"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5])), arbitration="vote")
    with pytest.raises(ValueError, match="agent_weights"):
        MQLC("MlpPolicy", SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5])), agent_weights=[1.0, 2.0, 3.0])
