"""Algorithms the experiments and the CLI can train, keyed by name.

Every entry builds a model on a VecEnv of *joint* envs and trains it for a budget counted in joint
env steps, so all algorithms see the same amount of simulation. Factories are lazy: importing this
module imports no algorithm package.

| name | row of the paper | model | view of the env |
|---|---|---|---|
| ``random`` | Random | :class:`~sb3_mqlc.baselines.RandomAgent` | joint |
| ``const-idle``, ... | all agents one action | :class:`~sb3_mqlc.baselines.ConstantAgent` | joint |
| ``ddpg`` | DDPG | :class:`~sb3_mqlc.baselines.ArgmaxDDPG` | per agent, argmax of a 5-vector |
| ``ddpg-mbe`` | DDPG-MBE | :class:`~sb3_mqlc.baselines.DDPGMBE` (value expansion, H = 2) | as DDPG |
| ``dqn`` | DQN | SB3 ``DQN`` | per agent (AgentVecEnv) |
| ``double-dqn`` | Double DQN | :class:`~sb3_mqlc.baselines.DoubleDQN` | per agent |
| ``d3qn`` | D3QN | :class:`~sb3_mqlc.baselines.D3QN` | joint state, ``Discrete(5**N)`` |
| ``qcombo`` | QCOMBO | :class:`~sb3_mqlc.mqlc.QCOMBO` | joint |
| ``vdn`` | (not in the paper) | :class:`~sb3_mqlc.vdn.VDN`, ``"MlpPolicy"`` as QCOMBO | joint |
| ``qmix`` | (not in the paper) | :class:`~sb3_mqlc.qmix.QMIX`, ``"MlpPolicy"`` as QCOMBO | joint |
| ``mqlc`` | MQLC | :class:`~sb3_mqlc.mqlc.MQLC` + intention ``gcn_gru`` | joint |
| ``mqlc-no-intention`` ... | Table 8 ablations | MQLC with one switch turned | joint |
| ``mqlc-lstm``, ``mqlc-cv`` | Table 9 | MQLC with the LSTM / constant-velocity predictor | joint |
| ``mqlc-authors``, ``qcombo-authors``, ... | the row at the authors' schedule | as the row | as the row |

The ``-authors`` rows (``mqlc``, ``qcombo``, ``vdn``, ``qmix``, ``dqn``) train at the authors'
update schedule, :data:`AUTHORS_SCHEDULE`.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.vec_env import VecEnv

from sb3_mqlc.baselines.dqn import make_dqn
from sb3_mqlc.common.replay_ratio import keep_replay_ratio


@dataclass(frozen=True)
class AlgoSpec:
    """How to build, train and load one algorithm.

    :param build: ``(joint_venv, seed, hyperparams) -> model``
    :param agent_steps_per_joint_step: ``True`` if the model counts one timestep per agent
        (parameter sharing through AgentVecEnv), ``False`` if one per joint env step
    :param model_class: the class whose ``load`` restores a saved model
    :param env_config: env config overrides this algorithm needs (e.g. MQLC's ``intention``),
        merged over the user's ``config``
    :param trainable: ``False`` for policies with nothing to learn (Random)
    :param label: the row name in tables and figures
    """

    build: Callable[[VecEnv, int, dict[str, Any]], Any]
    agent_steps_per_joint_step: bool
    model_class: type[Any]
    env_config: dict[str, Any] = field(default_factory=dict)
    trainable: bool = True
    label: str = ""

    def timesteps(self, joint_steps: int, n_agents: int) -> int:
        """SB3 ``total_timesteps`` for a budget of ``joint_steps`` joint env steps."""
        return joint_steps * n_agents if self.agent_steps_per_joint_step else joint_steps

    def make_env_config(self, config: dict[str, Any] | None = None) -> dict[str, Any]:
        """The env config for this algorithm: ``config`` with :attr:`env_config` on top."""
        return {**(config or {}), **self.env_config}


def _random_spec() -> AlgoSpec:
    from sb3_mqlc.baselines.random_agent import RandomAgent

    return AlgoSpec(
        lambda venv, seed, hp: RandomAgent.from_env(venv, seed=seed),
        False,
        RandomAgent,
        trainable=False,
        label="Random",
    )


def _constant_spec(action: int) -> Callable[[], AlgoSpec]:
    """A lazy spec of the constant policy "every agent always ``action``" (nothing to train)."""

    def factory() -> AlgoSpec:
        from sb3_mqlc.baselines.constant_agent import META_ACTIONS, ConstantAgent

        return AlgoSpec(
            lambda venv, seed, hp: ConstantAgent.from_env(venv, action),
            False,
            ConstantAgent,
            trainable=False,
            label=f"all {META_ACTIONS[action]}",
        )

    return factory


def _dqn_spec() -> AlgoSpec:
    from stable_baselines3 import DQN

    return AlgoSpec(lambda venv, seed, hp: make_dqn(venv, seed=seed, **hp), True, DQN, label="DQN")


AUTHORS_SCHEDULE: dict[str, Any] = {"train_freq": 1, "gradient_steps": 1, "target_update_interval": 50}
"""The authors' update schedule (their rl-agents ``AbstractDQNAgent.record``): one gradient step per
joint transition, targets copied every 50 gradient steps. MQLC and QCOMBO add
``update_schedule="authors"`` (three optimiser steps in turn, :meth:`~sb3_mqlc.mqlc.MQLC.train`);
VDN, QMIX and DQN have one loss, so their nearest equivalent is the frequency alone."""


def _dqn_authors_spec() -> AlgoSpec:
    """DQN at the authors' frequency: one step of 32 agent transitions per joint transition (one
    AgentVecEnv call, N agent steps) and a target copy every 50 of them (SB3 counts the interval in
    agent steps: 50 N)."""
    from stable_baselines3 import DQN

    def build(venv: VecEnv, seed: int, hp: dict[str, Any]) -> Any:
        n_agents = int(venv.action_space.nvec.size)  # type: ignore[attr-defined]
        schedule = {**AUTHORS_SCHEDULE, "target_update_interval": AUTHORS_SCHEDULE["target_update_interval"] * n_agents}
        return make_dqn(venv, seed=seed, **{**schedule, **hp})

    return AlgoSpec(build, True, DQN, label="DQN (authors' schedule)")


def _double_dqn_spec() -> AlgoSpec:
    from sb3_mqlc.baselines.double_dqn import DoubleDQN, make_double_dqn

    return AlgoSpec(lambda venv, seed, hp: make_double_dqn(venv, seed=seed, **hp), True, DoubleDQN, label="Double DQN")


def _d3qn_spec() -> AlgoSpec:
    from sb3_mqlc.baselines.d3qn import D3QN, make_d3qn

    return AlgoSpec(lambda venv, seed, hp: make_d3qn(venv, seed=seed, **hp), False, D3QN, label="D3QN")


def _ddpg_spec() -> AlgoSpec:
    from sb3_mqlc.baselines.ddpg import ArgmaxDDPG, make_ddpg

    return AlgoSpec(lambda venv, seed, hp: make_ddpg(venv, seed=seed, **hp), True, ArgmaxDDPG, label="DDPG")


def _ddpg_mbe_spec() -> AlgoSpec:
    from sb3_mqlc.baselines.ddpg_mbe import DDPGMBE, make_ddpg_mbe

    return AlgoSpec(lambda venv, seed, hp: make_ddpg_mbe(venv, seed=seed, **hp), True, DDPGMBE, label="DDPG-MBE")


def _mqlc_family(
    label: str, algo: str = "mqlc", intention: str | None = "gcn_gru", **defaults: Any
) -> Callable[[], AlgoSpec]:
    """A lazy spec of MQLC (or QCOMBO) with some switches set; ``hyperparams`` override them."""

    def factory() -> AlgoSpec:
        from sb3_mqlc.mqlc import MQLC, QCOMBO

        cls = QCOMBO if algo == "qcombo" else MQLC
        switches = dict(defaults)
        policy = switches.pop("policy", "MlpPolicy" if algo == "qcombo" else "MultiAgentHighway")

        def build(venv: VecEnv, seed: int, hp: dict[str, Any]) -> Any:
            kwargs = {**switches, **hp}
            if venv.num_envs > 1 and not {"train_freq", "gradient_steps"} & set(hp):
                # K envs at the single-env replay ratio (MQLC's: 1 gradient step per 4 joint transitions)
                defaults = inspect.signature(MQLC.__init__).parameters
                kwargs["train_freq"], kwargs["gradient_steps"] = keep_replay_ratio(
                    venv.num_envs,
                    switches.get("train_freq", defaults["train_freq"].default),
                    switches.get("gradient_steps", defaults["gradient_steps"].default),
                )
            return cls(kwargs.pop("policy", policy), venv, seed=seed, **kwargs)

        env_config = {} if intention is None else {"intention": intention}
        return AlgoSpec(build, False, cls, env_config=env_config, label=label)

    return factory


def _decomposition_spec(label: str, algo: str, **defaults: Any) -> Callable[[], AlgoSpec]:
    """A lazy spec of VDN or QMIX: QCOMBO's network (``"MlpPolicy"``) and no intention, so the rows
    differ from QCOMBO's only in how the agents' values are combined; ``hyperparams`` may set
    ``policy``."""

    def factory() -> AlgoSpec:
        from sb3_mqlc.qmix import QMIX
        from sb3_mqlc.vdn import VDN

        cls = QMIX if algo == "qmix" else VDN

        def build(venv: VecEnv, seed: int, hp: dict[str, Any]) -> Any:
            kwargs = {**defaults, **hp}
            return cls(kwargs.pop("policy", "MlpPolicy"), venv, seed=seed, **kwargs)

        return AlgoSpec(build, False, cls, label=label)

    return factory


ALGOS: dict[str, Callable[[], AlgoSpec]] = {
    "random": _random_spec,
    # reference rows: every agent always the same meta-action (0 LANE_LEFT ... 4 SLOWER)
    "const-left": _constant_spec(0),
    "const-idle": _constant_spec(1),
    "const-right": _constant_spec(2),
    "const-faster": _constant_spec(3),
    "const-slower": _constant_spec(4),
    "ddpg": _ddpg_spec,
    "ddpg-mbe": _ddpg_mbe_spec,
    "dqn": _dqn_spec,
    "double-dqn": _double_dqn_spec,
    "d3qn": _d3qn_spec,
    "qcombo": _mqlc_family("QCOMBO", algo="qcombo", intention=None),
    "vdn": _decomposition_spec("VDN", "vdn"),
    "qmix": _decomposition_spec("QMIX", "qmix"),
    "mqlc": _mqlc_family("MQLC"),
    # Table 8 ablations: one switch each
    "mqlc-no-intention": _mqlc_family("MQLC without intention", intention=None),
    "mqlc-no-graph": _mqlc_family("MQLC without h_sur and h_env", policy="MlpPolicy"),
    "mqlc-no-global": _mqlc_family("MQLC without global decision", arbitration="individual"),
    "mqlc-no-priority": _mqlc_family("MQLC without decision priority", arbitration="global"),
    # the authors' update schedule (issue 27's control (a)): one gradient step per joint transition
    "mqlc-authors": _mqlc_family("MQLC (authors' schedule)", update_schedule="authors", **AUTHORS_SCHEDULE),
    "qcombo-authors": _mqlc_family(
        "QCOMBO (authors' schedule)", algo="qcombo", intention=None, update_schedule="authors", **AUTHORS_SCHEDULE
    ),
    "vdn-authors": _decomposition_spec("VDN (authors' schedule)", "vdn", **AUTHORS_SCHEDULE),
    "qmix-authors": _decomposition_spec("QMIX (authors' schedule)", "qmix", **AUTHORS_SCHEDULE),
    "dqn-authors": _dqn_authors_spec,
    # Table 9: the intention predictor
    "mqlc-lstm": _mqlc_family("MQLC (LSTM predictor)", intention="lstm"),
    "mqlc-cv": _mqlc_family("MQLC (constant-velocity predictor)", intention="constant_velocity"),
}
"""Lazy factories of every algorithm, keyed by the name the CLI uses."""

COMPARISON_ALGOS = ("random", "ddpg", "ddpg-mbe", "dqn", "double-dqn", "d3qn", "qcombo", "vdn", "qmix", "mqlc")
"""Table 5's rows, plus VDN and QMIX beside QCOMBO (not in the paper)."""

