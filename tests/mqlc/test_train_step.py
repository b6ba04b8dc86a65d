"""The gradient step's values are frozen: losses and gradients on a fixed batch with fixed parameters.

``FROZEN`` was computed by the code of ``compute_losses`` / the networks *before* they were made
cheaper (issue 11); any later speed-up must give the same numbers to float tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_mqlc import MQLC
from sb3_mqlc.common.buffers import JointReplayBufferSamples
from tests.mqlc.conftest import SpacesEnv

N_AGENTS, VEHICLES, FEATURES, BATCH = 3, 7, 5, 32


def frozen_case(policy: str) -> tuple[MQLC, JointReplayBufferSamples]:
    """The default-size networks with parameters set from a fixed generator, and a fixed batch."""
    space = spaces.Box(-1.0, 1.0, (N_AGENTS, VEHICLES, FEATURES), dtype=np.float32)
    model = MQLC(
        policy, SpacesEnv(space, spaces.MultiDiscrete([5] * N_AGENTS)), device="cpu", agent_weights=[0.5, 1.0, 2.0]
    )
    gen = th.Generator().manual_seed(1)
    with th.no_grad():
        for _, param in sorted(model.policy.named_parameters()):
            param.copy_((th.rand(param.shape, generator=gen) * 2 - 1) / np.sqrt(max(param.shape[-1], 1)))
    gen = th.Generator().manual_seed(2)

    def observations() -> th.Tensor:
        obs = th.rand(BATCH, N_AGENTS, VEHICLES, FEATURES, generator=gen) * 2 - 1
        obs[..., 0] = (th.rand(BATCH, N_AGENTS, VEHICLES, generator=gen) > 0.3).float()
        obs[:, :, 0, 0] = 1.0  # the ego is always present
        return obs

    obs, next_obs = observations(), observations()
    batch = JointReplayBufferSamples(
        observations=obs,
        actions=th.randint(0, 5, (BATCH, N_AGENTS), generator=gen),
        next_observations=next_obs,
        dones=(th.rand(BATCH, 1, generator=gen) > 0.8).float(),
        rewards=th.rand(BATCH, 1, generator=gen),
        agent_rewards=th.rand(BATCH, N_AGENTS, generator=gen),
    )
    return model, batch


def step_values(policy: str) -> dict[str, float]:
    """The losses and, per parameter, the sum and the norm of its gradient after ``loss.backward()``."""
    model, batch = frozen_case(policy)
    losses = model.compute_losses(batch)
    losses["loss"].backward()
    values = {key: float(value.detach()) for key, value in losses.items()}
    for prefix, net in (("ind", model.individual_q), ("glo", model.global_q)):
        for name, param in net.named_parameters():
            assert param.grad is not None, f"no gradient for {prefix}.{name}"
            values[f"{prefix}.{name}.sum"] = float(param.grad.double().sum())
            values[f"{prefix}.{name}.norm"] = float(param.grad.double().norm())
    return values


FROZEN: dict[str, dict[str, float]] = {
    "MultiAgentHighway": {
        "loss": 1.1593077182769775,
        "loss_ind": 0.7279933094978333,
        "loss_glo": 0.2738226056098938,
        "loss_reg": 0.5249724984169006,
        "ind.features_extractor.h_sur.gcn1.linear.weight.sum": -0.01012224484111357,
        "ind.features_extractor.h_sur.gcn1.linear.weight.norm": 0.012799805642757796,
        "ind.features_extractor.h_sur.gcn1.linear.bias.sum": -0.010942369430267718,
        "ind.features_extractor.h_sur.gcn1.linear.bias.norm": 0.03288253526838118,
        "ind.features_extractor.h_sur.gcn2.linear.weight.sum": 2.2467809039506754,
        "ind.features_extractor.h_sur.gcn2.linear.weight.norm": 0.18842065878718026,
        "ind.features_extractor.h_sur.gcn2.linear.bias.sum": 0.09367129465681501,
        "ind.features_extractor.h_sur.gcn2.linear.bias.norm": 0.10413822799565617,
        "ind.features_extractor.h_sur.fc.weight.sum": -1.208660418175376,
        "ind.features_extractor.h_sur.fc.weight.norm": 0.2732965433549902,
        "ind.features_extractor.h_sur.fc.bias.sum": -0.12195124979734828,
        "ind.features_extractor.h_sur.fc.bias.norm": 0.32297578551349115,
        "ind.features_extractor.h_env.fc.weight.sum": -0.03394485937315039,
        "ind.features_extractor.h_env.fc.weight.norm": 0.04065580125264544,
        "ind.features_extractor.h_env.fc.bias.sum": 0.014059161301702261,
        "ind.features_extractor.h_env.fc.bias.norm": 0.037423264382648085,
        "ind.features_extractor.h_ori.mlp.1.weight.sum": 0.612473643682133,
        "ind.features_extractor.h_ori.mlp.1.weight.norm": 0.20385310572093537,
        "ind.features_extractor.h_ori.mlp.1.bias.sum": 0.10780698346934514,
        "ind.features_extractor.h_ori.mlp.1.bias.norm": 0.08501355718042732,
        "ind.features_extractor.h_ori.mlp.3.weight.sum": 16.54471563616272,
        "ind.features_extractor.h_ori.mlp.3.weight.norm": 0.8427026506024259,
        "ind.features_extractor.h_ori.mlp.3.bias.sum": 0.4235515027503425,
        "ind.features_extractor.h_ori.mlp.3.bias.norm": 0.26732136262866635,
        "ind.q_net.1.weight.sum": -41.2272741898837,
        "ind.q_net.1.weight.norm": 1.8389454299984282,
        "ind.q_net.1.bias.sum": -1.94521358422935,
        "ind.q_net.1.bias.norm": 1.1982483749743063,
        "glo.features_extractor.h_sur.gcn1.linear.weight.sum": 0.003080144918840233,
        "glo.features_extractor.h_sur.gcn1.linear.weight.norm": 0.002464013911623086,
        "glo.features_extractor.h_sur.gcn1.linear.bias.sum": 0.014810919127739908,
        "glo.features_extractor.h_sur.gcn1.linear.bias.norm": 0.006357658470733578,
        "glo.features_extractor.h_sur.gcn2.linear.weight.sum": 0.07190515260937022,
        "glo.features_extractor.h_sur.gcn2.linear.weight.norm": 0.03534044090102737,
        "glo.features_extractor.h_sur.gcn2.linear.bias.sum": -0.0005508140975507558,
        "glo.features_extractor.h_sur.gcn2.linear.bias.norm": 0.019069766542423754,
        "glo.features_extractor.h_sur.fc.weight.sum": -0.018755112401535753,
        "glo.features_extractor.h_sur.fc.weight.norm": 0.04968961541600669,
        "glo.features_extractor.h_sur.fc.bias.sum": 0.003096863133748684,
        "glo.features_extractor.h_sur.fc.bias.norm": 0.05278780414472208,
        "glo.features_extractor.h_env.fc.weight.sum": -0.006449132353736786,
        "glo.features_extractor.h_env.fc.weight.norm": 0.005106854275807564,
        "glo.features_extractor.h_env.fc.bias.sum": -0.010405021253973246,
        "glo.features_extractor.h_env.fc.bias.norm": 0.008826552155435938,
        "glo.features_extractor.h_ori.mlp.1.weight.sum": 0.2098958299398248,
        "glo.features_extractor.h_ori.mlp.1.weight.norm": 0.1425429724337174,
        "glo.features_extractor.h_ori.mlp.1.bias.sum": 0.0053993195615476,
        "glo.features_extractor.h_ori.mlp.1.bias.norm": 0.022999460680276317,
        "glo.features_extractor.h_ori.mlp.3.weight.sum": -2.6396559390314636,
        "glo.features_extractor.h_ori.mlp.3.weight.norm": 0.23642375605550753,
        "glo.features_extractor.h_ori.mlp.3.bias.sum": -0.06195244906844266,
        "glo.features_extractor.h_ori.mlp.3.bias.norm": 0.05601061472577522,
        "glo.q_net.1.weight.sum": -15.352006328836687,
        "glo.q_net.1.weight.norm": 0.37253113042490293,
        "glo.q_net.1.bias.sum": -0.7130755791440606,
        "glo.q_net.1.bias.norm": 0.19617916278422778,
    },
    "MlpPolicy": {
        "loss": 0.8256789445877075,
        "loss_ind": 0.3290294110774994,
        "loss_glo": 0.3070650100708008,
        "loss_reg": 0.6319482326507568,
        "ind.features_extractor.mlp.1.weight.sum": 0.16757485328278676,
        "ind.features_extractor.mlp.1.weight.norm": 0.21971131252127418,
        "ind.features_extractor.mlp.1.bias.sum": 0.05145455023739487,
        "ind.features_extractor.mlp.1.bias.norm": 0.08994473253175868,
        "ind.features_extractor.mlp.3.weight.sum": -5.291216994996571,
        "ind.features_extractor.mlp.3.weight.norm": 0.8119277713853662,
        "ind.features_extractor.mlp.3.bias.sum": -0.14896159549243748,
        "ind.features_extractor.mlp.3.bias.norm": 0.2648162779796637,
        "ind.q_net.1.weight.sum": -4.025983322881075,
        "ind.q_net.1.weight.norm": 1.1473725418955292,
        "ind.q_net.1.bias.sum": -0.27781057357788086,
        "ind.q_net.1.bias.norm": 0.7999090027132384,
        "glo.features_extractor.mlp.1.weight.sum": 0.4801354781480516,
        "glo.features_extractor.mlp.1.weight.norm": 0.2493390512183683,
        "glo.features_extractor.mlp.1.bias.sum": 0.031076420767931268,
        "glo.features_extractor.mlp.1.bias.norm": 0.03604034587458106,
        "glo.features_extractor.mlp.3.weight.sum": 2.6727468635878244,
        "glo.features_extractor.mlp.3.weight.norm": 0.41618495574627334,
        "glo.features_extractor.mlp.3.bias.sum": 0.06301861839165213,
        "glo.features_extractor.mlp.3.bias.norm": 0.09637376857253278,
        "glo.q_net.1.weight.sum": -17.36910931712545,
        "glo.q_net.1.weight.norm": 0.4324245117784358,
        "glo.q_net.1.bias.sum": -1.0720035918056965,
        "glo.q_net.1.bias.norm": 0.25025073724754243,
    },
}


@pytest.mark.parametrize("policy", ["MultiAgentHighway", "MlpPolicy"])
def test_losses_and_gradients_equal_the_frozen_values(policy):
    values = step_values(policy)
    assert set(values) == set(FROZEN[policy])
    for key, expected in FROZEN[policy].items():
        assert values[key] == pytest.approx(expected, rel=1e-4, abs=1e-6), key
