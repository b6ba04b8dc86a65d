"""VDN and QMIX: losses against hand-computed batches, the mixer's monotonicity, SB3's API."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor

from sb3_mqlc import QMIX, VDN
from sb3_mqlc.qmix import QMixer
from tests.helpers import SMALL_NETS, SpacesEnv, joint_box, make_tiny_env
from tests.mqlc.test_mqlc import fixed_batch, set_constant_head, small

ALGOS = (VDN, QMIX)


def set_constant_mixer(mixer: QMixer, w_1, b_1, w_final, v: float) -> None:
    """Make every hypernetwork output a constant (zero last-layer weights, the constant as bias)."""
    with th.no_grad():
        for layer, bias in (
            (mixer.hyper_w_1[-1], th.as_tensor(w_1, dtype=th.float32).reshape(-1)),
            (mixer.hyper_b_1, th.as_tensor(b_1, dtype=th.float32)),
            (mixer.hyper_w_final[-1], th.as_tensor(w_final, dtype=th.float32)),
            (mixer.V[-1], th.tensor([v])),
        ):
            layer.weight.zero_()
            layer.bias.copy_(bias)


def test_vdn_loss_equals_hand_computed_value(tiny_env):
    model = VDN("MultiAgentHighway", tiny_env, **small())
    set_constant_head(model.individual_q, [0.0, 0.1, 0.2, 0.3, 0.4])
    set_constant_head(model.individual_q_target, [1.0, 0.0, 0.5, 0.0, 0.0])  # max 1.0 for each agent
    losses = model.compute_losses(fixed_batch())
    # actions (1, 2) and (4, 0): Q_tot = 0.1 + 0.2 and 0.4 + 0.0; R = 1.2 and -0.8 (terminal)
    expected = ((1.2 + 0.8 * (1.0 + 1.0) - 0.3) ** 2 + (-0.8 - 0.4) ** 2) / 2
    assert losses["loss"].item() == pytest.approx(expected, rel=1e-5)
    assert losses["q_tot"].item() == pytest.approx(0.35, rel=1e-5)


def test_qmix_mixer_equals_hand_computed_value():
    mixer = QMixer(n_agents=2, state_dim=6, embed_dim=2, hypernet_embed=4)
    # W_1 = |[[1, -2], [0.5, 1]]|, b_1 = (0.1, -3), w_final = |(2, -1)|, V = 0.5
    set_constant_mixer(mixer, [[1.0, -2.0], [0.5, 1.0]], [0.1, -3.0], [2.0, -1.0], 0.5)
    q = th.tensor([[0.3, 0.4], [-1.0, 2.0]])
    out = mixer(q, th.randn(2, 6))

    def elu(x: float) -> float:
        return x if x > 0 else float(np.expm1(x))

    expected = []
    for q1, q2 in q.tolist():
        h1, h2 = elu(q1 * 1.0 + q2 * 0.5 + 0.1), elu(q1 * 2.0 + q2 * 1.0 - 3.0)
        expected.append(2.0 * h1 + 1.0 * h2 + 0.5)
    np.testing.assert_allclose(out.detach().numpy().reshape(-1), expected, rtol=1e-6)


def test_qmix_loss_equals_hand_computed_value(tiny_env):
    model = QMIX("MlpPolicy", tiny_env, policy_kwargs=dict(SMALL_NETS["MlpPolicy"], mixer_kwargs={"embed_dim": 1}))
    set_constant_head(model.individual_q, [0.0, 0.1, 0.2, 0.3, 0.4])
    set_constant_head(model.individual_q_target, [1.0, 0.0, 0.5, 0.0, 0.0])
    # Q_tot = 3 * elu(2 q_1 + 1 q_2 + 0.5) - 1, target mixer: 1 * elu(q_1 + q_2) + 0
    set_constant_mixer(model.mixer, [2.0, 1.0], [0.5], [3.0], -1.0)
    set_constant_mixer(model.mixer_target, [1.0, 1.0], [0.0], [1.0], 0.0)
    losses = model.compute_losses(fixed_batch())
    q_tot = [3 * (2 * 0.1 + 0.2 + 0.5) - 1, 3 * (2 * 0.4 + 0.0 + 0.5) - 1]
    targets = [1.2 + 0.8 * (1.0 + 1.0), -0.8]
    expected = np.mean([(t - q) ** 2 for t, q in zip(targets, q_tot)])
    assert losses["loss"].item() == pytest.approx(expected, rel=1e-5)


def test_qmix_is_monotonic_in_every_agent_value():
    th.manual_seed(0)
    mixer = QMixer(n_agents=4, state_dim=10)
    q = th.randn(64, 4, requires_grad=True)
    mixer(q, th.randn(64, 10)).sum().backward()
    assert q.grad is not None and bool((q.grad >= 0).all()) and float(q.grad.abs().sum()) > 0


@pytest.mark.parametrize("cls", ALGOS)
@pytest.mark.parametrize("policy", ["MultiAgentHighway", "MlpPolicy"])
def test_learn_logs_and_predicts(tiny_env, cls, policy):
    model = cls(policy, tiny_env, target_update_interval=10, seed=0, **small(policy))
    model.learn(60)
    logged = model.logger.name_to_value
    for key in ("train/loss", "train/q_tot", "train/n_updates"):
        assert key in logged, key
    assert np.isfinite(logged["train/loss"]) and model._n_updates > 0
    assert model.exploration_rate == model.policy.exploration_rate == pytest.approx(0.05)  # end of the schedule
    assert type(model.individual_q.features_extractor).__name__ == (
        "MQLCExtractor" if policy == "MultiAgentHighway" else "HOriExtractor"
    )
    obs, _ = tiny_env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    greedy = model.policy.individual_q_values(th.as_tensor(obs[None])).argmax(-1)[0].numpy()
    np.testing.assert_array_equal(action, greedy)  # decentralised greedy execution


@pytest.mark.parametrize("cls", ALGOS)
def test_same_seed_same_parameters(cls):
    params = []
    for _ in range(2):
        model = cls("MlpPolicy", make_tiny_env(), seed=3, **small("MlpPolicy"))
        model.learn(50)
        params.append([p.detach().clone() for p in model.policy.parameters()])
    assert all(th.equal(a, b) for a, b in zip(*params))


@pytest.mark.parametrize("cls", ALGOS)
def test_save_load_identical_predict_and_targets(tiny_env, tmp_path, cls):
    model = cls("MultiAgentHighway", tiny_env, seed=0, **small())
    model.learn(40)
    model.save(tmp_path / "m")
    loaded = cls.load(tmp_path / "m", env=tiny_env, device="cpu")
    assert type(loaded.policy) is type(model.policy)
    obs = np.stack([tiny_env.reset(seed=s)[0] for s in range(5)])
    assert np.array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    for a, b in zip(model.policy.parameters(), loaded.policy.parameters()):
        assert th.equal(a, b)
    for a, b in zip(model.mixer_target.parameters(), loaded.mixer_target.parameters()):
        assert th.equal(a, b)
    saved, restored = model.policy.optimizer.state_dict(), loaded.policy.optimizer.state_dict()
    assert th.equal(saved["state"][0]["exp_avg"], restored["state"][0]["exp_avg"])
    loaded.learn(20, reset_num_timesteps=False)


def test_callbacks_and_csv_logger(tiny_env, tmp_path):
    model = QMIX("MlpPolicy", tiny_env, **small("MlpPolicy"))
    model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    eval_cb = EvalCallback(Monitor(make_tiny_env()), eval_freq=40, n_eval_episodes=1, log_path=str(tmp_path / "eval"))
    ckpt_cb = CheckpointCallback(save_freq=40, save_path=str(tmp_path / "ckpt"))
    model.learn(80, callback=[eval_cb, ckpt_cb])
    assert list((tmp_path / "ckpt").glob("*.zip")) and (tmp_path / "eval" / "evaluations.npz").exists()
    assert "train/loss" in (tmp_path / "log" / "progress.csv").read_text().splitlines()[0]


def test_vdn_has_no_joint_action_bound():
    env = SpacesEnv(joint_box(8), spaces.MultiDiscrete([5] * 8))  # 5^8 joint actions: fine without a global head
    model = VDN("MlpPolicy", env, device="cpu", **small("MlpPolicy"))
    assert model.policy.n_agents == 8 and not list(model.mixer.parameters())


def test_errors():
    with pytest.raises(TypeError, match="MultiDiscrete"):
        VDN("MlpPolicy", SpacesEnv(joint_box(1), spaces.Discrete(5)))
    with pytest.raises(ValueError, match="embed_dim"):
        QMIX(
            "MlpPolicy",
            SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5])),
            policy_kwargs={"mixer_kwargs": {"embed_dim": 0}},
        )
    with pytest.raises(ValueError, match="target_update_interval"):
        VDN("MlpPolicy", SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5])), target_update_interval=0)


def test_compare_has_vdn_and_qmix_rows(tmp_path):
    import json

    from sb3_mqlc.cli import main

    config = json.dumps({"controlled_vehicles": 2, "vehicles_count": 3, "duration": 4})
    args = ["compare", "--scenario", "sparse", "--algos", "vdn", "qmix", "--timesteps", "8", "--seeds", "1"]
    args += ["--eval-episodes", "1", "--eval-points", "1", "--curve-episodes", "1", "--config", config]
    main([*args, "--out", str(tmp_path)])
    table = (tmp_path / "table.md").read_text()
    assert "VDN" in table and "QMIX" in table
    saved = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.zip"))
    assert any("qmix" in p for p in saved) and any("vdn" in p for p in saved), saved
    for path in tmp_path.rglob("*.zip"):
        (QMIX if "qmix" in path.relative_to(tmp_path).as_posix() else VDN).load(path, device="cpu")


@pytest.mark.parametrize("cls", ALGOS)
def test_load_with_other_agent_count_says_both(tiny_env, tmp_path, cls):
    cls("MlpPolicy", tiny_env, **small("MlpPolicy")).save(tmp_path / "m")  # the base class's check, as MQLC's
    with pytest.raises(ValueError, match=r"2 agents.*3 agents"):
        cls.load(tmp_path / "m", env=make_tiny_env(controlled_vehicles=3, vehicles_count=3))


def test_learn_refuses_a_bad_step_count(tiny_env):
    model = VDN("MlpPolicy", tiny_env, **small("MlpPolicy"))
    with pytest.raises(ValueError, match="total_timesteps"):
        model.learn(-1)
    with pytest.raises(TypeError, match="total_timesteps"):
        model.learn(2.5)  # type: ignore[arg-type]


@pytest.mark.parametrize("cls", ALGOS)
@pytest.mark.parametrize(
    ("value", "error"),
    [(float("inf"), ValueError), (0.0, ValueError), ("0.001", TypeError), (np.float32("nan"), ValueError)],
)
def test_bad_learning_rates_name_the_field(tiny_env, cls, value, error):
    # VDN / QMIX accepted inf and 0 and answered "0.001" with SB3's bare AssertionError
    with pytest.raises(error, match="learning_rate must be a finite number > 0.0"):
        cls("MlpPolicy", tiny_env, learning_rate=value)


@pytest.mark.parametrize("cls", ALGOS)
def test_a_numpy_scalar_learning_rate_is_a_learning_rate(tiny_env, cls):
    model = cls("MlpPolicy", tiny_env, learning_rate=np.float32(1e-3), **small("MlpPolicy"))
    assert isinstance(model.learning_rate, float) and model.learning_rate == pytest.approx(1e-3)
    model.learn(8)


@pytest.mark.parametrize("cls", ALGOS)
def test_a_schedule_never_sees_negative_progress(tiny_env, cls):
    # learn(30) with train_freq=4 collects 32 steps: SB3's progress reaches -0.067 and
    # `lambda p: 1e-3 * p` handed the optimiser a negative learning rate
    seen: list[float] = []

    def schedule(progress: float) -> float:
        seen.append(progress)
        return 1e-3 * max(progress, 1e-6)

    model = cls(
        "MlpPolicy", tiny_env, learning_rate=schedule, **{**small("MlpPolicy"), "learning_starts": 0, "train_freq": 4}
    )
    model.learn(30)
    assert model.num_timesteps == 32 and min(seen) >= 0.0
