"""MQLC quickstart (the README snippet): train, save, load, predict, evaluate.

    python examples/quickstart.py                         # a short smoke run (~2 minutes)
    python examples/quickstart.py --timesteps 20000 --progress-bar   # the README budget

``MQLC("MultiAgentHighway", env)`` builds the paper's networks (GCN h_sur, h_env, h_ori) with the
defaults of its Table 3; ``predict`` runs the priority-gated global arbitration (Algorithm 1).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sb3_mqlc  # noqa: F401  (registers "MultiAgentHighway-v0")
from sb3_mqlc import MQLC


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal", choices=["sparse", "normal", "dense"])
    parser.add_argument("--timesteps", type=int, default=300, help="joint env steps of training")
    parser.add_argument("--progress-bar", action="store_true")
    parser.add_argument("--path", default="mqlc_normal")
    args = parser.parse_args()

    env = gym.make("MultiAgentHighway-v0", scenario=args.scenario)  # normal: 3 AVs + 15 human drivers
    model = MQLC("MultiAgentHighway", env, verbose=1, seed=0)
    model.learn(total_timesteps=args.timesteps, progress_bar=args.progress_bar)
    model.save(args.path)

    model = MQLC.load(args.path, env=env)
    obs, _ = env.reset(seed=1)
    joint_action, _ = model.predict(obs, deterministic=True)  # one action per AV
    print("joint action:", joint_action, "high priority:", model.policy.last_arbitration.high_priority.tolist())

    mean_reward, std_reward = evaluate_policy(model, Monitor(env), n_eval_episodes=3)
    print(f"evaluation Reward (sum over agents and steps): {mean_reward:.2f} +/- {std_reward:.2f}")


if __name__ == "__main__":
    main()
