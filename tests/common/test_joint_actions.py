import numpy as np
import torch as th

from sb3_mqlc.common.joint_actions import (
    MAX_JOINT_ACTIONS,
    joint_action_table,
    joint_index,
    joint_tuple,
    n_joint_actions,
)


def test_known_values():
    # a0 + 5 a1 + 25 a2, as in the authors' code
    assert joint_index(np.array([1, 2, 3])) == 1 + 5 * 2 + 25 * 3
    assert joint_tuple(86, 3).tolist() == [1, 2, 3]
    assert n_joint_actions(3) == 125 and MAX_JOINT_ACTIONS == 5**6


def test_round_trip_numpy_and_torch():
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 5, size=(7, 4, 3))
    assert np.array_equal(joint_tuple(joint_index(actions), 3), actions)
    t = th.as_tensor(actions)
    assert th.equal(joint_tuple(joint_index(t), 3), t)
    every = np.arange(125)
    assert np.array_equal(joint_index(joint_tuple(every, 3)), every)


def test_table_rows_decode_their_index():
    table = joint_action_table(2)
    assert table.shape == (25, 2)
    assert th.equal(joint_index(table), th.arange(25))
    assert table[7].tolist() == [2, 1]


def test_d3qn_and_the_adapters_decode_with_joint_tuple():
    from sb3_mqlc.baselines import make_d3qn
    from sb3_mqlc.envs import make_joint_vec_env
    from sb3_mqlc.envs.wrappers import JointActionWrapper
    from tests.helpers import TINY

    model = make_d3qn(make_joint_vec_env("sparse", n_envs=1, seed=0, config=dict(TINY)), buffer_size=100)
    obs = np.random.default_rng(0).uniform(-1, 1, size=(3, 2, 5, 5)).astype(np.float32)
    index, _ = model.predict(obs.reshape(3, -1), deterministic=True)
    assert np.array_equal(model.predict_joint_action(obs), joint_tuple(index, 2))
    assert np.array_equal(model.get_env().decode(index), joint_tuple(index, 2))
    wrapper = JointActionWrapper(model.get_env().venv.envs[0])
    assert wrapper.action_space.n == 25
