"""The gradient step's values are frozen: losses and gradients on a fixed batch with fixed parameters.

``FROZEN`` was computed by the code of ``compute_losses`` / the networks *before* they were made
cheaper (issue 11); any later speed-up must give the same numbers to float tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed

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


def train_values(policy: str) -> dict[str, float]:
    """Per parameter, the sum and the norm after ``MQLC.train`` (2 gradient steps: losses, backward,
    clipping, both Adam steps) on a replay buffer holding the fixed batch, sampled with seed 0."""
    model, batch = frozen_case(policy)
    model.set_logger(configure(None, [""]))
    for b in range(BATCH):
        model.replay_buffer.add(
            batch.observations[b].numpy()[None],
            batch.next_observations[b].numpy()[None],
            batch.actions[b].numpy()[None],
            batch.rewards[b].numpy(),
            batch.dones[b].numpy(),
            [{"agent_rewards": batch.agent_rewards[b].numpy()}],
        )
    set_random_seed(0)
    model.train(gradient_steps=2, batch_size=BATCH)
    values = {}
    for name, param in model.policy.named_parameters():
        values[f"{name}.sum"] = float(param.detach().double().sum())
        values[f"{name}.norm"] = float(param.detach().double().norm())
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


def assert_frozen(values: dict[str, float], frozen: dict[str, float]) -> None:
    assert set(values) == set(frozen)
    for key, expected in frozen.items():
        assert values[key] == pytest.approx(expected, rel=1e-4, abs=1e-6), key


@pytest.mark.parametrize("policy", ["MultiAgentHighway", "MlpPolicy"])
def test_losses_and_gradients_equal_the_frozen_values(policy):
    assert_frozen(step_values(policy), FROZEN[policy])


FROZEN_TRAIN: dict[str, dict[str, float]] = {
    "MultiAgentHighway": {
        "individual_q.features_extractor.h_sur.gcn1.linear.weight.sum": 2.6669876992236823,
        "individual_q.features_extractor.h_sur.gcn1.linear.weight.norm": 9.366308883755023,
        "individual_q.features_extractor.h_sur.gcn1.linear.bias.sum": -0.4182988208485767,
        "individual_q.features_extractor.h_sur.gcn1.linear.bias.norm": 0.5885642114995348,
        "individual_q.features_extractor.h_sur.gcn2.linear.weight.sum": -4.488559048484603,
        "individual_q.features_extractor.h_sur.gcn2.linear.weight.norm": 9.236711849515137,
        "individual_q.features_extractor.h_sur.gcn2.linear.bias.sum": -0.20047702419105917,
        "individual_q.features_extractor.h_sur.gcn2.linear.bias.norm": 0.5641274246034341,
        "individual_q.features_extractor.h_sur.fc.weight.sum": -4.133530707156751,
        "individual_q.features_extractor.h_sur.fc.weight.norm": 9.24481175855792,
        "individual_q.features_extractor.h_sur.fc.bias.sum": -0.12362874287646264,
        "individual_q.features_extractor.h_sur.fc.bias.norm": 0.5882638578545343,
        "individual_q.features_extractor.h_env.fc.weight.sum": -4.354820286855102,
        "individual_q.features_extractor.h_env.fc.weight.norm": 1.6818104935247302,
        "individual_q.features_extractor.h_env.fc.bias.sum": -0.20696679316461086,
        "individual_q.features_extractor.h_env.fc.bias.norm": 0.5239816901437749,
        "individual_q.features_extractor.h_ori.mlp.1.weight.sum": -5.727744785966934,
        "individual_q.features_extractor.h_ori.mlp.1.weight.norm": 9.194216974398147,
        "individual_q.features_extractor.h_ori.mlp.1.bias.sum": 0.8141617851215415,
        "individual_q.features_extractor.h_ori.mlp.1.bias.norm": 0.5858184430120787,
        "individual_q.features_extractor.h_ori.mlp.3.weight.sum": -4.649819447855407,
        "individual_q.features_extractor.h_ori.mlp.3.weight.norm": 9.218006523703469,
        "individual_q.features_extractor.h_ori.mlp.3.bias.sum": 0.3438670052564703,
        "individual_q.features_extractor.h_ori.mlp.3.bias.norm": 0.5881375824799655,
        "individual_q.q_net.1.weight.sum": 1.622479781639413,
        "individual_q.q_net.1.weight.norm": 1.2903179134012608,
        "individual_q.q_net.1.bias.sum": -0.15995421633124352,
        "individual_q.q_net.1.bias.norm": 0.5342577409776484,
        "individual_q_target.features_extractor.h_sur.gcn1.linear.weight.sum": -2.5761991922263405,
        "individual_q_target.features_extractor.h_sur.gcn1.linear.weight.norm": 9.13024276884597,
        "individual_q_target.features_extractor.h_sur.gcn1.linear.bias.sum": -0.005212739109992981,
        "individual_q_target.features_extractor.h_sur.gcn1.linear.bias.norm": 0.5825069500026734,
        "individual_q_target.features_extractor.h_sur.gcn2.linear.weight.sum": -3.2433375269174576,
        "individual_q_target.features_extractor.h_sur.gcn2.linear.weight.norm": 9.209323615848298,
        "individual_q_target.features_extractor.h_sur.gcn2.linear.bias.sum": 0.3858327195048332,
        "individual_q_target.features_extractor.h_sur.gcn2.linear.bias.norm": 0.5971379074351383,
        "individual_q_target.features_extractor.h_sur.fc.weight.sum": 5.189843982458115,
        "individual_q_target.features_extractor.h_sur.fc.weight.norm": 9.261922816838567,
        "individual_q_target.features_extractor.h_sur.fc.bias.sum": 0.19293439388275146,
        "individual_q_target.features_extractor.h_sur.fc.bias.norm": 0.6091507217001026,
        "individual_q_target.features_extractor.h_env.fc.weight.sum": -0.3167503699660301,
        "individual_q_target.features_extractor.h_env.fc.weight.norm": 1.6879432428182237,
        "individual_q_target.features_extractor.h_env.fc.bias.sum": -0.11887672170996666,
        "individual_q_target.features_extractor.h_env.fc.bias.norm": 0.5263665594413299,
        "individual_q_target.features_extractor.h_ori.mlp.1.weight.sum": -8.5444420378426,
        "individual_q_target.features_extractor.h_ori.mlp.1.weight.norm": 9.210414273784137,
        "individual_q_target.features_extractor.h_ori.mlp.1.bias.sum": -0.7716372460126877,
        "individual_q_target.features_extractor.h_ori.mlp.1.bias.norm": 0.55480225124656,
        "individual_q_target.features_extractor.h_ori.mlp.3.weight.sum": -20.1111920773983,
        "individual_q_target.features_extractor.h_ori.mlp.3.weight.norm": 9.201971915085664,
        "individual_q_target.features_extractor.h_ori.mlp.3.bias.sum": 0.5436009466648102,
        "individual_q_target.features_extractor.h_ori.mlp.3.bias.norm": 0.5880938547407054,
        "individual_q_target.q_net.1.weight.sum": -2.5854941312936717,
        "individual_q_target.q_net.1.weight.norm": 1.2965607650713393,
        "individual_q_target.q_net.1.bias.sum": -0.6833855211734772,
        "individual_q_target.q_net.1.bias.norm": 0.5994175653135937,
        "global_q.features_extractor.h_sur.gcn1.linear.weight.sum": -14.92537977360189,
        "global_q.features_extractor.h_sur.gcn1.linear.weight.norm": 9.16419186604748,
        "global_q.features_extractor.h_sur.gcn1.linear.bias.sum": 0.7165874864440411,
        "global_q.features_extractor.h_sur.gcn1.linear.bias.norm": 0.6085656887360531,
        "global_q.features_extractor.h_sur.gcn2.linear.weight.sum": -8.072197560315544,
        "global_q.features_extractor.h_sur.gcn2.linear.weight.norm": 9.402060780598953,
        "global_q.features_extractor.h_sur.gcn2.linear.bias.sum": 1.1327209502924234,
        "global_q.features_extractor.h_sur.gcn2.linear.bias.norm": 0.5952557062860023,
        "global_q.features_extractor.h_sur.fc.weight.sum": -37.35936403051892,
        "global_q.features_extractor.h_sur.fc.weight.norm": 9.36927514407166,
        "global_q.features_extractor.h_sur.fc.bias.sum": -0.29968518391251564,
        "global_q.features_extractor.h_sur.fc.bias.norm": 0.5746871108492428,
        "global_q.features_extractor.h_env.fc.weight.sum": -0.021321480628103018,
        "global_q.features_extractor.h_env.fc.weight.norm": 1.0120992342179387,
        "global_q.features_extractor.h_env.fc.bias.sum": 0.11505511403083801,
        "global_q.features_extractor.h_env.fc.bias.norm": 0.5312733105091632,
        "global_q.features_extractor.h_ori.mlp.1.weight.sum": -3.2217832040332723,
        "global_q.features_extractor.h_ori.mlp.1.weight.norm": 9.33171048606593,
        "global_q.features_extractor.h_ori.mlp.1.bias.sum": 0.5492143118754029,
        "global_q.features_extractor.h_ori.mlp.1.bias.norm": 0.6102495179582866,
        "global_q.features_extractor.h_ori.mlp.3.weight.sum": 3.401005408151832,
        "global_q.features_extractor.h_ori.mlp.3.weight.norm": 9.39592858225848,
        "global_q.features_extractor.h_ori.mlp.3.bias.sum": -0.29248130205087364,
        "global_q.features_extractor.h_ori.mlp.3.bias.norm": 0.5860210189030515,
        "global_q.q_net.1.weight.sum": 29.292500725595687,
        "global_q.q_net.1.weight.norm": 6.482383343122672,
        "global_q.q_net.1.bias.sum": -0.8733854944148334,
        "global_q.q_net.1.bias.norm": 0.5281067665006024,
        "global_q_target.features_extractor.h_sur.gcn1.linear.weight.sum": -1.2473322868681862,
        "global_q_target.features_extractor.h_sur.gcn1.linear.weight.norm": 9.050759660991808,
        "global_q_target.features_extractor.h_sur.gcn1.linear.bias.sum": 0.1410546973347664,
        "global_q_target.features_extractor.h_sur.gcn1.linear.bias.norm": 0.5726205499068608,
        "global_q_target.features_extractor.h_sur.gcn2.linear.weight.sum": 16.635062128305435,
        "global_q_target.features_extractor.h_sur.gcn2.linear.weight.norm": 9.240638284596137,
        "global_q_target.features_extractor.h_sur.gcn2.linear.bias.sum": 0.25106387585401535,
        "global_q_target.features_extractor.h_sur.gcn2.linear.bias.norm": 0.5558566972530689,
        "global_q_target.features_extractor.h_sur.fc.weight.sum": 6.904106594622135,
        "global_q_target.features_extractor.h_sur.fc.weight.norm": 9.24094711481905,
        "global_q_target.features_extractor.h_sur.fc.bias.sum": 0.7716604471206665,
        "global_q_target.features_extractor.h_sur.fc.bias.norm": 0.5376422651550735,
        "global_q_target.features_extractor.h_env.fc.weight.sum": 0.7578051378950477,
        "global_q_target.features_extractor.h_env.fc.weight.norm": 1.6339902905398866,
        "global_q_target.features_extractor.h_env.fc.bias.sum": 0.7912354022264481,
        "global_q_target.features_extractor.h_env.fc.bias.norm": 0.5832886526635362,
        "global_q_target.features_extractor.h_ori.mlp.1.weight.sum": -3.306899820410763,
        "global_q_target.features_extractor.h_ori.mlp.1.weight.norm": 9.192741612154771,
        "global_q_target.features_extractor.h_ori.mlp.1.bias.sum": 1.4550437554717064,
        "global_q_target.features_extractor.h_ori.mlp.1.bias.norm": 0.5936508981497032,
        "global_q_target.features_extractor.h_ori.mlp.3.weight.sum": -10.19626022875309,
        "global_q_target.features_extractor.h_ori.mlp.3.weight.norm": 9.207934061270043,
        "global_q_target.features_extractor.h_ori.mlp.3.bias.sum": -0.06644456833600998,
        "global_q_target.features_extractor.h_ori.mlp.3.bias.norm": 0.564508314809157,
        "global_q_target.q_net.1.weight.sum": 2.5287735711929824,
        "global_q_target.q_net.1.weight.norm": 6.4537989068251,
        "global_q_target.q_net.1.bias.sum": 0.3255725444178097,
        "global_q_target.q_net.1.bias.norm": 0.577560265334299,
    },
    "MlpPolicy": {
        "individual_q.features_extractor.mlp.1.weight.sum": 12.418495150108356,
        "individual_q.features_extractor.mlp.1.weight.norm": 9.287759401344744,
        "individual_q.features_extractor.mlp.1.bias.sum": -0.06880327306862455,
        "individual_q.features_extractor.mlp.1.bias.norm": 0.5717754804645949,
        "individual_q.features_extractor.mlp.3.weight.sum": 13.357787642969924,
        "individual_q.features_extractor.mlp.3.weight.norm": 9.22007657989517,
        "individual_q.features_extractor.mlp.3.bias.sum": -0.5334787106548902,
        "individual_q.features_extractor.mlp.3.bias.norm": 0.5495894323295544,
        "individual_q.q_net.1.weight.sum": 0.4899636008485686,
        "individual_q.q_net.1.weight.norm": 1.27257420510259,
        "individual_q.q_net.1.bias.sum": 0.5042475163936615,
        "individual_q.q_net.1.bias.norm": 0.6969472299074417,
        "individual_q_target.features_extractor.mlp.1.weight.sum": -6.883924113642934,
        "individual_q_target.features_extractor.mlp.1.weight.norm": 9.171849838556096,
        "individual_q_target.features_extractor.mlp.1.bias.sum": -0.5927603170275688,
        "individual_q_target.features_extractor.mlp.1.bias.norm": 0.5802410608750566,
        "individual_q_target.features_extractor.mlp.3.weight.sum": -3.070399023592472,
        "individual_q_target.features_extractor.mlp.3.weight.norm": 9.225613978656051,
        "individual_q_target.features_extractor.mlp.3.bias.sum": -0.24674786627292633,
        "individual_q_target.features_extractor.mlp.3.bias.norm": 0.5446525458640049,
        "individual_q_target.q_net.1.weight.sum": -1.3554300740361214,
        "individual_q_target.q_net.1.weight.norm": 1.2727684994355424,
        "individual_q_target.q_net.1.bias.sum": -0.9173908233642578,
        "individual_q_target.q_net.1.bias.norm": 0.5128840338114787,
        "global_q.features_extractor.mlp.1.weight.sum": 0.8020658561727032,
        "global_q.features_extractor.mlp.1.weight.norm": 9.34762974273698,
        "global_q.features_extractor.mlp.1.bias.sum": 0.6269432877888903,
        "global_q.features_extractor.mlp.1.bias.norm": 0.5969891184774012,
        "global_q.features_extractor.mlp.3.weight.sum": 8.149419445238891,
        "global_q.features_extractor.mlp.3.weight.norm": 9.414910590339405,
        "global_q.features_extractor.mlp.3.bias.sum": -0.25425763276871294,
        "global_q.features_extractor.mlp.3.bias.norm": 0.5689635502586798,
        "global_q.q_net.1.weight.sum": 25.496336211217567,
        "global_q.q_net.1.weight.norm": 6.474688747903285,
        "global_q.q_net.1.bias.sum": 0.44736183958593756,
        "global_q.q_net.1.bias.norm": 0.561217918656341,
        "global_q_target.features_extractor.mlp.1.weight.sum": -4.413536786369605,
        "global_q_target.features_extractor.mlp.1.weight.norm": 9.244064259709967,
        "global_q_target.features_extractor.mlp.1.bias.sum": -0.22416754066944122,
        "global_q_target.features_extractor.mlp.1.bias.norm": 0.5866387187252837,
        "global_q_target.features_extractor.mlp.3.weight.sum": 9.768517516553402,
        "global_q_target.features_extractor.mlp.3.weight.norm": 9.220818539468764,
        "global_q_target.features_extractor.mlp.3.bias.sum": -0.1357237994670868,
        "global_q_target.features_extractor.mlp.3.bias.norm": 0.5844364713411755,
        "global_q_target.q_net.1.weight.sum": -12.632685706019402,
        "global_q_target.q_net.1.weight.norm": 6.4284987670891836,
        "global_q_target.q_net.1.bias.sum": 0.24025761568918824,
        "global_q_target.q_net.1.bias.norm": 0.5335824431212646,
    },
}


@pytest.mark.parametrize("policy", ["MultiAgentHighway", "MlpPolicy"])
def test_parameters_after_train_equal_the_frozen_values(policy):
    assert_frozen(train_values(policy), FROZEN_TRAIN[policy])
