"""Cost of MQLC's two global heads: the paper's 5^N output layer against Q_omega(s, a).

For each case, MQLC (``"MultiAgentHighway"`` policy, its defaults) is trained for the same budget
of joint env steps, the cases interleaved in rounds (a chunk of each, then again) so that a busier
moment of a shared machine hits all alike, and ``MQLCPolicy._predict`` (individual Q, urgency,
global Q, arbitration) is timed on one observation as a wall-clock median:

- ``dense`` (5 AVs + 30 HDVs) with ``global_head="joint_output"`` (3125 outputs) and
  ``"action_input"``;
- 10 AVs + 40 HDVs with ``"action_input"`` only (the 5^10-output head would have 5 * 10^9 weights).

    python benchmarks/global_head_speed.py --joint-steps 400 --rounds 4 --threads 1
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import torch as th

import sb3_mqlc  # noqa: F401  (registers MultiAgentHighway-v0)
from sb3_mqlc import MQLC

CASES = {
    "dense, joint_output": ({"controlled_vehicles": 5, "vehicles_count": 30}, "joint_output"),
    "dense, action_input": ({"controlled_vehicles": 5, "vehicles_count": 30}, "action_input"),
    "10 AVs + 40 HDVs, action_input": ({"controlled_vehicles": 10, "vehicles_count": 40}, "action_input"),
}


def make_model(config: dict, head: str, seed: int) -> MQLC:
    env = gym.make("MultiAgentHighway-v0", scenario="dense", config=config)
    return MQLC("MultiAgentHighway", env, seed=seed, device="cpu", policy_kwargs={"global_head": head})


def predict_ms(model: MQLC, seed: int, repeats: int) -> float:
    obs, _ = model.get_env().envs[0].reset(seed=seed)  # type: ignore[attr-defined]
    tensor = th.as_tensor(obs[None])
    model.policy.set_training_mode(False)
    times = []
    with th.no_grad():
        for _ in range(repeats):
            start = time.perf_counter()
            model.policy._predict(tensor, deterministic=True)
            times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--joint-steps", type=int, default=400)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--predict-repeats", type=int, default=50)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    models = {name: make_model(config, head, args.seed) for name, (config, head) in CASES.items()}
    chunk = args.joint_steps // args.rounds
    seconds = dict.fromkeys(models, 0.0)
    for r in range(args.rounds):
        for name, model in models.items():
            start = time.perf_counter()
            model.learn(chunk, reset_num_timesteps=r == 0)
            seconds[name] += time.perf_counter() - start
    steps = chunk * args.rounds
    print(f"{platform.processor() or platform.machine()}, torch threads {args.threads}, load {os.getloadavg()}")
    print(f"| case | global Q parameters | train ms / joint step ({steps} steps) | predict ms (median) |")
    print("|---|---|---|---|")
    for name, model in models.items():
        n_params = sum(p.numel() for p in model.global_q.parameters())
        ms_step = 1000 * seconds[name] / steps
        print(f"| {name} | {n_params:,} | {ms_step:.1f} | {predict_ms(model, args.seed, args.predict_repeats):.2f} |")


if __name__ == "__main__":
    main()
