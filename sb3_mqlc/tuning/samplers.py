"""Optuna search spaces, one sampler per algorithm, in rl-zoo3's style.

A sampler ``sample_<algo>_params(trial, n_actions, n_envs, additional_args) -> dict`` suggests raw
values (``one_minus_gamma``, ``batch_size_pow``, ...) and returns the algorithm's keyword arguments
through ``convert_<algo>_params``, so the same converter turns a stored trial's ``params`` back into
keyword arguments (rl-zoo3's ``HYPERPARAMS_CONVERTER``). Every value returned is plain YAML (no
classes), so the best set can be written to a file that ``sb3-mqlc train --hyperparams`` reads.

What is searched (see ``docs/tuning.md``):

- MQLC: lr_ind (``learning_rate``), lr_glo (``global_learning_rate``), lambda (``reg_coef``), the
  urgency threshold epsilon (``urgency_threshold``), alpha (``speed_variance_weight``), gamma,
  top-n, batch size, buffer size, target update interval and the exploration rule and its schedule;
- VDN / QMIX: gamma, learning rate, batch size, buffer size, target update interval and the
  epsilon schedule (MQLC's ranges); QMIX also the mixer's width (``mixer_kwargs.embed_dim``);
- DQN (SB3's DQN through AgentVecEnv, the baseline): rl-zoo3's DQN space (gamma, learning rate,
  batch size, train frequency and gradient steps, epsilon schedule, target update interval, net
  size) plus the buffer size, with ranges matched to MQLC's where both have the knob.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import optuna

NET_ARCHS: dict[str, list[int]] = {"small": [64, 64], "medium": [256, 256], "big": [400, 300]}
"""DQN network sizes by name (rl-zoo3's names); B-GAP's is ``medium``."""

BUFFER_SIZES = (5_000, 15_000, 50_000)
"""Replay buffer sizes searched (the paper's 15 000 in the middle)."""


def _gamma_batch(params: dict[str, Any], out: dict[str, Any]) -> None:
    out["gamma"] = 1.0 - params["one_minus_gamma"]
    out["batch_size"] = 2 ** params["batch_size_pow"]


def _suggest_td_basics(trial: optuna.Trial) -> dict[str, Any]:
    """gamma, learning rate, batch size and buffer size, in this order (DQN's and VDN's spaces)."""
    return {
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.01, 0.5, log=True),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 5e-3, log=True),
        "batch_size_pow": trial.suggest_int("batch_size_pow", 4, 7),
        "buffer_size": trial.suggest_categorical("buffer_size", list(BUFFER_SIZES)),
    }


def convert_mqlc_params(params: dict[str, Any]) -> dict[str, Any]:
    """MQLC keyword arguments from the raw values :func:`sample_mqlc_params` suggests."""
    out: dict[str, Any] = {}
    _gamma_batch(params, out)
    for key in (
        "learning_rate",
        "global_learning_rate",
        "reg_coef",
        "urgency_threshold",
        "speed_variance_weight",
        "top_n",
        "buffer_size",
        "target_update_interval",
        "exploration",
        "exploration_fraction",
    ):
        if key in params:  # QCOMBO has no arbitration knobs
            out[key] = params[key]
    if params["exploration"] == "epsilon":
        out["exploration_final_eps"] = params["exploration_final_eps"]
    else:
        out["boltzmann_final_temperature"] = params["boltzmann_final_temperature"]
    return out


def sample_mqlc_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """Sampler for MQLC (defaults of the paper's Table 3 all lie inside the ranges).

    ``additional_args["arbitration"] = False`` leaves out the arbitration knobs (urgency threshold,
    alpha, top-n): QCOMBO's space.
    """
    params: dict[str, Any] = {
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.01, 0.5, log=True),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 5e-3, log=True),
        "global_learning_rate": trial.suggest_float("global_learning_rate", 1e-4, 2e-2, log=True),
        "reg_coef": trial.suggest_float("reg_coef", 0.0, 1.0),
    }
    if additional_args.get("arbitration", True):
        params["urgency_threshold"] = trial.suggest_float("urgency_threshold", 0.25, 2.5)
        params["speed_variance_weight"] = trial.suggest_float("speed_variance_weight", 0.0, 4.0)
        params["top_n"] = trial.suggest_int("top_n", 1, min(3, n_actions or 3))
    params["batch_size_pow"] = trial.suggest_int("batch_size_pow", 4, 7)  # 16 .. 128
    params["buffer_size"] = trial.suggest_categorical("buffer_size", list(BUFFER_SIZES))
    params["target_update_interval"] = trial.suggest_int("target_update_interval", 10, 2000, log=True)
    params["exploration"] = trial.suggest_categorical("exploration", ["epsilon", "boltzmann"])
    params["exploration_fraction"] = trial.suggest_float("exploration_fraction", 0.05, 0.6)
    if params["exploration"] == "epsilon":
        params["exploration_final_eps"] = trial.suggest_float("exploration_final_eps", 0.0, 0.2)
    else:
        params["boltzmann_final_temperature"] = trial.suggest_float("boltzmann_final_temperature", 1e-3, 0.5, log=True)
    hyperparams = convert_mqlc_params(params)
    trial.set_user_attr("gamma", hyperparams["gamma"])
    trial.set_user_attr("batch_size", hyperparams["batch_size"])
    return hyperparams