CONSTANT_ALGOS = ("const-left", "const-idle", "const-right", "const-faster", "const-slower")
"""The five constant reference policies (no training)."""

ABLATION_ALGOS = ("mqlc", "mqlc-no-intention", "mqlc-no-graph", "mqlc-no-global", "mqlc-no-priority")
"""Table 8's rows."""


def get_algo(name: str) -> AlgoSpec:
    """The :class:`AlgoSpec` of ``name``; ``ValueError`` listing the known names otherwise."""
    if name not in ALGOS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {sorted(ALGOS)}")
    return ALGOS[name]()


def algo_of_model(path: str | Path, algo: str | None = None) -> str:
    """The row name to evaluate the saved model at ``path`` as: ``algo`` if given and its class can
    load the file, else the first row (in :data:`ALGOS` order) whose class lists the saved policy
    class and whose env observes as many features as the model (7: intention on, 5: off).

    :raises ValueError: the file is not an SB3 model of this package, or ``algo`` contradicts it
        (naming both)
    """
    from sb3_mqlc.common.joint_off_policy import read_saved_data

    data = read_saved_data(path)
    policy_class = data.get("policy_class")
    if not isinstance(policy_class, type):
        raise ValueError(f"{path}: no policy class in its data; not an SB3 model saved by this package")
    features = getattr(data.get("observation_space"), "shape", (None,))[-1]

    def loads(name: str) -> bool:
        spec = get_algo(name)
        return spec.trainable and policy_class in set(getattr(spec.model_class, "policy_aliases", {}).values())

    fitting = [n for n in ALGOS if loads(n)]
    if algo is not None:
        if algo not in fitting:
            raise ValueError(
                f"{path} holds a {policy_class.__name__} model ({', '.join(fitting) or 'no row of this package'}), not "
                f"one --algo {algo!r} ({get_algo(algo).model_class.__name__}) loads; drop --algo or use one of those"
            )
        return algo
    if not fitting:
        raise ValueError(f"{path} holds a {policy_class.__name__} model, which no row of this package loads")
    same_features = [n for n in fitting if ("intention" in get_algo(n).env_config) == (features == 7)]
    return (same_features or fitting)[0]


def hyperparams_for(data: dict[str, Any], algo: str, path: str | None = None) -> dict[str, Any]:
    """The keyword arguments of ``algo`` in a ``--hyperparams`` mapping: its own entry where the
    mapping is keyed by row names (what ``compare`` and ``tune``'s ``best_hyperparams.yml`` use),
    else the mapping itself (a flat file of one algorithm's arguments, as ``train`` always took)."""
    if data and all(key in ALGOS and isinstance(value, dict) for key, value in data.items()):
        if algo not in data:
            raise ValueError(f"{path or 'the hyperparameters'} holds settings for {sorted(data)}, not for {algo!r}")
        return dict(data[algo])
    return data


def load_hyperparams(path: str | None) -> dict:
    """Keyword arguments for the algorithm from a YAML file (``{}`` without one)."""
    if path is None:
        return {}
    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:  # the parser's own words, without its traceback
        raise ValueError(f"{path}: not valid YAML ({' '.join(str(exc).split())})") from None
    if data is None:  # an empty file
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of hyperparameters, got {type(data).__name__}")
    return data
