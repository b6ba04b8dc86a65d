"""Distribution of the urgency (Eq. 14) on a random-action rollout, for the calibration of its scales.

The paper's Figure 7 shows more than half of the decisions below 0.5 and about 9 % above 1.5; the
default scales of ``sb3_mqlc.common.urgency.UrgencyConfig`` were chosen so that this rollout on
``normal`` looks like that (see docs/mqlc.md).

    python benchmarks/urgency_distribution.py --scenario normal --episodes 40 --seed 1000
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import sb3_mqlc  # noqa: F401  (registers MultiAgentHighway-v0)
from sb3_mqlc.common.urgency import UrgencyConfig, urgency, urgency_terms

BINS = (0.0, 0.5, 1.0, 1.5, np.inf)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args()
    env = gym.make("MultiAgentHighway-v0", scenario=args.scenario)
    observations = []
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + episode)
        env.action_space.seed(episode)
        done = False
        while not done:
            observations.append(obs)
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
    obs = np.stack(observations)
    config = UrgencyConfig()
    values = urgency(obs, config).reshape(-1)
    terms = {k: v.reshape(-1) for k, v in urgency_terms(obs, config).items()}
    print(f"{args.scenario}: {len(observations)} steps x {obs.shape[1]} agents = {values.size} decisions; {config}")
    for low, high in zip(BINS[:-1], BINS[1:]):
        share = np.mean((values >= low) & (values < high))
        print(f"  urgency in [{low}, {high}): {100 * share:5.1f} %")
    print(
        f"  mean {values.mean():.3f}, median {np.median(values):.3f}, above 1 (high priority): "
        f"{100 * np.mean(values > 1.0):.1f} %"
    )
    for name, term in terms.items():
        print(f"  {name}: mean {term.mean():.2f}, 10/50/90 % {np.percentile(term, [10, 50, 90]).round(2)}")


if __name__ == "__main__":
    main()