def convert_dqn_params(params: dict[str, Any]) -> dict[str, Any]:
    """DQN keyword arguments from the raw values :func:`sample_dqn_params` suggests."""
    out: dict[str, Any] = {}
    _gamma_batch(params, out)
    for key in (
        "learning_rate",
        "train_freq",
        "buffer_size",
        "exploration_fraction",
        "exploration_final_eps",
        "target_update_interval",
    ):
        out[key] = params[key]
    out["gradient_steps"] = max(params["train_freq"] // params["subsample_steps"], 1)
    out["policy_kwargs"] = {"net_arch": list(NET_ARCHS[params["net_arch"]])}
    return out


def sample_dqn_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """Sampler for the DQN baseline (rl-zoo3's DQN space, ranges aligned with MQLC's)."""
    params = _suggest_td_basics(trial)
    params["train_freq"] = trial.suggest_int("train_freq", 1, 8)
    params["subsample_steps"] = trial.suggest_int("subsample_steps", 1, min(params["train_freq"], 4))
    params["exploration_fraction"] = trial.suggest_float("exploration_fraction", 0.05, 0.6)
    params["exploration_final_eps"] = trial.suggest_float("exploration_final_eps", 0.0, 0.2)
    params["target_update_interval"] = trial.suggest_int("target_update_interval", 10, 2000, log=True)
    params["net_arch"] = trial.suggest_categorical("net_arch", list(NET_ARCHS))
    hyperparams = convert_dqn_params(params)
    trial.set_user_attr("gamma", hyperparams["gamma"])
    trial.set_user_attr("batch_size", hyperparams["batch_size"])
    return hyperparams


def sample_qcombo_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """Sampler for QCOMBO: MQLC's space without the arbitration knobs it does not use."""
    return sample_mqlc_params(trial, n_actions, n_envs, {**additional_args, "arbitration": False})


MIXER_EMBED_DIMS = (16, 32, 64)
"""QMIX mixing-layer widths searched (PyMARL's 32 in the middle)."""


def convert_vdn_params(params: dict[str, Any]) -> dict[str, Any]:
    """VDN / QMIX keyword arguments from the raw values :func:`sample_vdn_params` suggests."""
    out: dict[str, Any] = {}
    _gamma_batch(params, out)
    for key in (
        "learning_rate",
        "buffer_size",
        "target_update_interval",
        "exploration_fraction",
        "exploration_final_eps",
    ):
        out[key] = params[key]
    if "mixer_embed_dim" in params:  # QMIX only
        out["policy_kwargs"] = {"mixer_kwargs": {"embed_dim": params["mixer_embed_dim"]}}
    return out


def sample_vdn_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """Sampler for VDN (MQLC's ranges for the knobs both have); ``additional_args["mixer"] = True``
    adds QMIX's mixer width."""
    params = _suggest_td_basics(trial)
    params |= {
        "target_update_interval": trial.suggest_int("target_update_interval", 10, 2000, log=True),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.6),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.0, 0.2),
    }
    if additional_args.get("mixer", False):
        params["mixer_embed_dim"] = trial.suggest_categorical("mixer_embed_dim", list(MIXER_EMBED_DIMS))
    hyperparams = convert_vdn_params(params)
    trial.set_user_attr("gamma", hyperparams["gamma"])
    trial.set_user_attr("batch_size", hyperparams["batch_size"])
    return hyperparams


def sample_qmix_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """Sampler for QMIX: VDN's space plus the mixing layer's width."""
    return sample_vdn_params(trial, n_actions, n_envs, {**additional_args, "mixer": True})


Sampler = Callable[[optuna.Trial, int, int, dict[str, Any]], dict[str, Any]]

HYPERPARAMS_SAMPLER: dict[str, Sampler] = {
    "mqlc": sample_mqlc_params,
    "qcombo": sample_qcombo_params,
    "vdn": sample_vdn_params,
    "qmix": sample_qmix_params,
    "dqn": sample_dqn_params,
    "double-dqn": sample_dqn_params,
    # MQLC's ablations and predictor variants share MQLC's space; without global decision, QCOMBO's
    **{
        name: sample_mqlc_params
        for name in ("mqlc-no-intention", "mqlc-no-graph", "mqlc-no-priority", "mqlc-lstm", "mqlc-cv")
    },
    "mqlc-no-global": sample_qcombo_params,
}
"""Samplers by algorithm name (the names of :data:`sb3_mqlc.experiments.algos.ALGOS`)."""

HYPERPARAMS_CONVERTER: dict[str, Callable[[dict[str, Any]], dict[str, Any]]] = {
    "mqlc": convert_mqlc_params,
    "qcombo": convert_mqlc_params,
    "vdn": convert_vdn_params,
    "qmix": convert_vdn_params,
    "dqn": convert_dqn_params,
    "double-dqn": convert_dqn_params,
    **{
        name: convert_mqlc_params
        for name in ("mqlc-no-intention", "mqlc-no-graph", "mqlc-no-priority", "mqlc-lstm", "mqlc-cv", "mqlc-no-global")
    },
}
"""Raw trial ``params`` -> keyword arguments, by algorithm name."""
