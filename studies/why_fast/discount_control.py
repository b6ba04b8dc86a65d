"""Rank policies by the discounted return a learner optimises and by the table's undiscounted Reward.

    python studies/why_fast/discount_control.py --scenario normal --preset paper --episodes 50 \
        --model DQN=dqn:runs/rerun/normal-paper/runs/dqn/seed0/model.zip

Plays the five constant policies (and any saved models given with ``--model LABEL=ALGO:PATH``) on
the evaluation seeds 1 000 000, 1 000 001, ... and prints, per policy and discount, the mean over
agents and episodes of each agent's return from the first state, G_0 = sum_t gamma^t r_{i,t}
(``sb3_mqlc.experiments.discount``), ± the 95 % t half-width over episodes, and the policies' rank.
gamma = 1 is the table's Reward divided by the number of agents. If the best policy at the
learner's gamma (0.8 in the paper) is not the best at gamma = 1, a learner that maximises its own
objective well loses on the table, which is the control of docs/results/why-fast.md ("why driving fast").
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import numpy as np

from sb3_mqlc.baselines.constant_agent import META_ACTIONS, ConstantAgent
from sb3_mqlc.envs import register_envs
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.discount import policy_values
from sb3_mqlc.experiments.metrics import Policy, as_policy
from sb3_mqlc.experiments.protocol import eval_seeds
from sb3_mqlc.experiments.stats import mean_ci


def _policies(scenario: str, config: dict, models: list[str]) -> dict[str, tuple[Policy, gym.Env]]:
    """Each policy with the env it reads (a model's algorithm may add to the observation, e.g.
    MQLC's intention; the traffic on a seed is the same)."""
    env = gym.make("MultiAgentHighway-v0", scenario=scenario, config=config)
    n_agents = int(env.unwrapped.config["controlled_vehicles"])  # type: ignore[attr-defined]
    out = {f"all {name}": (as_policy(ConstantAgent(n_agents, a)), env) for a, name in enumerate(META_ACTIONS)}
    for item in models:
        label, _, rest = item.partition("=")
        algo, _, path = rest.partition(":")
        if not (label and algo and path):
            raise SystemExit(f"--model must be LABEL=ALGO:PATH, got {item!r}")
        spec = get_algo(algo)
        model_env = gym.make("MultiAgentHighway-v0", scenario=scenario, config=spec.make_env_config(config))
        out[label] = (as_policy(spec.model_class.load(path, device="cpu")), model_env)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal", choices=["sparse", "normal", "dense"])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--config", default="{}", help="JSON of env config overrides")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.8, 0.9, 0.95, 0.99, 1.0])
    parser.add_argument("--model", action="append", default=[], help="LABEL=ALGO:PATH of a saved model")
    args = parser.parse_args()

    register_envs()
    config = {"preset": args.preset, **json.loads(args.config)}
    seeds = eval_seeds(args.episodes)
    policies = _policies(args.scenario, config, args.model)
    values = {name: policy_values(env, policy, seeds, args.gammas) for name, (policy, env) in policies.items()}
    means = {g: {name: v[g].mean() for name, v in values.items()} for g in args.gammas}
    ranks = {g: {name: 1 + sorted(m.values(), reverse=True).index(m[name]) for name in m} for g, m in means.items()}

    print(f"{args.scenario}, config {config}, {args.episodes} episodes on seeds {seeds[0]}-{seeds[-1]}\n")
    print("| policy | " + " | ".join(f"G_0, γ = {g:g} (rank)" for g in args.gammas) + " |")
    print("|---" * (len(args.gammas) + 1) + "|")
    for name, by_gamma in values.items():
        cells = []
        for g in args.gammas:
            # one value per episode: the agents of an episode share its traffic, so they are not independent
            per_episode = by_gamma[g].reshape(args.episodes, -1).mean(axis=1)
            mean, half = mean_ci(per_episode)
            cells.append(f"{mean:.2f} ± {half:.2f} ({ranks[g][name]})")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
