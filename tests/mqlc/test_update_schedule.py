"""The authors' update schedule (``update_schedule="authors"``) against the arithmetic of their loop.

Their rl-agents ``AbstractDQNAgent.record`` makes, per joint transition once the memory holds a
batch: one step of the individual net on ``batch_size`` agent transitions, one of the global net on
``batch_size`` joint transitions and one of the individual net on ``lambda * L_reg`` over that joint
batch; both targets are copied every ``target_update`` of those steps.
"""

from __future__ import annotations

from collections import Counter

import pytest
import torch as th

from sb3_mqlc import MQLC
from sb3_mqlc.envs import make_joint_vec_env
from tests.helpers import SMALL_NETS, TINY

JOINT_STEPS, LEARNING_STARTS, BATCH, TARGET_EVERY = 40, 10, 8, 5


def counted_run(schedule: str, **kwargs) -> tuple[MQLC, Counter, list[tuple[int, ...]]]:
    venv = make_joint_vec_env("sparse", seed=0, config=TINY)
    model = MQLC(
        "MlpPolicy",
        venv,
        update_schedule=schedule,
        learning_starts=LEARNING_STARTS,
        batch_size=BATCH,
        target_update_interval=TARGET_EVERY,
        policy_kwargs=SMALL_NETS["MlpPolicy"],
        seed=0,
        device="cpu",
        **kwargs,
    )
    counts: Counter = Counter()
    shapes: list[tuple[int, ...]] = []
    sample = model.replay_buffer.sample

    def counted_sample(batch_size, env=None):
        counts[f"sample_{batch_size}"] += 1
        return sample(batch_size, env=env)

    model.replay_buffer.sample = counted_sample
    for name, optimizer in (("ind", model.policy.optimizer), ("glo", model.policy.global_optimizer)):
        optimizer.register_step_post_hook(lambda *_, name=name: counts.update([f"step_{name}"]))
    update_targets = model._update_targets

    def counted_update_targets():
        counts["targets"] += 1
        update_targets()

    model._update_targets = counted_update_targets
    model.individual_q.register_forward_pre_hook(
        lambda _, args: shapes.append(tuple(args[0].shape)) if th.is_grad_enabled() else None
    )
    model.learn(JOINT_STEPS)
    return model, counts, shapes


def test_authors_schedule_counts_steps_samples_and_target_updates():
    model, counts, shapes = counted_run("authors", train_freq=1, gradient_steps=1)
    steps = JOINT_STEPS - LEARNING_STARTS  # SB3 trains after each env step past learning_starts
    assert model._n_updates == steps
    assert counts["sample_8"] == 2 * steps  # an agent batch and a joint batch per step
    assert counts["step_ind"] == 2 * steps  # L_ind, then lambda * L_reg
    assert counts["step_glo"] == steps
    assert counts["targets"] == steps // TARGET_EVERY  # counted in gradient steps
    n_agents = model.n_agents
    # the gradient passes through the individual net: B agent transitions (L_ind), B * N (L_reg)
    assert set(shapes) == {
        (BATCH, *model.observation_space.shape[1:]),
        (BATCH * n_agents, *model.observation_space.shape[1:]),
    }


def test_combined_schedule_is_one_step_of_both_nets_per_update():
    model, counts, _ = counted_run("combined")  # train_freq 4, gradient_steps 1 (the defaults)
    steps = JOINT_STEPS // 4 - LEARNING_STARTS // 4  # rollouts end at 4, 8, ...; those past learning_starts train
    assert model._n_updates == steps
    assert counts["sample_8"] == steps and counts["step_ind"] == counts["step_glo"] == steps
    assert counts["targets"] == JOINT_STEPS // TARGET_EVERY  # counted in env steps, as SB3's DQN


def test_authors_schedule_is_deterministic_and_survives_save_load(tmp_path):
    a, _, _ = counted_run("authors", train_freq=1)
    b, _, _ = counted_run("authors", train_freq=1)
    for key, value in a.policy.state_dict().items():
        assert th.equal(value, b.policy.state_dict()[key]), key
    a.save(tmp_path / "m.zip")
    assert MQLC.load(tmp_path / "m.zip", device="cpu").update_schedule == "authors"


def test_unknown_update_schedule_is_refused():
    venv = make_joint_vec_env("sparse", seed=0, config=TINY)
    with pytest.raises(ValueError, match="update_schedule"):
        MQLC("MlpPolicy", venv, update_schedule="theirs")


@pytest.mark.parametrize("name", ["mqlc-authors", "qcombo-authors", "vdn-authors", "qmix-authors", "dqn-authors"])
def test_authors_rows_train_once_per_joint_transition(name):
    from sb3_mqlc.experiments.algos import get_algo

    spec = get_algo(name)
    venv = make_joint_vec_env("sparse", seed=0, config=TINY)
    model = spec.build(venv, 0, {})
    assert (model.train_freq.frequency, model.gradient_steps) == (1, 1)
    n_agents = venv.action_space.nvec.size
    # SB3's DQN counts the interval in agent steps (N per joint transition): 50 gradient steps each way
    assert model.target_update_interval == (50 * n_agents if name == "dqn-authors" else 50)
    assert getattr(model, "update_schedule", "authors") == "authors"
    assert spec.label.endswith("(authors' schedule)")


def test_authors_row_keeps_its_replay_ratio_with_several_envs():
    from sb3_mqlc.experiments.algos import get_algo

    venv = make_joint_vec_env("sparse", n_envs=4, seed=0, config=TINY)
    model = get_algo("qcombo-authors").build(venv, 0, {})
    assert (model.train_freq.frequency, model.gradient_steps) == (1, 4)  # 4 steps per 4 joint transitions
