"""The search spaces: plain-YAML keyword arguments every algorithm accepts, rl-zoo3's signature."""

from __future__ import annotations

import optuna
import pytest
import yaml

from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.algos import ALGOS
from sb3_mqlc.tuning.samplers import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
from tests.helpers import TINY

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _sampled(algo: str, n: int, seed: int = 0) -> list[tuple[dict, dict]]:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    out = []
    for _ in range(n):
        trial = study.ask()
        out.append((HYPERPARAMS_SAMPLER[algo](trial, 5, 1, {"using_her_replay_buffer": False}), trial.params))
        study.tell(trial, 0.0)
    return out


def test_every_sampler_names_a_known_algorithm():
    assert {"mqlc", "dqn"} <= set(HYPERPARAMS_SAMPLER)
    assert set(HYPERPARAMS_SAMPLER) <= set(ALGOS), set(HYPERPARAMS_SAMPLER) - set(ALGOS)
    assert set(HYPERPARAMS_CONVERTER) >= set(HYPERPARAMS_SAMPLER)


@pytest.mark.parametrize("algo", ["mqlc", "qcombo", "dqn", "vdn", "qmix"])
def test_samples_are_plain_yaml_and_convertible(algo):
    for hyperparams, params in _sampled(algo, 8):
        assert yaml.safe_load(yaml.safe_dump(hyperparams)) == hyperparams
        assert HYPERPARAMS_CONVERTER[algo](params) == hyperparams
        assert 0 < hyperparams["gamma"] < 1 and hyperparams["batch_size"] in (16, 32, 64, 128)


def test_mqlc_space_covers_the_brief():
    keys = set().union(*(hp for hp, _ in _sampled("mqlc", 12)))
    assert {
        "learning_rate",
        "global_learning_rate",
        "reg_coef",
        "urgency_threshold",
        "speed_variance_weight",
        "gamma",
        "top_n",
        "batch_size",
        "buffer_size",
        "target_update_interval",
        "exploration",
        "exploration_fraction",
    } <= keys
    assert {"exploration_final_eps", "boltzmann_final_temperature"} & keys
    qcombo_keys = set().union(*(hp for hp, _ in _sampled("qcombo", 4)))
    assert not {"urgency_threshold", "speed_variance_weight", "top_n"} & qcombo_keys


def test_sampled_kwargs_build_the_models():
    from sb3_mqlc.baselines.dqn import make_dqn
    from sb3_mqlc.mqlc import MQLC

    venv = make_joint_vec_env("sparse", n_envs=1, seed=0, config=dict(TINY))
    try:
        for hyperparams, _ in _sampled("mqlc", 3, seed=1):
            model = MQLC("MlpPolicy", venv, seed=0, **hyperparams)
            assert model.top_n == hyperparams["top_n"] and model.reg_coef == hyperparams["reg_coef"]
        for hyperparams, _ in _sampled("dqn", 3, seed=1):
            model = make_dqn(venv, seed=0, **hyperparams)
            assert model.batch_size == hyperparams["batch_size"]
    finally:
        venv.close()


def test_vdn_qmix_samples_build_the_compare_rows():
    from sb3_mqlc.experiments.algos import get_algo

    venv = make_joint_vec_env("sparse", n_envs=1, seed=0, config=dict(TINY))
    try:
        for algo in ("vdn", "qmix"):
            for hyperparams, _ in _sampled(algo, 2, seed=2):
                model = get_algo(algo).build(venv, 0, hyperparams)
                assert type(model).__name__ == algo.upper() and model.batch_size == hyperparams["batch_size"]
                if algo == "qmix":
                    assert model.mixer.embed_dim == hyperparams["policy_kwargs"]["mixer_kwargs"]["embed_dim"]
                else:
                    assert "policy_kwargs" not in hyperparams
    finally:
        venv.close()
