"""The action-input global head Q_omega(s, a): arbitration over the proposals' product, the cap,
the losses, and MQLC at N = 10 among 40 human drivers."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from torch import nn

from sb3_mqlc import MQLC
from sb3_mqlc.common.joint_actions import joint_index
from sb3_mqlc.mqlc.arbitration import arbitrate, arbitrate_candidates, cap_proposals
from sb3_mqlc.mqlc.policies import JointActionQNetwork
from tests.helpers import SMALL_NETS, SpacesEnv, joint_box
from tests.mqlc.test_mqlc import fixed_batch, small

ACTION_INPUT = {"global_head": "action_input", "global_net_arch": [16]}


def action_input(policy: str = "MlpPolicy", **kwargs) -> dict:
    out = {**small(policy), **kwargs}
    out["policy_kwargs"] = {**SMALL_NETS[policy], **ACTION_INPUT}
    return out


@pytest.mark.parametrize("arbitration", ["priority", "global", "individual"])
@pytest.mark.parametrize("exploration_rate", [0.0, 0.4])
def test_product_arbitration_equals_the_masked_table(arbitration, exploration_rate):
    gen = th.Generator().manual_seed(1)
    ind, urg = th.randn(6, 3, 5, generator=gen), th.rand(6, 3, generator=gen) * 2
    table = th.randn(6, 125, generator=gen)  # a dense Q_omega over the 5^3 joint actions

    def lookup(env_index: th.Tensor, actions: th.Tensor) -> th.Tensor:
        return table[env_index, joint_index(actions)]

    th.manual_seed(5)
    expected = arbitrate(ind, urg, table, arbitration=arbitration, exploration_rate=exploration_rate)
    th.manual_seed(5)
    got = arbitrate_candidates(ind, urg, lookup, arbitration=arbitration, exploration_rate=exploration_rate)
    assert th.equal(got.actions, expected.actions) and th.equal(got.candidates, expected.candidates)


def test_cap_keeps_the_least_urgent_agents_choices():
    candidates = th.tensor([[[1, 1, 0], [1, 1, 0], [0, 1, 1]]], dtype=th.bool)  # 2 x 2 x 2 = 8
    scores = th.tensor([[[0.0, 1.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 3.0]]])
    urgency = th.tensor([[0.5, 0.1, 0.9]])
    capped = cap_proposals(candidates, scores, urgency, max_candidates=4)
    # agent 1 (least urgent) keeps 2, agent 0 keeps 2 (product 4), agent 2 (most urgent) its best: action 2
    expected = th.tensor([[[1, 1, 0], [1, 1, 0], [0, 0, 1]]], dtype=th.bool)
    assert th.equal(capped, expected)
    assert th.equal(cap_proposals(candidates, scores, urgency, max_candidates=8), candidates)
    one = cap_proposals(candidates, scores, urgency, max_candidates=1)
    assert th.equal(one.sum(-1), th.ones(1, 3, dtype=th.long)) and th.equal(one.float().argmax(-1), scores.argmax(-1))


def test_capped_arbitration_scores_at_most_the_cap():
    gen = th.Generator().manual_seed(2)
    ind, urg = th.randn(2, 10, 5, generator=gen), th.zeros(2, 10)  # all low priority: 2^10 = 1024
    seen = []

    def score(env_index: th.Tensor, actions: th.Tensor) -> th.Tensor:
        seen.append(actions.shape[0])
        return actions.float().sum(-1)

    result = arbitrate_candidates(ind, urg, score, top_n=3, max_candidates=100)  # 3^10 uncapped
    assert seen[0] <= 2 * 100 and (result.candidates.sum(-1).prod(-1) <= 100).all()
    assert (result.candidates.gather(2, result.actions.unsqueeze(-1))).all()


def test_embedding_sum_equals_a_layer_on_the_concatenation():
    net = JointActionQNetwork(
        joint_box(3),
        spaces.MultiDiscrete([5, 5, 5]),
        nn.Flatten(),  # type: ignore[arg-type]
        75,
        net_arch=[8, 4],
    )
    obs, actions = th.rand(4, 3, 5, 5) * 2 - 1, th.tensor([[0, 1, 2], [4, 4, 4], [3, 0, 1], [2, 2, 0]])
    concat = nn.Linear(75 + 15, 8)
    with th.no_grad():
        concat.weight.copy_(th.cat([net.state_layer.weight, net.action_embedding.reshape(15, 8).T], dim=1))
        concat.bias.copy_(net.state_layer.bias)
        one_hot = nn.functional.one_hot(actions, 5).reshape(4, 15).float()
        expected = net.q_net(concat(th.cat([th.relu(obs.reshape(4, -1)), one_hot], dim=1))).squeeze(-1)
        np.testing.assert_allclose(net(obs, actions).numpy(), expected.numpy(), rtol=1e-5, atol=1e-6)
        scored = net.score_candidates(obs[:2], th.tensor([1, 0, 1]), actions[:3])
        np.testing.assert_allclose(
            scored.numpy(),
            [
                net(obs[1:2], actions[0:1]).item(),
                net(obs[0:1], actions[1:2]).item(),
                net(obs[1:2], actions[2:3]).item(),
            ],
            rtol=1e-5,
        )


def test_losses_match_a_loop_reference(tiny_env):
    model = MQLC("MlpPolicy", tiny_env, **action_input())
    batch = fixed_batch()
    losses = model.compute_losses(batch)
    ind, ind_t, glo, glo_t = model.individual_q, model.individual_q_target, model.global_q, model.global_q_target
    with th.no_grad():
        lg, lr = [], []
        for b in range(2):
            d = float(batch.dones[b, 0])
            taken = [float(ind(batch.observations[b, i][None])[0, int(batch.actions[b, i])]) for i in range(2)]
            greedy = th.stack([ind_t(batch.next_observations[b, i][None])[0].argmax() for i in range(2)])
            q_glo = float(glo(batch.observations[b][None], batch.actions[b][None]))
            y = float(batch.rewards[b, 0]) + 0.8 * (1 - d) * float(
                glo_t(batch.next_observations[b][None], greedy[None])
            )
            lg.append((y - q_glo) ** 2)
            lr.append((q_glo - sum(taken)) ** 2)
    assert losses["loss_glo"].item() == pytest.approx(np.mean(lg), rel=1e-4)
    assert losses["loss_reg"].item() == pytest.approx(np.mean(lr), rel=1e-4)


def global_parameters(n_agents: int) -> int:
    env = SpacesEnv(joint_box(n_agents), spaces.MultiDiscrete([5] * n_agents))
    return sum(p.numel() for p in MQLC("MlpPolicy", env, device="cpu", **action_input()).global_q.parameters())


def test_global_head_size_is_linear_in_n():
    sizes = [global_parameters(n) for n in (2, 3, 4, 8)]
    step = sizes[1] - sizes[0]
    assert sizes[2] - sizes[1] == step and sizes[3] - sizes[2] == 4 * step  # linear, not 5^N
    with pytest.raises(ValueError, match="global Q head"):  # the paper's head keeps its bound
        MQLC("MlpPolicy", SpacesEnv(joint_box(7), spaces.MultiDiscrete([5] * 7)))


def test_ten_agents_among_forty_drivers_train_predict_save_load(tmp_path):
    env = gym.make(
        "MultiAgentHighway-v0",
        scenario="dense",
        config={"controlled_vehicles": 10, "vehicles_count": 40, "duration": 8},
    )
    model = MQLC("MultiAgentHighway", env, seed=0, **action_input("MultiAgentHighway", learning_starts=10))
    model.learn(30)
    assert model._n_updates > 0 and np.isfinite(model.logger.name_to_value["train/loss_glo"])
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (10,) and env.action_space.contains(action)
    # the executed joint action is the best of the proposals' product under Q_omega (brute force)
    candidates = model.policy.last_arbitration.candidates[0]
    with th.no_grad():
        combos = th.tensor(list(itertools.product(*[row.nonzero()[:, 0].tolist() for row in candidates])))
        q = model.global_q(th.as_tensor(obs[None]).expand(len(combos), -1, -1, -1), combos)
    assert th.equal(th.as_tensor(action), combos[q.argmax()])
    model.save(tmp_path / "m10")
    loaded = MQLC.load(tmp_path / "m10", env=env, device="cpu")
    assert loaded.policy.global_head == "action_input" and loaded.policy.max_candidates == 1024
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0], action)


def test_errors():
    env = SpacesEnv(joint_box(2), spaces.MultiDiscrete([5, 5]))
    with pytest.raises(ValueError, match="global_head"):
        MQLC("MlpPolicy", env, policy_kwargs={"global_head": "pairwise"})
    with pytest.raises(ValueError, match="hidden layer"):
        MQLC("MlpPolicy", env, policy_kwargs={"global_head": "action_input", "global_net_arch": []})
    with pytest.raises(ValueError, match="max_candidates"):
        MQLC("MlpPolicy", env, policy_kwargs={"global_head": "action_input", "max_candidates": 0})
    with pytest.raises(TypeError, match=r"max_candidates must be an integer >= 1, got 2.5"):  # as top_n=2.7
        MQLC("MlpPolicy", env, policy_kwargs={"global_head": "action_input", "max_candidates": 2.5})


@pytest.mark.parametrize("arbitration", ["priority", "global"])
@pytest.mark.parametrize("exploration", ["epsilon", "boltzmann"])
def test_learn_with_each_mode_and_exploration(tiny_env, arbitration, exploration):
    model = MQLC("MlpPolicy", tiny_env, arbitration=arbitration, exploration=exploration, seed=0, **action_input())
    model.learn(40)
    assert model._n_updates > 0 and np.isfinite(model.logger.name_to_value["train/loss"])
    assert model.policy.last_arbitration is not None and model.policy.joint_table is None
