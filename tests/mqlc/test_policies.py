"""Arbitration (Algorithm 1) on hand-set Q values, and the space checks."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_mqlc.common.joint_actions import joint_index
from sb3_mqlc.common.spaces import check_joint_spaces
from sb3_mqlc.mqlc.arbitration import arbitrate
from sb3_mqlc.mqlc.policies import MlpPolicy, MQLCPolicy
from tests.helpers import joint_box

# agent 0: argmax 1, top-2 {1, 4}; agent 1: top-2 {0, 1}; agent 2: top-2 {2, 3}
IND_Q = th.tensor([[[0.0, 5.0, 1.0, 2.0, 3.0], [4.0, 3.0, 0.0, 0.0, 0.0], [0.0, 0.0, 9.0, 8.0, 1.0]]])
URGENCY = th.tensor([[2.0, 0.1, 0.3]])  # agent 0 high priority (> 1), the others low


def global_q(**values):
    q = th.zeros(1, 125)
    for actions, value in values.items():
        q[0, joint_index(th.tensor([int(c) for c in actions]))] = value
    return q


def test_priority_high_keeps_argmax_low_proposes_top_n_global_picks_best():
    # best overall (0,0,2) is not in the product (agent 0 is high priority: only action 1);
    # (4,0,2) uses agent 0's second best, also excluded; (1,1,3) is the best product candidate
    q = global_q(**{"002": 100.0, "402": 50.0, "113": 10.0, "102": 5.0})
    result = arbitrate(IND_Q, URGENCY, q, arbitration="priority", top_n=2, urgency_threshold=1.0)
    assert result.actions.tolist() == [[1, 1, 3]]
    assert result.high_priority.tolist() == [[True, False, False]]
    proposals = [set(th.nonzero(result.candidates[0, i]).flatten().tolist()) for i in range(3)]
    assert proposals == [{1}, {0, 1}, {2, 3}]


def test_priority_top_n_three_and_all_low():
    q = global_q(**{"402": 7.0, "223": 6.0})
    result = arbitrate(IND_Q, th.zeros(1, 3), q, arbitration="priority", top_n=3)
    proposals = [set(th.nonzero(result.candidates[0, i]).flatten().tolist()) for i in range(3)]
    assert proposals[0] == {1, 3, 4} and proposals[2] == {2, 3, 4}
    assert len(proposals[1]) == 3 and {0, 1} <= proposals[1]  # agent 1's third place is a tie
    assert result.actions.tolist() == [[4, 0, 2]]


def test_individual_mode_ignores_global_and_global_mode_takes_its_argmax():
    q = global_q(**{"002": 100.0, "113": 10.0})
    individual = arbitrate(IND_Q, URGENCY, None, arbitration="individual")
    assert individual.actions.tolist() == [[1, 0, 2]]
    glob = arbitrate(IND_Q, URGENCY, lambda allowed: q, arbitration="global")
    assert glob.actions.tolist() == [[0, 0, 2]]


def test_batched_and_exploration_rules():
    q = th.cat([global_q(**{"113": 10.0}), global_q(**{"002": 10.0})])
    ind = IND_Q.repeat(2, 1, 1)
    urg = th.tensor([[2.0, 0.1, 0.3], [0.0, 0.0, 0.0]])
    greedy = arbitrate(ind, urg, q, arbitration="priority")
    assert greedy.actions.tolist() == [[1, 1, 3], [1, 0, 2]]  # env 2: (0,0,2) not in the product
    # a near-zero Boltzmann temperature is greedy; epsilon 1 gives valid random proposals
    cold = arbitrate(ind, urg, q, arbitration="priority", temperature=1e-6)
    assert th.equal(cold.actions, greedy.actions)
    th.manual_seed(0)
    for _ in range(5):
        wild = arbitrate(ind, urg, q, arbitration="priority", exploration_rate=1.0)
        counts = wild.candidates.sum(-1)
        assert counts.tolist() == [[1, 2, 2], [2, 2, 2]]
        assert bool(wild.candidates.gather(2, wild.actions.unsqueeze(-1)).all())  # executed ⊂ proposals
    explore_global = arbitrate(ind, urg, q, arbitration="global", exploration_rate=1.0)
    assert explore_global.candidates.sum(-1).tolist() == [[1, 1, 1], [1, 1, 1]]


def test_bad_mode():
    with pytest.raises(ValueError, match="arbitration"):
        arbitrate(IND_Q, URGENCY, None, arbitration="democracy")


def test_space_checks():
    assert check_joint_spaces(joint_box(3), spaces.MultiDiscrete([5, 5, 5])) == (3, 5)
    with pytest.raises(TypeError, match="MultiDiscrete"):
        check_joint_spaces(joint_box(1), spaces.Discrete(5))
    with pytest.raises(ValueError, match="same number of actions"):
        check_joint_spaces(joint_box(2), spaces.MultiDiscrete([5, 3]))
    with pytest.raises(ValueError, match="N = 2"):
        check_joint_spaces(joint_box(3), spaces.MultiDiscrete([5, 5]))
    with pytest.raises(ValueError, match="max_joint_actions=15625"):
        check_joint_spaces(joint_box(7), spaces.MultiDiscrete([5] * 7))


def test_policy_predict_uses_the_arbiter():
    obs_space, act_space = joint_box(2), spaces.MultiDiscrete([5, 5])
    for policy_class in (MQLCPolicy, MlpPolicy):
        policy = policy_class(obs_space, act_space, lambda _: 1e-3, features_extractor_kwargs=None)
        obs = np.stack([obs_space.sample() for _ in range(3)])
        obs[..., 0] = 1.0
        actions, _ = policy.predict(obs, deterministic=True)
        tensor = th.as_tensor(obs)
        with th.no_grad():
            expected = arbitrate(
                policy.individual_q_values(tensor),
                policy.urgency(tensor),
                policy.global_q(tensor),
                top_n=2,
                urgency_threshold=1.0,
            ).actions
        assert actions.shape == (3, 2) and np.array_equal(actions, expected.numpy())
        assert policy.individual_q is not policy.individual_q_target
        assert policy.individual_q.features_extractor is not policy.individual_q_target.features_extractor
        assert policy.global_q.features_extractor is not policy.individual_q.features_extractor


def test_global_head_subset_equals_full_head():
    policy = MQLCPolicy(joint_box(3), spaces.MultiDiscrete([5, 5, 5]), lambda _: 1e-3, net_arch=[8])
    obs = th.rand(4, 3, 5, 5) * 2 - 1
    obs[..., 0] = 1.0
    allowed = th.rand(4, 125) < 0.1
    with th.no_grad():
        full, subset = policy.global_q(obs), policy.global_q.forward_subset(obs, allowed)
    assert th.allclose(subset[allowed], full[allowed], atol=1e-6)
    assert th.isinf(subset[~allowed]).all()
