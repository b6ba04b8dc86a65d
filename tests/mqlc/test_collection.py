"""MQLC's collection loop: the urgency it logs and the training mode SB3 sets before each predict."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.logger import Logger

from sb3_mqlc import MQLC
from sb3_mqlc.common.urgency import urgency
from tests.helpers import SMALL_NETS, make_tiny_env


class RecordingLogger(Logger):
    """SB3's logger without outputs, keeping every ``record_mean`` call in order."""

    def __init__(self) -> None:
        super().__init__(folder=None, output_formats=[])
        self.means: list[tuple[str, float]] = []

    def record_mean(self, key: str, value, exclude=None) -> None:  # type: ignore[override]
        self.means.append((key, float(value)))
        super().record_mean(key, value, exclude)


def test_logged_urgency_is_that_of_each_collected_observation_before_and_after_learning_starts():
    # before learning_starts the actions are random (no predict); after it predict computes the
    # urgency and the log reuses it: either way the logged values are those of the observation
    model = MQLC(
        "MultiAgentHighway",
        make_tiny_env(),
        policy_kwargs=SMALL_NETS["MultiAgentHighway"],
        learning_starts=15,
        buffer_size=200,
        seed=0,
    )
    logger = RecordingLogger()
    model.set_logger(logger)
    collected: list[np.ndarray] = []
    sample = model._sample_action

    def recording_sample(*args, **kwargs):
        collected.append(np.array(model._last_obs, dtype=np.float32))
        return sample(*args, **kwargs)

    model._sample_action = recording_sample  # type: ignore[method-assign]
    model.learn(40)
    means = [v for k, v in logger.means if k == "rollout/urgency_mean"]
    fractions = [v for k, v in logger.means if k == "rollout/high_priority_fraction"]
    assert len(means) == len(fractions) == len(collected) == 40
    expected = [urgency(obs, model.policy.urgency_config) for obs in collected]
    np.testing.assert_allclose(means, [float(np.mean(u)) for u in expected], rtol=1e-6)
    assert fractions == [float(np.mean(u > model.urgency_threshold)) for u in expected]
    assert len({round(m, 6) for m in means}) > 1  # not one stale value


def test_set_training_mode_reaches_every_module_also_of_a_replaced_network():
    model = MQLC("MultiAgentHighway", make_tiny_env(), policy_kwargs=SMALL_NETS["MultiAgentHighway"])
    policy = model.policy
    nets = (policy.individual_q, policy.global_q)
    policy.set_training_mode(False)
    assert not any(m.training for net in nets for m in net.modules())
    nested = list(policy.individual_q.modules())[-1]
    nested.train(True)  # one submodule put back by hand
    policy.set_training_mode(False)
    assert not nested.training
    policy.global_q = policy.make_global_q()  # a new network, in training mode
    assert policy.global_q.training
    policy.set_training_mode(False)
    assert not any(m.training for m in policy.global_q.modules())
    policy.set_training_mode(True)
    assert all(m.training for net in (policy.individual_q, policy.global_q) for m in net.modules())
