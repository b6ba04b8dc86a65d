"""The env's intention option: F = 7, finite values, absent rows zero, histories per episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sb3_mqlc.common.obs_layout import X_RANGE, denormalize, y_range
from sb3_mqlc.envs import MultiAgentHighwayEnv
from sb3_mqlc.envs.intention_observation import vehicle_key
from sb3_mqlc.envs.trajectories import collect
from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.predictors import ConstantVelocityPredictor

# 2 AVs + 2 humans, V = 5: some rows are always absent
SMALL = {"controlled_vehicles": 2, "vehicles_count": 2, "duration": 5}


def make(intention, **extra):
    return gym.make("MultiAgentHighway-v0", scenario="sparse", config={**SMALL, "intention": intention, **extra})


@pytest.mark.parametrize("intention", ["constant_velocity", "polynomial", "gcn_gru", "lstm"])
def test_intention_obs_has_seven_finite_features_and_zero_absent_rows(intention):
    env = make(intention)
    assert env.observation_space.shape == (2, 5, 7)
    obs, _ = env.reset(seed=3)
    for _ in range(4):
        assert obs.shape == (2, 5, 7) and obs.dtype == np.float32
        assert np.isfinite(obs).all() and env.observation_space.contains(obs)
        absent = obs[..., 0] == 0
        assert absent.any()
        assert (obs[absent] == 0).all()  # predicted features of absent vehicles are zero too
        assert (obs[~absent][:, 5:] != 0).any()
        obs, _, terminated, truncated, _ = env.step(np.array([1, 1]))
        if terminated or truncated:
            break
    env.close()


def test_base_features_unchanged_by_intention():
    plain, with_intent = make(None), make("constant_velocity")
    a, _ = plain.reset(seed=5)
    b, _ = with_intent.reset(seed=5)
    assert a.shape[-1] == 5
    np.testing.assert_array_equal(a, b[..., :5])
    for _ in range(2):
        a = plain.step(np.array([3, 1]))[0]
        b = with_intent.step(np.array([3, 1]))[0]
        np.testing.assert_array_equal(a, b[..., :5])


def test_histories_follow_the_observed_rows_and_reset():
    env = MultiAgentHighwayEnv(
        "sparse",
        config={"controlled_vehicles": 2, "vehicles_count": 6, "duration": 6, "intention": "constant_velocity"},
    )
    obs, _ = env.reset(seed=0)
    first = env.observation_type.intention
    assert all(h.step == 0 for h in first.histories.agents)
    for _ in range(3):
        obs, *_ = env.step(np.array([1, 1]))
    inputs = env.observation_type.intention.last_inputs
    lanes = env.config["lanes_count"]
    for agent, ego in enumerate(env.controlled_vehicles):
        assert inputs.ids[agent][0] == vehicle_key(env.road, ego)
        present = obs[agent, :, 0] == 1
        assert (inputs.mask[agent] == present).all()
        # the current frame equals the observation's relative (x, y) (unclipped rows)
        rel = np.stack([denormalize(obs[agent, 1:, 1], *X_RANGE), denormalize(obs[agent, 1:, 2], *y_range(lanes))], -1)
        now = inputs.history[agent, -1, 1:] - inputs.history[agent, -1, 0]  # predictor frame keeps road y
        ok = present[1:] & (np.abs(obs[agent, 1:, 1:3]) < 1).all(-1)
        np.testing.assert_allclose(now[ok], rel[ok], atol=1e-3)
        np.testing.assert_allclose(inputs.history[agent, -1, 0], [0.0, ego.position[1]], atol=1e-9)
        np.testing.assert_allclose(inputs.origins[agent], [ego.position[0], 0.0])
        # pred features are the constant-velocity prediction relative to the ego, normalised
        cv = ConstantVelocityPredictor().predict(inputs.history[agent], inputs.mask[agent])
        cv = cv - np.array([0.0, ego.position[1]])
        expect = np.stack([cv[:, 0] / X_RANGE[1], cv[:, 1] / y_range(lanes)[1]], -1)
        np.testing.assert_allclose(obs[agent, :, 5:], np.clip(expect, -1, 1) * present[:, None], atol=1e-5)
    # identities in each agent's history are the vehicles it observes now
    known = {vehicle_key(env.road, v) for v in env.road.vehicles}
    assert all(set(h._tracks) <= known for h in env.observation_type.intention.histories.agents)
    env.reset(seed=1)
    fresh = env.observation_type.intention
    assert fresh is not first
    assert all(h.step == 0 and max(h.known_frames(k) for k in h._tracks) == 1 for h in fresh.histories.agents)


def test_bad_intention_values():
    with pytest.raises(ValueError, match="intention must be"):
        MultiAgentHighwayEnv("sparse", config={**SMALL, "intention": "kalman"})
    with pytest.raises(FileNotFoundError, match="does not exist"):
        MultiAgentHighwayEnv("sparse", config={**SMALL, "intention": "/nonexistent/weights.pt"})
    with pytest.raises(ValueError, match="vehicles"):
        MultiAgentHighwayEnv("sparse", config={**SMALL, "intention": "gcn_gru", "observed_vehicles": 4})


def test_collect_records_targets_one_step_ahead(tmp_path):
    data = collect("sparse", episodes=2, seed=7, config=dict(SMALL))
    assert data.history.shape[1:] == (3, 5, 2) and data.target.shape[1:] == (5, 2)
    assert set(data.episode.tolist()) == {7, 8} and data.meta["policy"] == "random_idle"
    assert (data.target[~data.mask] == 0).all()
    np.testing.assert_allclose(data.history[:, -1, 0, 0], 0.0)  # x relative to the ego, road y
    # at episode start every vehicle is a newcomer: the CV prediction is p + v*1s, close to the truth
    err = np.linalg.norm(ConstantVelocityPredictor().predict(data.history, data.mask) - data.target, axis=-1)
    assert err[data.mask].mean() < 5.0
    path = data.save(tmp_path / "d.npz")
    again = TrajectoryDataset.load(path)
    np.testing.assert_array_equal(again.history, data.history)
    assert again.meta == data.meta
    rest, held = again.split_episodes(0.5, seed=0)
    assert len(rest) + len(held) == len(again) and not set(rest.episodes) & set(held.episodes)


def test_mqlc_learns_and_predicts_on_the_seven_feature_observation():
    from sb3_mqlc import MQLC

    env = make("gcn_gru", duration=6)
    model = MQLC("MultiAgentHighway", env, learning_starts=10, batch_size=8, buffer_size=100, seed=0)
    model.learn(30)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert obs.shape == (2, 5, 7) and action.shape == (2,)
    env.close()


@pytest.mark.parametrize("intention", ["gcn_gru", "constant_velocity"])
def test_a_pickled_vec_env_with_intention_steps_like_the_original(intention):
    # A checkpoint pickles the VecEnv mid-episode; the restored copy's vehicles are new objects, so
    # histories keyed by id(vehicle) were all lost (pred_x / pred_y differed at the first step).
    import cloudpickle

    from sb3_mqlc.envs import make_joint_vec_env

    config = {"controlled_vehicles": 2, "vehicles_count": 6, "duration": 20, "intention": intention}
    original = make_joint_vec_env("sparse", n_envs=2, seed=4, config=config)
    original.reset()
    rng = np.random.default_rng(0)
    for _ in range(3):
        original.step(rng.integers(0, 5, size=(2, 2)))
    copy = cloudpickle.loads(cloudpickle.dumps(original))
    for _ in range(6):
        action = rng.integers(0, 5, size=(2, 2))
        a, ra, da, _ = original.step(action)
        b, rb, db, _ = copy.step(action)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(da, db)
    original.close()
    copy.close()


def test_vehicle_keys_are_unique_and_survive_pickling():
    import cloudpickle  # as the checkpoints pickle the VecEnv

    from sb3_mqlc.envs.intention_observation import vehicle_key

    env = make("constant_velocity")
    env.reset(seed=1)
    road = env.unwrapped.road
    keys = [vehicle_key(road, v) for v in road.vehicles]
    assert len(set(keys)) == len(keys)
    restored = cloudpickle.loads(cloudpickle.dumps(env.unwrapped))
    assert [vehicle_key(restored.road, v) for v in restored.road.vehicles] == keys
    env.close()
