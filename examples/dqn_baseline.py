"""SB3's DQN (one shared network for every agent) on MultiAgentHighway, against a random policy.

    python examples/dqn_baseline.py --scenario normal --timesteps 400 --eval-episodes 5 --seed 0

Trains ``DQN("MlpPolicy")`` with B-GAP's settings through ``AgentVecEnv`` for a budget counted in
joint env steps, then evaluates the deterministic policy and a random policy on the same fixed
evaluation seeds (disjoint from the training seed) and prints Length, Speed and Reward.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import sb3_mqlc  # noqa: F401  (registers MultiAgentHighway-v0)
from sb3_mqlc.baselines.dqn import learn_joint_steps, make_dqn
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.metrics import evaluate, format_summary, random_policy, summarize
from sb3_mqlc.experiments.protocol import check_training_seed, eval_seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal", choices=sorted(sb3_mqlc.envs.SCENARIOS))
    parser.add_argument("--timesteps", type=int, default=400, help="training budget in joint env steps")
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--n-envs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    seed = check_training_seed(args.seed)
    start = time.time()
    model = make_dqn(make_joint_vec_env(args.scenario, n_envs=args.n_envs, seed=seed), seed=seed)
    learn_joint_steps(model, args.timesteps)
    print(f"trained DQN for {args.timesteps} joint env steps on {args.scenario!r} in {time.time() - start:.0f} s")

    env = gym.make("MultiAgentHighway-v0", scenario=args.scenario)
    seeds = eval_seeds(args.eval_episodes)
    print(format_summary("DQN", summarize(evaluate(model, env, seeds))))
    print(format_summary("Random", summarize(evaluate(random_policy(env, seed), env, seeds))))


if __name__ == "__main__":
    main()
