"""MQLC's cost: wall-clock per joint env step against SB3 DQN, and ``predict`` time.

1. Training: MQLC (``"MultiAgentHighway"`` policy, its defaults: a gradient step on both networks
   every 4 joint steps) and SB3 ``DQN("MlpPolicy")`` through ``AgentVecEnv`` with B-GAP's
   settings (``sb3_mqlc.baselines.dqn.make_dqn``), each on its own ``normal`` env, for the same
   budget in joint env steps. The budget is run in interleaved rounds (a chunk of MQLC, a chunk
   of DQN, ...) so that a busier moment of a shared machine hits both alike; the ratio is
   MQLC's seconds per joint step over DQN's. ``--mqlc-train-freq 1 --dqn-train-freq 1`` compares
   one gradient step per joint step for both.
2. ``predict`` on ``dense`` (5 agents, top-2: at most 2^5 = 32 candidates): the network time
   (``MQLCPolicy._predict`` on a ready tensor: individual Q of the 5 agents, urgency, global Q,
   arbitration) as wall-clock median and as thread CPU time (what it costs when the machine is
   shared), and the full ``model.predict`` from a NumPy observation.

    python benchmarks/mqlc_speed.py --timesteps 600 --rounds 6 --threads 1

Both algorithms run with the same torch thread count (``--threads``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np
import torch as th

import sb3_mqlc  # noqa: F401  (registers MultiAgentHighway-v0)
from sb3_mqlc import MQLC
from sb3_mqlc.baselines.dqn import make_dqn
from sb3_mqlc.envs import make_joint_vec_env


def training_speed(
    scenario: str, joint_steps: int, rounds: int, seed: int, dqn_train_freq: int | None, mqlc_train_freq: int | None
) -> dict:
    mqlc_kwargs = {} if mqlc_train_freq is None else {"train_freq": mqlc_train_freq}
    mqlc = MQLC("MultiAgentHighway", make_joint_vec_env(scenario, seed=seed), seed=seed, **mqlc_kwargs)
    overrides = {} if dqn_train_freq is None else {"train_freq": dqn_train_freq}
    dqn = make_dqn(make_joint_vec_env(scenario, seed=seed + 1), seed=seed, **overrides)
    n_agents = dqn.get_env().n_agents
    chunk = joint_steps // rounds
    seconds = {"mqlc": 0.0, "dqn": 0.0}
    for r in range(rounds):
        start = time.perf_counter()
        mqlc.learn(chunk, reset_num_timesteps=r == 0)
        seconds["mqlc"] += time.perf_counter() - start
        start = time.perf_counter()
        dqn.learn(chunk * n_agents, reset_num_timesteps=r == 0)
        seconds["dqn"] += time.perf_counter() - start
    steps = chunk * rounds
    return {
        "joint_steps": steps,
        "mqlc_ms_per_step": 1000 * seconds["mqlc"] / steps,
        "dqn_ms_per_step": 1000 * seconds["dqn"] / steps,
        "mqlc_updates": mqlc._n_updates,
        "dqn_updates": dqn._n_updates,
        "ratio": seconds["mqlc"] / seconds["dqn"],
    }


def predict_speed(scenario: str, repeats: int, seed: int) -> dict:
    env = gym.make("MultiAgentHighway-v0", scenario=scenario)
    model = MQLC("MultiAgentHighway", env, seed=seed, device="cpu")
    obs, _ = env.reset(seed=seed)
    tensor = th.as_tensor(obs[None])
    policy = model.policy
    policy.set_training_mode(False)
    network, full = [], []
    with th.no_grad():
        for _ in range(10):
            policy._predict(tensor, deterministic=True)
        cpu_start = time.thread_time()
        for _ in range(repeats):
            start = time.perf_counter()
            policy._predict(tensor, deterministic=True)
            network.append(time.perf_counter() - start)
        network_cpu = (time.thread_time() - cpu_start) / repeats
    for _ in range(repeats):
        start = time.perf_counter()
        model.predict(obs, deterministic=True)
        full.append(time.perf_counter() - start)
    candidates = int(policy.last_arbitration.candidates.sum(-1).prod())
    return {
        "n_agents": model.n_agents,
        "candidates": candidates,
        "network_ms": 1000 * statistics.median(network),
        "network_cpu_ms": 1000 * network_cpu,
        "predict_ms": 1000 * statistics.median(full),
    }


def tiny_op_us(repeats: int = 2000) -> float:
    """Median time of one trivial torch op (a 5x5 multiply): the machine's per-op floor right now."""
    x = th.rand(5, 5)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        x * 2.0
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal")
    parser.add_argument("--predict-scenario", default="dense")
    parser.add_argument("--timesteps", type=int, default=600, help="training budget in joint env steps")
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=300)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dqn-train-freq", type=int, default=None, help="default: make_dqn's (SB3's 4)")
    parser.add_argument("--mqlc-train-freq", type=int, default=None, help="default: MQLC's (4)")
    parser.add_argument("--skip-training", action="store_true")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    print(
        f"machine: {platform.processor() or platform.machine()}, torch threads {args.threads}, "
        f"numpy {np.__version__}, torch {th.__version__}"
    )
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; one tiny torch op: {tiny_op_us():.1f} us")
    pred = predict_speed(args.predict_scenario, args.repeats, args.seed)
    print(
        f"predict on {args.predict_scenario!r} ({pred['n_agents']} agents, {pred['candidates']} candidates in the "
        f"product): network {pred['network_ms']:.3f} ms wall (median) / {pred['network_cpu_ms']:.3f} ms CPU "
        f"(mean thread time), model.predict {pred['predict_ms']:.3f} ms wall (median)"
    )
    if args.skip_training:
        return
    train = training_speed(
        args.scenario, args.timesteps, args.rounds, args.seed, args.dqn_train_freq, args.mqlc_train_freq
    )
    print(
        f"training on {args.scenario!r}, {train['joint_steps']} joint env steps each, interleaved in {args.rounds} "
        f"rounds: MQLC {train['mqlc_ms_per_step']:.1f} ms/step ({train['mqlc_updates']} updates), DQN "
        f"{train['dqn_ms_per_step']:.1f} ms/step ({train['dqn_updates']} updates); ratio MQLC/DQN "
        f"{train['ratio']:.2f}"
    )


if __name__ == "__main__":
    main()
