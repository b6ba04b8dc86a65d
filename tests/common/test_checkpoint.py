"""Checkpoint and exact resume (sb3_mqlc.common.checkpoint) on a tiny scenario."""

from __future__ import annotations

import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import SubprocVecEnv

from sb3_mqlc import QCOMBO
from sb3_mqlc.common.checkpoint import (
    CheckpointCallback,
    latest_checkpoint,
    learn_with_checkpoints,
    list_checkpoints,
    restore_checkpoint,
    resume_latest,
)
from sb3_mqlc.envs import make_joint_vec_env
from tests.mqlc.conftest import SMALL_NETS, TINY

TOTAL, EVERY = 92, 25  # TOTAL a multiple of train_freq (4): SB3 stops at a rollout end


def build(seed: int = 0) -> QCOMBO:
    venv = make_joint_vec_env("sparse", seed=seed, config=TINY)
    return QCOMBO(
        "MlpPolicy",
        venv,
        seed=seed,
        learning_starts=10,
        buffer_size=200,
        target_update_interval=10,
        exploration_fraction=0.5,
        policy_kwargs=SMALL_NETS["MlpPolicy"],
    )


class Crash(RuntimeError):
    pass


class CrashAfterFirstCheckpoint(BaseCallback):
    """Stands for a killed process: stops the run by an exception once a checkpoint exists."""

    def __init__(self, saver: CheckpointCallback) -> None:
        super().__init__()
        self.saver = saver

    def _on_step(self) -> bool:
        if self.saver.saved:
            raise Crash
        return True


def parameters(model: QCOMBO) -> dict[str, th.Tensor]:
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def test_resumed_run_ends_with_exactly_the_uninterrupted_parameters(tmp_path):
    straight = build()
    learn_with_checkpoints(straight, TOTAL, tmp_path / "straight", EVERY)
    crashed = build()
    saver = CheckpointCallback(tmp_path / "resumed", EVERY)
    with pytest.raises(Crash):
        crashed.learn(TOTAL, callback=[saver, CrashAfterFirstCheckpoint(saver)])
    assert [p.name for p in list_checkpoints(tmp_path / "resumed")] == ["checkpoint_28"]  # first rollout start >= 25
    resumed_model = build(seed=0)
    resumed = resume_latest(resumed_model, tmp_path / "resumed")
    assert resumed is not None and resumed.num_timesteps == resumed_model.num_timesteps == 28
    assert resumed_model.replay_buffer.size() == 28
    learn_with_checkpoints(resumed_model, TOTAL, tmp_path / "resumed", EVERY, resumed=resumed)
    assert resumed_model.num_timesteps == straight.num_timesteps == TOTAL
    assert resumed_model._n_updates == straight._n_updates > 0
    assert resumed_model.exploration_rate == straight.exploration_rate
    a, b = parameters(straight), parameters(resumed_model)
    assert all(th.equal(a[k], b[k]) for k in a), [k for k in a if not th.equal(a[k], b[k])]
    for key, state in straight.policy.optimizer.state_dict()["state"].items():
        assert th.equal(state["exp_avg"], resumed_model.policy.optimizer.state_dict()["state"][key]["exp_avg"])


def test_only_the_last_checkpoints_are_kept_and_extra_state_returns(tmp_path):
    model = build()
    calls = []

    def extra() -> dict:
        calls.append(model.num_timesteps)
        return {"curve": list(calls)}

    learn_with_checkpoints(model, TOTAL, tmp_path, EVERY, extra=extra, keep=2)
    names = [p.name for p in list_checkpoints(tmp_path)]
    assert names == ["checkpoint_52", "checkpoint_76"]  # 28 was deleted; rollouts are 4 steps long
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp")]
    restored = restore_checkpoint(build(), latest_checkpoint(tmp_path))
    assert restored.extra == {"curve": [28, 52, 76]}


def test_resume_with_other_settings_is_refused(tmp_path):
    model = build()
    learn_with_checkpoints(model, 40, tmp_path, EVERY, settings={"reg_coef": 0.3})
    with pytest.raises(ValueError, match="other settings"):
        resume_latest(build(), tmp_path, settings={"reg_coef": 0.5})
    with pytest.raises(ValueError, match="every must be >= 1"):
        CheckpointCallback(tmp_path, 0)


def test_subproc_envs_resume_without_loss_but_with_a_warning(tmp_path):
    """SubprocVecEnv: the envs' state is in other processes, so the resumed run restarts their
    episodes; it still continues the same model, optimisers, buffer and step count."""

    def subproc_model() -> QCOMBO:
        venv = make_joint_vec_env("sparse", seed=0, config=TINY, vec_env_cls=SubprocVecEnv)
        return QCOMBO(
            "MlpPolicy", venv, seed=0, learning_starts=10, buffer_size=200, policy_kwargs=SMALL_NETS["MlpPolicy"]
        )

    first = subproc_model()
    saver = CheckpointCallback(tmp_path, 20)
    with pytest.warns(UserWarning, match="cannot be pickled"), pytest.raises(Crash):
        first.learn(TOTAL, callback=[saver, CrashAfterFirstCheckpoint(saver)])
    first.get_env().close()
    model = subproc_model()
    resumed = resume_latest(model, tmp_path)
    assert resumed is not None and resumed.num_timesteps == model.num_timesteps == 20
    assert model._last_obs is None  # learn() resets the envs
    updates_before = model._n_updates
    with pytest.warns(UserWarning, match="cannot be pickled"):
        learn_with_checkpoints(model, TOTAL, tmp_path, 20, resumed=resumed)
    assert model.num_timesteps == TOTAL
    assert model.replay_buffer.size() == TOTAL  # every transition before and after the checkpoint kept
    assert model._n_updates == (TOTAL - 8) // 4 and updates_before == (20 - 8) // 4  # one per rollout end past 10
    model.get_env().close()
