"""MQLC / QCOMBO settings: a bad value raises naming the field; any accepted one trains finitely."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sb3_mqlc import MQLC, QCOMBO
from tests.helpers import SMALL_NETS, make_tiny_env

NAN, INF = math.nan, math.inf
ENV = make_tiny_env(duration=4)
"""One tiny env for every example (MQLC resets it)."""


def build(algo: type[MQLC] = MQLC, **kwargs) -> MQLC:
    base = dict(policy_kwargs=SMALL_NETS["MlpPolicy"], learning_starts=5, buffer_size=100, batch_size=4, seed=0)
    return algo("MlpPolicy", ENV, **{**base, **kwargs})


@pytest.mark.parametrize(
    ("kwargs", "error", "field"),
    [
        ({"reg_coef": NAN}, ValueError, "reg_coef"),
        ({"reg_coef": INF}, ValueError, "reg_coef"),
        ({"reg_coef": -0.1}, ValueError, "reg_coef"),
        ({"agent_weights": [1.0, NAN]}, ValueError, r"agent_weights\[1\]"),
        ({"agent_weights": INF}, ValueError, "agent_weights"),
        ({"agent_weights": "1"}, TypeError, "agent_weights"),
        ({"global_learning_rate": NAN}, ValueError, "global_learning_rate"),
        ({"global_learning_rate": -5e-3}, ValueError, "global_learning_rate"),
        ({"learning_rate": -5e-4}, ValueError, "learning_rate"),
        ({"learning_rate": INF}, ValueError, "learning_rate"),
        ({"learning_rate": lambda progress: -1.0}, ValueError, r"learning_rate\(1.0\)"),
        ({"max_grad_norm": NAN}, ValueError, "max_grad_norm"),
        ({"max_grad_norm": 0.0}, ValueError, "max_grad_norm"),
        ({"urgency_threshold": NAN}, ValueError, "urgency_threshold"),
        ({"urgency_threshold": -1.0}, ValueError, "urgency_threshold"),
        ({"speed_variance_weight": NAN}, ValueError, "speed_variance_weight"),
        ({"speed_variance_weight": INF}, ValueError, "speed_variance_weight"),
        ({"top_n": 2.7}, TypeError, "top_n"),
        ({"top_n": 0}, ValueError, "top_n"),
        ({"top_n": 6}, ValueError, "top_n"),
        ({"gamma": 1.5}, ValueError, "gamma"),
        ({"tau": 0.0}, ValueError, "tau"),
        ({"batch_size": 0}, ValueError, "batch_size"),
        ({"buffer_size": 2.5}, TypeError, "buffer_size"),
        ({"train_freq": (4, "epoch")}, ValueError, "train_freq"),
        ({"gradient_steps": 0}, ValueError, "gradient_steps"),
        ({"target_update_interval": 0}, ValueError, "target_update_interval"),
        ({"exploration_fraction": 0.0}, ValueError, "exploration_fraction"),
        ({"exploration_final_eps": 1.5}, ValueError, "exploration_final_eps"),
        ({"boltzmann_final_temperature": 0.0}, ValueError, "boltzmann_final_temperature"),
        ({"exploration": "softmax"}, ValueError, "exploration"),
        ({"seed": -1}, ValueError, "seed"),
        ({"urgency_kwargs": {"density_radius": INF}}, ValueError, "density_radius"),
        ({"urgency_kwargs": {"lanes_count": 2.5}}, TypeError, "lanes_count"),
    ],
)
@pytest.mark.parametrize("algo", [MQLC, QCOMBO])
def test_bad_setting_raises_naming_the_field(algo, kwargs, error, field):
    with pytest.raises(error, match=field):
        build(algo, **kwargs)


def test_set_arbitration_checks_the_mode():
    model = build()
    with pytest.raises(ValueError, match="arbitration"):
        model.set_arbitration("vote")


WILD = st.sampled_from([-1, 0, 1, 3, 2.7, 0.5, 1e-3, -1e-3, NAN, INF, "3", None, True, (1, "step"), (1, "epoch")])
KEYS = [
    "learning_rate",
    "global_learning_rate",
    "batch_size",
    "tau",
    "gamma",
    "train_freq",
    "gradient_steps",
    "target_update_interval",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
    "boltzmann_initial_temperature",
    "boltzmann_final_temperature",
    "max_grad_norm",
    "reg_coef",
    "agent_weights",
    "top_n",
    "urgency_threshold",
    "speed_variance_weight",
]


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    kwargs=st.dictionaries(st.sampled_from(KEYS), WILD, max_size=3),
    exploration=st.sampled_from(["epsilon", "boltzmann"]),
    arbitration=st.sampled_from(["priority", "individual", "global"]),
)
def test_any_settings_train_finitely_or_raise_a_clear_error(kwargs, exploration, arbitration):
    try:
        model = build(exploration=exploration, arbitration=arbitration, **kwargs)
    except (TypeError, ValueError) as exc:
        assert any(key in str(exc) for key in kwargs), f"{exc!r} names none of {list(kwargs)}"
        return
    model.learn(16)
    assert all(th.isfinite(p).all() for p in model.policy.parameters())
    actions, _ = model.predict(ENV.reset(seed=0)[0], deterministic=False)
    assert ENV.action_space.contains(actions)
    if "top_n" in kwargs:
        assert model.top_n == kwargs["top_n"] and isinstance(kwargs["top_n"], int)
    assert np.isfinite(model.exploration_rate)
