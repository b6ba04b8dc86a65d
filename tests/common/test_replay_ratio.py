"""K envs at the single-env replay ratio: the train_freq / gradient_steps mapping and a real run."""

from __future__ import annotations

import pytest

from sb3_mqlc.common.replay_ratio import keep_replay_ratio
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.algos import get_algo
from tests.mqlc.conftest import SMALL_NETS, TINY


@pytest.mark.parametrize(
    ("n_envs", "expected"), [(1, (4, 1)), (2, (2, 1)), (3, (4, 3)), (4, (1, 1)), (8, (1, 2)), (12, (1, 3))]
)
def test_mapping_keeps_one_gradient_step_per_four_transitions(n_envs, expected):
    train_freq, gradient_steps = keep_replay_ratio(n_envs, 4, 1)
    assert (train_freq, gradient_steps) == expected
    assert gradient_steps / (train_freq * n_envs) == 1 / 4


def test_mapping_errors():
    with pytest.raises(ValueError, match="counts episodes"):
        keep_replay_ratio(8, (1, "episode"))
    with pytest.raises(ValueError, match="gradient_steps=-1"):
        keep_replay_ratio(8, 4, -1)


def updates_per_transition(n_envs: int, joint_steps: int = 120, learning_starts: int = 24) -> float:
    venv = make_joint_vec_env("sparse", n_envs=n_envs, seed=0, config=TINY)
    hp = {"learning_starts": learning_starts, "buffer_size": 300, "policy_kwargs": SMALL_NETS["MlpPolicy"]}
    model = get_algo("qcombo").build(venv, 0, hp)
    model.learn(joint_steps)
    venv.close()
    assert model.num_timesteps == joint_steps
    return model._n_updates / (model.num_timesteps - learning_starts)


def test_eight_envs_make_as_many_gradient_steps_per_joint_transition_as_one():
    # updates start after the first rollout past learning_starts: 24 + 4 (one env) / 24 + 8 (8 envs)
    one = updates_per_transition(1)
    eight = updates_per_transition(8)
    assert one == pytest.approx(1 / 4, abs=0.02)
    assert eight == pytest.approx(one, abs=0.03)
    venv = make_joint_vec_env("sparse", n_envs=8, seed=0, config=TINY)
    model = get_algo("mqlc").build(venv, 0, {"policy_kwargs": SMALL_NETS["MultiAgentHighway"]})
    assert (model.train_freq.frequency, model.gradient_steps) == (1, 2)
    explicit = get_algo("mqlc").build(venv, 0, {"train_freq": 4, "policy_kwargs": SMALL_NETS["MultiAgentHighway"]})
    assert (explicit.train_freq.frequency, explicit.gradient_steps) == (4, 1)  # an explicit setting is kept
    venv.close()
